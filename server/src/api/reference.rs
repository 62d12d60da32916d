//! `/api/reference/*`: the reference magnetometer's readings — upload an IAGA-2002 file, type
//! in a reading, list the recent ones, and the statistics of a reference window.

use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{DefaultBodyLimit, Query, State};
use axum::http::StatusCode;
use axum::routing::{get, post};
use axum::{Json, Router};
use bytes::Bytes;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};
use taratura_shared::api::ReferenceReading;
use taratura_shared::math::MathError;

use crate::AppState;
use crate::auth::{CurrentUser, Operator, require_control};
use crate::error::ApiError;
use crate::reference::manual::parse_iso_time;
use crate::reference::{manual_reading, readings_from_iaga};
use crate::storage::NewAuditEntry;

/// Largest IAGA-2002 upload: a one-second day file is about 6 MB.
pub const IAGA_BODY_LIMIT: usize = 32 * 1024 * 1024;
/// Readings listed by `recent` without `n`.
const DEFAULT_RECENT: usize = 100;
/// Most readings `recent` lists.
pub const MAX_RECENT: usize = 10_000;

/// The routes, relative to `/api`.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route(
            "/reference/iaga",
            post(upload_iaga).layer(DefaultBodyLimit::max(IAGA_BODY_LIMIT)),
        )
        .route("/reference/manual", post(add_manual))
        .route("/reference/recent", get(recent))
        .route("/reference/window", get(window))
}

/// What an upload added.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IagaUploadSummary {
    /// Readings now stored from the file (a reading already stored for the same time is
    /// replaced and counted; readings beyond the store's retention are not).
    pub added: usize,
    /// Records with an F value in the file.
    pub readings: usize,
    /// Records whose F was missing (99999) or not recorded (88888).
    pub skipped: usize,
    /// Time of the first and last F value in the file.
    pub first: DateTime<Utc>,
    pub last: DateTime<Utc>,
    /// IAGA code of the station, if the file names one.
    pub station: Option<String>,
}

/// `POST /api/reference/iaga`, body = the file text.
async fn upload_iaga(
    State(state): State<Arc<AppState>>,
    operator: Operator,
    body: Bytes,
) -> Result<Json<IagaUploadSummary>, ApiError> {
    // The reference feeds the windows of the calibration in progress: its holder's to change.
    require_control(&state, &operator)?;
    let user = &operator.0;
    // A day of one-second data is tens of megabytes of text: parse it off the async workers.
    let file = tokio::task::spawn_blocking(move || readings_from_iaga(&body))
        .await
        .map_err(|join| ApiError::Internal(anyhow::anyhow!("parsing the upload failed: {join}")))?
        .map_err(|err| ApiError::BadRequest(err.to_string()))?;
    tracing::info!(user = %user.name, readings = file.readings.len(), "reference IAGA-2002 upload");
    // The reader gives records in file order; a file need not be sorted.
    let first = file.readings.iter().map(|r| r.time).min();
    let last = file.readings.iter().map(|r| r.time).max();
    let (Some(first), Some(last)) = (first, last) else {
        return Err(ApiError::BadRequest("the file holds no F value".into()));
    };
    let readings = file.readings.len();
    let added = state
        .reference
        .extend(file.readings)
        .map_err(|refused| ApiError::BadRequest(format!("nothing was stored: {refused}")))?;
    if added == 0 {
        let kept = match state.reference.oldest() {
            Some(oldest) => format!("readings are kept from {oldest}"),
            None => "no reading is kept".to_string(),
        };
        return Err(ApiError::BadRequest(format!(
            "every F value of the file ({first} – {last}) is older than the {} h kept ({kept}); \
             nothing was stored",
            crate::reference::store::DEFAULT_RETENTION.num_hours()
        )));
    }
    tracing::info!(added, readings, %first, %last, "reference readings uploaded from IAGA-2002");
    let summary = IagaUploadSummary {
        added,
        readings,
        skipped: file.skipped,
        first,
        last,
        station: file.station,
    };
    audit(
        &state,
        &user.name,
        "reference_upload",
        serde_json::to_value(&summary).unwrap_or_default(),
    )
    .await?;
    Ok(Json(summary))
}

/// Body of `POST /api/reference/manual`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManualEntry {
    /// ISO 8601 with offset.
    time: String,
    f_nt: f64,
}

