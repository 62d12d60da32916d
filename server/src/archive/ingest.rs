//! The archive's side: `POST /api/archive/items` (a contract), an observatory's pushes.
//!
//! `Authorization: Bearer <archive token>`; the body is one [`ArchiveItem`]. The answer is
//! `{"stored": true}` for a new item and `{"stored": false}` for one already kept (a retried
//! push), both 200. A token unknown or revoked: 401, and nothing is stored.
//!
//! Lookups with the same token: `GET /api/archive/instruments?serial=…&station=…&observatory=…`,
//! `GET /api/archive/instruments/{serial}/coefficients` and `…/calibrations`, answered as the
//! local endpoints, and `GET /api/archive/calibrations/{uuid}` → `{"observatory", "export"}`.

use std::sync::Arc;

use axum::extract::State;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query};
use axum::http::HeaderMap;
use axum::routing::{get, post};
use axum::{Json, Router};
use chrono::Utc;
use taratura_shared::api::{
    ArchiveItem, ArchiveReceipt, CalibrationSummary, CoefficientSetView, InstrumentSummary,
    LEMI025, Observatory,
};

use crate::AppState;
use crate::api::json::ApiJson;
use crate::auth::token::{is_well_formed, token_hash};
use crate::error::ApiError;
use crate::storage::{InstrumentQuery, InstrumentSighting, NewCoefficientSet};

/// The largest push: a session's export with its reference windows.
const ITEM_LIMIT: usize = 16 * 1024 * 1024;

pub fn router() -> axum::Router<Arc<AppState>> {
    Router::new()
        .route(
            "/archive/items",
            post(receive).layer(axum::extract::DefaultBodyLimit::max(ITEM_LIMIT)),
        )
        .route("/archive/instruments", get(instruments))
        .route(
            "/archive/instruments/{serial}/coefficients",
            get(coefficient_sets),
        )
        .route(
            "/archive/instruments/{serial}/calibrations",
            get(calibrations),
        )
        .route("/archive/calibrations/{uuid}", get(session))
}

/// `GET /api/archive/instruments/{serial}/calibrations` (an observatory's token): the pushed
/// sessions' summaries, oldest first.
async fn calibrations(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    Path(serial): Path<u32>,
) -> Result<Json<Vec<CalibrationSummary>>, ApiError> {
    observatory_of(&state, &headers).await?;
    let sessions = super::sessions::stored_of(&state, serial).await?;
    Ok(Json(
        sessions
            .iter()
            .map(super::sessions::ArchivedSession::summary)
            .collect::<Result<_, _>>()?,
    ))
}

