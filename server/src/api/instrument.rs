//! The instrument: status for everyone, commands for the operator who holds control.
//!
//! - `GET  /api/instrument/status` — what the server knows about the instrument.
//! - `POST /api/instrument/commands` — one [`InstrumentCommand`]; operator holding control only.
//!   Every command, refused or not, is written to the audit trail with user, time, arguments
//!   and outcome.
//! - `GET  /api/audit?limit=&before=` — the audit trail, newest first.
//! - `GET  /api/coefficients/snapshots` — the backups taken before every coefficient write.

use std::sync::Arc;

use axum::extract::{Path, Query, State};
use axum::routing::{get, post};
use axum::{Json, Router};
use chrono::Utc;
use serde::Deserialize;
use taratura_shared::api::{AuditEntry, CommandOutcome, CommandRequest, InstrumentStatus};

use super::json::ApiJson;
use crate::AppState;
use crate::auth::{CurrentUser, Operator, require_control};
use crate::commands::{CommandError, run_command};
use crate::error::ApiError;
use crate::storage::{CoefficientSnapshot, NewAuditEntry};

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/instrument/status", get(status))
        .route("/instrument/commands", post(command))
        .route("/audit", get(audit))
        .route("/coefficients/snapshots", get(snapshots))
        .route("/coefficients/snapshots/{id}", get(snapshot))
}

async fn status(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
) -> Result<Json<InstrumentStatus>, ApiError> {
    let instrument = state.instrument()?;
    Ok(Json(instrument.status()))
}

async fn command(
    State(state): State<Arc<AppState>>,
    operator: Operator,
    ApiJson(request): ApiJson<CommandRequest>,
) -> Result<Json<CommandOutcome>, ApiError> {
    let arguments = serde_json::to_value(&request).unwrap_or_default();
    let name = request.command.name();
    let result = match require_control(&state, &operator) {
        Ok(()) => run_command(&state, operator.name(), &request.command)
            .await
            .map_err(ApiError::from),
        Err(refused) => Err(refused),
    };
    let outcome = match &result {
        Ok(_) => "ok".to_string(),
        Err(err) => err.to_string(),
    };
    tracing::info!(user = operator.name(), command = name, %outcome, "instrument command");
    state
        .storage
        .append_audit(NewAuditEntry {
            time: Utc::now(),
            user: operator.name().to_string(),
            command: name.to_string(),
            arguments,
            outcome,
            ok: result.is_ok(),
        })
        .await?;
    result.map(Json)
}

impl From<CommandError> for ApiError {
    fn from(err: CommandError) -> Self {
        match err {
            CommandError::Refused(message) => ApiError::BadRequest(message),
            CommandError::NotConnected(message) => ApiError::Unavailable(message),
            CommandError::Instrument(message) => ApiError::Instrument(message),
            CommandError::Internal(err) => ApiError::Internal(err),
        }
    }
}

#[derive(Debug, Deserialize)]
struct AuditQuery {
    limit: Option<u32>,
    before: Option<i64>,
}

async fn audit(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Query(query): Query<AuditQuery>,
) -> Result<Json<Vec<AuditEntry>>, ApiError> {
    let limit = query.limit.unwrap_or(100).min(1000);
    Ok(Json(state.storage.list_audit(limit, query.before).await?))
}

#[derive(Debug, Deserialize)]
struct SnapshotQuery {
    instrument: Option<String>,
    limit: Option<u32>,
}

async fn snapshots(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Query(query): Query<SnapshotQuery>,
) -> Result<Json<Vec<serde_json::Value>>, ApiError> {
    let instrument = match query.instrument {
        Some(id) => id,
        None => crate::commands::instrument_id(&state.instrument()?.status()),
    };
    let list = state
        .storage
        .list_snapshots(&instrument, query.limit.unwrap_or(50).min(500))
        .await?;
    Ok(Json(list.iter().map(snapshot_json).collect()))
}

async fn snapshot(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
    Path(id): Path<i64>,
) -> Result<Json<serde_json::Value>, ApiError> {
    match state.storage.get_snapshot(id).await? {
        Some(s) => Ok(Json(snapshot_json(&s))),
        None => Err(ApiError::NotFound(format!("no coefficient snapshot {id}"))),
    }
}

fn snapshot_json(s: &CoefficientSnapshot) -> serde_json::Value {
    serde_json::json!({
        "id": s.id,
        "instrument": s.instrument,
        "time": s.time,
        "user": s.user,
        "reason": s.reason,
        "coefficients": s.coefficients,
        "def_text": s.def_text,
    })
}