/// `POST /api/reference/manual`, body `{"time": "2026-12-12T10:30:00Z", "f_nt": 47513.2}`:
/// stores the reading (and sends it to live subscribers); answers 201 with it.
async fn add_manual(
    State(state): State<Arc<AppState>>,
    operator: Operator,
    body: Bytes,
) -> Result<(StatusCode, Json<ReferenceReading>), ApiError> {
    require_control(&state, &operator)?;
    let user = &operator.0;
    let entry: ManualEntry = serde_json::from_slice(&body).map_err(|err| {
        ApiError::BadRequest(format!(
            "bad manual reading: {err} (expected {{\"time\": ISO 8601, \"f_nt\": number}})"
        ))
    })?;
    let reading = manual_reading(&entry.time, entry.f_nt)
        .map_err(|err| ApiError::BadRequest(err.to_string()))?;
    tracing::info!(user = %user.name, time = %reading.time, f_nt = reading.f_nt, "reference reading typed in");
    state
        .reference
        .push(reading.clone())
        .map_err(|refused| ApiError::BadRequest(refused.to_string()))?;
    audit(
        &state,
        &user.name,
        "reference_manual",
        serde_json::to_value(&reading).unwrap_or_default(),
    )
    .await?;
    Ok((StatusCode::CREATED, Json(reading)))
}

/// Reference data entered by hand or uploaded are part of the calibration's record: who
/// added what, when.
async fn audit(
    state: &AppState,
    user: &str,
    command: &str,
    arguments: serde_json::Value,
) -> Result<(), ApiError> {
    state
        .storage
        .append_audit(NewAuditEntry {
            time: Utc::now(),
            user: user.to_string(),
            command: command.to_string(),
            arguments,
            outcome: "ok".into(),
            ok: true,
        })
        .await?;
    Ok(())
}

#[derive(Debug, Deserialize)]
struct RecentQuery {
    n: Option<usize>,
}

/// `GET /api/reference/recent?n=100`: the last `n` readings (at most [`MAX_RECENT`]), oldest
/// first.
async fn recent(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    query: Result<Query<RecentQuery>, QueryRejection>,
) -> Result<Json<Vec<ReferenceReading>>, ApiError> {
    let Query(query) = query.map_err(|err| ApiError::BadRequest(err.body_text()))?;
    let n = query.n.unwrap_or(DEFAULT_RECENT).min(MAX_RECENT);
    Ok(Json(state.reference.recent(n)))
}

#[derive(Debug, Deserialize)]
struct WindowQuery {
    from: String,
    to: String,
}

/// Statistics of F over a window. `min` and `max` are in nT.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceWindow {
    pub from: DateTime<Utc>,
    pub to: DateTime<Utc>,
    pub count: usize,
    pub mean_nt: f64,
    /// `None` for a single reading.
    pub std_dev_nt: Option<f64>,
    pub min: f64,
    pub max: f64,
    /// Times of the first and last reading in the window.
    pub first: DateTime<Utc>,
    pub last: DateTime<Utc>,
}

/// `GET /api/reference/window?from=ISO&to=ISO`: 404 if no reading falls in it.
async fn window(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    query: Result<Query<WindowQuery>, QueryRejection>,
) -> Result<Json<ReferenceWindow>, ApiError> {
    let Query(query) = query.map_err(|err| ApiError::BadRequest(err.body_text()))?;
    let time = |name: &str, text: &str| {
        parse_iso_time(text).ok_or_else(|| {
            ApiError::BadRequest(format!(
                "{name} {text:?} is not an ISO 8601 date and time with offset, e.g. \
                 2026-12-12T10:30:00Z"
            ))
        })
    };
    let from = time("from", &query.from)?;
    let to = time("to", &query.to)?;
    match state.reference.window(from, to) {
        Ok(stats) => Ok(Json(ReferenceWindow {
            from,
            to,
            count: stats.count,
            mean_nt: stats.mean_nt,
            std_dev_nt: stats.std_dev_nt,
            min: stats.min_nt,
            max: stats.max_nt,
            first: stats.first,
            last: stats.last,
        })),
        Err(MathError::TooFewSamples { .. }) => Err(ApiError::NotFound(format!(
            "no reference readings between {from} and {to}"
        ))),
        Err(err) => Err(ApiError::BadRequest(err.to_string())),
    }
}

#[cfg(test)]
#[path = "reference_tests.rs"]
mod tests;