/// `GET /api/archive/calibrations/{uuid}` (an observatory's token): `{"observatory",
/// "export"}` of a pushed session.
async fn session(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    Path(uuid): Path<String>,
) -> Result<Json<serde_json::Value>, ApiError> {
    observatory_of(&state, &headers).await?;
    let row = state
        .storage
        .archived_calibration(&uuid)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no archived session {uuid}")))?;
    let kept = super::sessions::ArchivedSession::from_row(row)?;
    Ok(Json(
        serde_json::json!({"observatory": kept.observatory, "export": kept.export}),
    ))
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Lookup {
    serial: Option<u32>,
    station: Option<u8>,
    observatory: Option<String>,
}

/// `GET /api/archive/instruments?serial=…&station=…&observatory=…` (an observatory's token).
async fn instruments(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    query: Result<Query<Lookup>, QueryRejection>,
) -> Result<Json<Vec<InstrumentSummary>>, ApiError> {
    observatory_of(&state, &headers).await?;
    let Query(lookup) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let query = InstrumentQuery {
        serial_number: lookup.serial,
        station: lookup.station,
        observatory: lookup.observatory,
    };
    Ok(Json(state.storage.find_instruments(&query).await?))
}

/// `GET /api/archive/instruments/{serial}/coefficients` (an observatory's token).
async fn coefficient_sets(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    Path(serial): Path<u32>,
) -> Result<Json<Vec<CoefficientSetView>>, ApiError> {
    observatory_of(&state, &headers).await?;
    Ok(Json(state.storage.coefficient_sets(LEMI025, serial).await?))
}

/// The observatory whose token is in `headers`, or a 401 that says why.
async fn observatory_of(state: &AppState, headers: &HeaderMap) -> Result<String, ApiError> {
    let token = headers
        .get(axum::http::header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(str::trim)
        .ok_or_else(|| {
            ApiError::Unauthorized("an archive push needs `Authorization: Bearer <token>`".into())
        })?;
    if !is_well_formed(token) {
        return Err(ApiError::Unauthorized(
            "that is not an archive token".into(),
        ));
    }
    state
        .storage
        .archive_token_owner(&token_hash(token))
        .await?
        .ok_or_else(|| ApiError::Unauthorized("archive token unknown or revoked".into()))
}

async fn receive(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    ApiJson(item): ApiJson<ArchiveItem>,
) -> Result<Json<ArchiveReceipt>, ApiError> {
    let observatory = observatory_of(&state, &headers).await?;
    let now = Utc::now();
    let stored = match item {
        ArchiveItem::CoefficientSet {
            model,
            serial_number,
            station,
            set,
        } => {
            let set = *set;
            if uuid::Uuid::parse_str(&set.id).is_err() {
                return Err(ApiError::BadRequest(format!(
                    "set id {:?} is not a UUID",
                    set.id
                )));
            }
            if let Some(code) = &set.observatory
                && !Observatory::valid_code(code)
            {
                return Err(ApiError::BadRequest(format!(
                    "set {}: observatory {code:?} is not an IAGA code (three upper-case letters \
                     or digits)",
                    set.id
                )));
            }
            if model.trim().is_empty() {
                return Err(ApiError::BadRequest(format!(
                    "set {}: the instrument's model is empty",
                    set.id
                )));
            }
            let place = set
                .observatory
                .clone()
                .unwrap_or_else(|| observatory.clone());
            state
                .storage
                .upsert_observatory(&Observatory {
                    code: place.clone(),
                    name: place.clone(),
                    latitude: None,
                    longitude: None,
                    elevation_m: None,
                })
                .await?;
            state
                .storage
                .instrument_seen(&InstrumentSighting {
                    model: model.clone(),
                    serial_number,
                    station,
                    observatory: Some(place.clone()),
                    time: set.time,
                })
                .await?;
            state
                .storage
                .save_coefficient_set(&NewCoefficientSet {
                    id: set.id,
                    model,
                    serial_number,
                    time: set.time,
                    kind: set.kind,
                    observatory: Some(place),
                    user: set.user,
                    session: set.session,
                    note: set.note,
                    coefficients: set.coefficients,
                })
                .await?
        }
        ArchiveItem::Calibration {
            uuid,
            serial_number,
            export,
        } => {
            if uuid::Uuid::parse_str(&uuid).is_err() {
                return Err(ApiError::BadRequest(format!(
                    "session uuid {uuid:?} is not a UUID"
                )));
            }
            let record = session_export(&uuid, &export)?;
            // A session belongs to an instrument the archive knows: the observatory pushes an
            // instrument's sets (the one read on connecting first) before its sessions.
            let Some(serial) = serial_number else {
                return Err(ApiError::BadRequest(format!(
                    "session {uuid}: no instrument serial number (the archive keeps sessions \
                     by instrument)"
                )));
            };
            if record.instrument.serial_number.map(u32::from) != Some(serial) {
                return Err(ApiError::BadRequest(format!(
                    "session {uuid}: pushed for instrument #{serial} but its record is of #{}",
                    record
                        .instrument
                        .serial_number
                        .map_or_else(|| "an unknown instrument".to_string(), |s| s.to_string())
                )));
            }
            let known = state
                .storage
                .find_instruments(&InstrumentQuery {
                    serial_number: Some(serial),
                    station: None,
                    observatory: None,
                })
                .await?;
            if known.is_empty() {
                return Err(ApiError::BadRequest(format!(
                    "session {uuid}: instrument {LEMI025} #{serial} is unknown to the archive \
                     (push its coefficient sets first)"
                )));
            }
            let text = serde_json::to_string(&export).map_err(|e| ApiError::Internal(e.into()))?;
            state
                .storage
                .save_archived_calibration(&uuid, &observatory, serial_number, &text, now)
                .await?
        }
    };
    Ok(Json(ArchiveReceipt { stored }))
}

/// Checks that a pushed session is a session export the archive can show and recompute later
/// (its layout named, its record readable): a wrong document is refused, not kept unreadable.
fn session_export(
    uuid: &str,
    export: &serde_json::Value,
) -> Result<crate::storage::CalibrationRecord, ApiError> {
    let format = export.get("format").and_then(serde_json::Value::as_str);
    if format != Some(crate::history::export::SESSION_FORMAT) {
        return Err(ApiError::BadRequest(format!(
            "session {uuid}: the export's format is {}, not {:?}",
            format.map_or_else(|| "missing".to_string(), |f| format!("{f:?}")),
            crate::history::export::SESSION_FORMAT
        )));
    }
    let record = export
        .get("record")
        .ok_or_else(|| ApiError::BadRequest(format!("session {uuid}: the export has no record")))?;
    serde_json::from_value::<crate::storage::CalibrationRecord>(record.clone()).map_err(|e| {
        ApiError::BadRequest(format!(
            "session {uuid}: the export's record is not readable: {e}"
        ))
    })
}
