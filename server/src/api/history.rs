//! An instrument's history (a contract: the archive and scripts call these). Every logged-in
//! user may read it; setting the server's observatory is an operator's.
//!
//! - `GET /api/instruments?serial=…&station=…&observatory=…&from=…&to=…` — the instruments
//!   known (seen between the UT days `from` and `to`, `YYYY-MM-DD`, when given), each
//!   `{"model", "serial_number", "station", "observatory", "source", "first_seen", "last_seen"}`;
//! - `GET /api/instruments/{serial}/coefficients` — its coefficient sets, oldest first:
//!   `{"id", "time", "kind", "observatory", "user", "session", "coefficients", "note", "source"}`;
//! - `GET /api/instruments/{serial}/calibrations` — its sessions, oldest first (the list's
//!   summaries);
//! - `GET /api/calibrations/{id}/export` — a session whole, as JSON: its record (with the
//!   procedure and every measurement, enough to recompute it with the shared core) and its
//!   history entries;
//! - `GET /api/calibrations/{id}/certificate` — the printable calibration certificate (HTML);
//! - `GET /api/calibrations/archived/{uuid}/export` and `…/certificate` — the same of a session
//!   run at another observatory, from the shared archive (listed with `"source": "archive"`);
//! - `GET /api/observatory` — `{"own": …, "known": […]}`; `PUT /api/observatory` — sets this
//!   server's observatory (operators), audited;
//! - `GET /api/archive/status` — `{"configured", "url", "pending", "delivered", "last_error",
//!   "attempts", "next_attempt", "last_delivery"}`: the outbox to the shared archive.

use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::Html;
use axum::routing::get;
use axum::{Json, Router};
use chrono::Utc;
use serde::Deserialize;
use serde_json::json;
use taratura_shared::api::{
    ArchiveStatus, CalibrationEventView, CalibrationSummary, CoefficientSetView, InstrumentSummary,
    LEMI025, Observatory, RecordSource,
};

use super::calibrations::summary_of;
use super::json::ApiJson;
use crate::AppState;
use crate::auth::{CurrentUser, Operator};
use crate::error::ApiError;
use crate::history::export::SessionExport;
use crate::storage::{CalibrationRecord, InstrumentQuery, NewAuditEntry};

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/instruments", get(instruments))
        .route("/instruments/{serial}/coefficients", get(coefficient_sets))
        .route("/instruments/{serial}/calibrations", get(calibrations))
        .route("/calibrations/{id}/export", get(export))
        .route("/calibrations/{id}/certificate", get(certificate))
        .route("/calibrations/archived/{uuid}/export", get(archived_export))
        .route(
            "/calibrations/archived/{uuid}/certificate",
            get(archived_certificate),
        )
        .route("/observatory", get(observatory).put(set_observatory))
        .route("/archive/status", get(archive_status))
}

/// `GET /api/archive/status`: whether this server pushes to an archive, and its outbox.
async fn archive_status(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
) -> Result<Json<ArchiveStatus>, ApiError> {
    let Some(link) = &state.archive else {
        return Ok(Json(ArchiveStatus::not_configured()));
    };
    let outbox = state.storage.outbox_status().await?;
    Ok(Json(ArchiveStatus {
        configured: true,
        url: Some(link.url.clone()),
        pending: outbox.pending,
        delivered: outbox.delivered,
        last_error: outbox.last_error,
        attempts: outbox.attempts,
        next_attempt: outbox.next_attempt,
        last_delivery: outbox.last_delivery,
    }))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InstrumentFilter {
    serial: Option<u32>,
    station: Option<u8>,
    observatory: Option<String>,
    /// Seen on or after this UT day (`YYYY-MM-DD`).
    from: Option<chrono::NaiveDate>,
    /// Seen on or before this UT day.
    to: Option<chrono::NaiveDate>,
}

async fn instruments(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    query: Result<Query<InstrumentFilter>, QueryRejection>,
) -> Result<Json<Vec<InstrumentSummary>>, ApiError> {
    let Query(filter) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let query = InstrumentQuery {
        serial_number: filter.serial,
        station: filter.station,
        observatory: filter
            .observatory
            .map(|o| o.trim().to_ascii_uppercase())
            .filter(|o| !o.is_empty()),
    };
    let mut found = state.storage.find_instruments(&query).await?;
    // What the archive knows besides: an instrument calibrated elsewhere is found here too.
    if let Some(link) = &state.archive {
        let mut parts = Vec::new();
        if let Some(serial) = filter.serial {
            parts.push(format!("serial={serial}"));
        }
        if let Some(station) = filter.station {
            parts.push(format!("station={station}"));
        }
        if let Some(observatory) = &query.observatory {
            parts.push(format!("observatory={observatory}"));
        }
        let query_string = if parts.is_empty() {
            String::new()
        } else {
            format!("?{}", parts.join("&"))
        };
        if let Some(remote) = crate::archive::lookup::instruments(link, &query_string).await {
            for mut instrument in remote {
                let known = found.iter().any(|i| {
                    i.model == instrument.model && i.serial_number == instrument.serial_number
                });
                if !known {
                    instrument.source = RecordSource::Archive;
                    found.push(instrument);
                }
            }
        }
    }
    // Seen during the days asked for: last seen after the first, first seen before the last.
    found.retain(|i| {
        filter
            .from
            .is_none_or(|from| i.last_seen.date_naive() >= from)
            && filter.to.is_none_or(|to| i.first_seen.date_naive() <= to)
    });
    Ok(Json(found))
}

/// The serial number of the path, or a 400 that says what a serial number is.
fn serial_of(text: &str) -> Result<u32, ApiError> {
    text.trim().parse::<u32>().map_err(|_| {
        ApiError::BadRequest(format!(
            "{text:?} is not a serial number: the LEMI-025's is a whole number (0 … 255)"
        ))
    })
}

async fn coefficient_sets(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(serial): Path<String>,
) -> Result<Json<Vec<CoefficientSetView>>, ApiError> {
    let serial = serial_of(&serial)?;
    let mut sets = state.storage.coefficient_sets(LEMI025, serial).await?;
    // The archive's sets besides, each once (a set this server pushed is there too).
    if let Some(link) = &state.archive
        && let Some(remote) = crate::archive::lookup::coefficient_sets(link, serial).await
    {
        for mut set in remote {
            if !sets.iter().any(|s| s.id == set.id) {
                set.source = RecordSource::Archive;
                sets.push(set);
            }
        }
    }
    // Oldest first by time; sets stored at the same instant keep the order they were stored.
    sets.sort_by_key(|s| s.time);
    Ok(Json(sets))
}

async fn calibrations(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(serial): Path<String>,
) -> Result<Json<Vec<CalibrationSummary>>, ApiError> {
    let serial = serial_of(&serial)?;
    let mut sessions: Vec<CalibrationSummary> = state
        .storage
        .calibrations_of(serial)
        .await?
        .into_iter()
        .map(|(id, r)| summary_of(id, r))
        .collect();
    // Sessions run elsewhere, each once (by UUID; this server's own copy wins): those pushed
    // to this server if it is the archive, and those the archive keeps.
    let mut elsewhere = Vec::new();
    for kept in crate::archive::sessions::stored_of(&state, serial).await? {
        elsewhere.push(kept.summary()?);
    }
    if let Some(link) = &state.archive
        && let Some(remote) = crate::archive::lookup::calibrations(link, serial).await
    {
        elsewhere.extend(remote.into_iter().map(|mut s| {
            s.source = RecordSource::Archive;
            s
        }));
    }
    for session in elsewhere {
        let known = session.uuid.is_some() && sessions.iter().any(|s| s.uuid == session.uuid);
        if !known {
            sessions.push(session);
        }
    }
    sessions.sort_by_key(|s| s.started);
    Ok(Json(sessions))
}

/// `GET /api/calibrations/archived/{uuid}/export`: a session run at another observatory, as
/// it was pushed to the archive.
async fn archived_export(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(uuid): Path<String>,
) -> Result<Json<serde_json::Value>, ApiError> {
    Ok(Json(
        crate::archive::sessions::find(&state, &uuid).await?.export,
    ))
}

/// `GET /api/calibrations/archived/{uuid}/certificate`: the certificate of a session run at
/// another observatory.
async fn archived_certificate(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(uuid): Path<String>,
) -> Result<Certificate, ApiError> {
    let kept = crate::archive::sessions::find(&state, &uuid).await?;
    certificate_of(&state, kept.id(), &kept.record()?).await
}

async fn stored_session(
    state: &AppState,
    id: i64,
) -> Result<(CalibrationRecord, Vec<CalibrationEventView>), ApiError> {
    let stored = state
        .storage
        .get_calibration(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no calibration session {id}")))?;
    Ok((stored.record, stored.entries))
}

async fn export(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(id): Path<i64>,
) -> Result<Json<serde_json::Value>, ApiError> {
    let stored = state
        .storage
        .get_calibration(id)
        .await?
        .ok_or_else(|| ApiError::NotFound(format!("no calibration session {id}")))?;
    serde_json::to_value(SessionExport::of(stored, Utc::now()))
        .map(Json)
        .map_err(|e| ApiError::Internal(e.into()))
}

async fn certificate(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(id): Path<i64>,
) -> Result<Certificate, ApiError> {
    let (record, _) = stored_session(&state, id).await?;
    certificate_of(&state, id, &record).await
}

/// The certificate of session `id` (its number where it ran), with its observatory's details
/// when this server knows them.
async fn certificate_of(
    state: &AppState,
    id: i64,
    record: &CalibrationRecord,
) -> Result<Certificate, ApiError> {
    let observatories = state.storage.list_observatories().await?;
    let observatory = record
        .observatory
        .as_ref()
        .and_then(|code| observatories.iter().find(|o| &o.code == code));
    let page = crate::history::certificate::render(id, record, observatory, Utc::now());
    Ok((
        [(
            header::CONTENT_SECURITY_POLICY,
            crate::history::certificate::content_security_policy(),
        )],
        Html(page),
    ))
}

/// A certificate page with its own Content-Security-Policy (its inline style, by hash).
type Certificate = ([(header::HeaderName, String); 1], Html<String>);

async fn observatory(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
) -> Result<Json<serde_json::Value>, ApiError> {
    let known = state.storage.list_observatories().await?;
    Ok(Json(
        json!({"own": state.history.observatory(), "known": known}),
    ))
}

async fn set_observatory(
    State(state): State<Arc<AppState>>,
    Operator(user): Operator,
    ApiJson(observatory): ApiJson<Observatory>,
) -> Result<Json<Observatory>, ApiError> {
    let observatory = checked(observatory)?;
    state.storage.set_own_observatory(&observatory).await?;
    state.history.set_observatory(observatory.clone());
    state
        .storage
        .append_audit(NewAuditEntry {
            time: Utc::now(),
            user: user.name.clone(),
            command: "set_observatory".into(),
            arguments: serde_json::to_value(&observatory).unwrap_or_default(),
            outcome: format!("this server is at {}", observatory.code),
            ok: true,
        })
        .await?;
    Ok(Json(observatory))
}

/// The observatory as given, or a 400 naming the field at fault.
fn checked(mut o: Observatory) -> Result<Observatory, ApiError> {
    o.code = o.code.trim().to_string();
    o.name = o.name.trim().to_string();
    if !Observatory::valid_code(&o.code) {
        return Err(ApiError::BadRequest(format!(
            "code {:?} is not an IAGA code: three upper-case letters or digits, e.g. LAQ",
            o.code
        )));
    }
    if o.name.is_empty() {
        return Err(ApiError::BadRequest(
            "name: the observatory needs a name".into(),
        ));
    }
    let ranges = [
        ("latitude", o.latitude, -90.0, 90.0),
        ("longitude", o.longitude, -180.0, 360.0),
        ("elevation_m", o.elevation_m, -500.0, 9000.0),
    ];
    for (field, value, low, high) in ranges {
        if let Some(v) = value
            && !(v.is_finite() && (low..=high).contains(&v))
        {
            return Err(ApiError::BadRequest(format!(
                "{field}: {v} is outside {low} … {high}"
            )));
        }
    }
    Ok(o)
}
