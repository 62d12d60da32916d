//! The instrument: status for everyone, commands for the operator who holds control.
//!
//! - `GET  /api/instrument/status` — what the server knows about the instrument.
//! - `POST /api/instrument/commands` — one [`InstrumentCommand`]; operator holding control only.
//!   Every command, refused or not, is written to the audit trail with user, time, arguments
//!   and outcome.
//! - `GET  /api/audit?limit=&before=` — the audit trail, newest first.
//! - `GET  /api/recording` — the LemiBin recording's health (file, counts, last error).
//! - `GET  /api/coefficients/snapshots` — the backups taken before every coefficient write.

use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::routing::{get, post};
use axum::{Json, Router};
use chrono::Utc;
use serde::Deserialize;
use taratura_shared::api::{
    AuditEntry, CommandOutcome, CommandRequest, InstrumentStatus, RecordingStatus, Role,
};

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
        .route("/recording", get(recording))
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
    CurrentUser(user): CurrentUser,
    body: Result<ApiJson<CommandRequest>, ApiError>,
) -> Result<Json<CommandOutcome>, ApiError> {
    let issued = Utc::now();
    let refused = match (&user.role, &body) {
        (Role::Observer, _) => Some((
            ApiError::Forbidden("observers cannot change the instrument".into()),
            body.as_ref().ok().map(|ApiJson(request)| request.clone()),
        )),
        (Role::Operator, Err(error)) => Some((ApiError::BadRequest(error.to_string()), None)),
        (Role::Operator, Ok(_)) => None,
    };
    if let Some((error, request)) = refused {
        // Refusals are audited too: who tried what, and why it was not done.
        let (command, arguments) = match &request {
            Some(request) => (
                request.command.name().to_string(),
                serde_json::to_value(request).unwrap_or_default(),
            ),
            None => ("invalid request".to_string(), serde_json::Value::Null),
        };
        tracing::info!(user = %user.name, %command, %error, "instrument command refused");
        state
            .storage
            .append_audit(NewAuditEntry {
                time: issued,
                user: user.name.clone(),
                command,
                arguments,
                outcome: error.to_string(),
                ok: false,
            })
            .await?;
        return Err(error);
    }
    let Ok(ApiJson(request)) = body else {
        return Err(ApiError::BadRequest("invalid request body".into()));
    };
    let operator = Operator(user);
    // The command and its audit entry run in a task of their own: a browser that goes away
    // mid-command drops this handler, but the instrument may already be acting on it, and
    // the audit must say so.
    let task = tokio::spawn(async move {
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
                time: issued,
                user: operator.name().to_string(),
                command: name.to_string(),
                arguments,
                outcome,
                ok: result.is_ok(),
            })
            .await?;
        result
    });
    match task.await {
        Ok(result) => result.map(Json),
        Err(join) => Err(ApiError::Internal(anyhow::anyhow!(
            "the command task failed: {join}"
        ))),
    }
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

async fn recording(
    State(state): State<Arc<AppState>>,
    _user: CurrentUser,
) -> Result<Json<RecordingStatus>, ApiError> {
    match &state.recording {
        Some(health) => Ok(Json(health.borrow().clone())),
        None => Err(ApiError::NotFound(
            "the raw stream is not recorded on this server (started with --no-record or \
             without an instrument)"
                .into(),
        )),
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
    query: Result<Query<AuditQuery>, QueryRejection>,
) -> Result<Json<Vec<AuditEntry>>, ApiError> {
    let Query(query) = query.map_err(|err| ApiError::BadRequest(err.body_text()))?;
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
    query: Result<Query<SnapshotQuery>, QueryRejection>,
) -> Result<Json<Vec<serde_json::Value>>, ApiError> {
    let Query(query) = query.map_err(|err| ApiError::BadRequest(err.body_text()))?;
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

#[cfg(test)]
mod tests {
    use axum::http::{Method, StatusCode};

    use crate::api::test_support::{call, login, state_with_users};

    #[tokio::test]
    async fn a_bad_query_is_a_json_400_naming_the_parameter() {
        let state = state_with_users().await;
        let cookie = login(&state, "zoe", "zoe-password").await;
        for path in [
            "/api/audit?limit=abc",
            "/api/coefficients/snapshots?limit=-1",
        ] {
            let response = call(&state, Method::GET, path, Some(&cookie), None).await;
            assert_eq!(response.status, StatusCode::BAD_REQUEST, "{path}");
            let message = response.json["error"].as_str().expect("a JSON error");
            assert!(message.contains("limit"), "{path}: {message}");
        }
    }

    #[tokio::test]
    async fn an_observer_attempt_is_refused_and_audited() {
        let state = state_with_users().await;
        let cookie = login(&state, "zoe", "zoe-password").await;
        let body = r#"{"command": "set_dac", "axis": "x", "code": 0}"#;
        let response = call(
            &state,
            Method::POST,
            "/api/instrument/commands",
            Some(&cookie),
            Some(body),
        )
        .await;
        assert_eq!(response.status, StatusCode::FORBIDDEN);
        let audit = state.storage.list_audit(10, None).await.expect("audit");
        assert_eq!(audit.len(), 1);
        assert_eq!(audit[0].user, "zoe");
        assert_eq!(audit[0].command, "set_dac");
        assert!(!audit[0].ok);
        assert_eq!(audit[0].arguments["code"], 0);
    }

    #[tokio::test]
    async fn a_command_whose_request_is_dropped_still_runs_and_is_audited() {
        use std::sync::Arc;

        use axum::body::Body;
        use axum::http::{Request, header};
        use taratura_shared::api::Role;
        use tower::ServiceExt;

        use crate::AppState;
        use crate::instrument::tests::fake::{FakeConfig, connect};
        use crate::storage::{SqliteStorage, UserStore};

        let storage = SqliteStorage::in_memory().await.expect("database");
        storage
            .create_user("anna", Role::Operator, "anna-password")
            .await
            .expect("user");
        let mut state = AppState::build(None, Arc::new(storage));
        let (instrument, _received) = connect(FakeConfig::default()).await;
        state.instrument = Some(instrument.clone());
        let state = Arc::new(state);
        let cookie = login(&state, "anna", "anna-password").await;
        state.control.take("anna", false).expect("free");

        // Stopping takes a second or more (the frames must be seen to cease); the browser
        // gives up long before.
        let request = Request::post("/api/instrument/commands")
            .header(header::COOKIE, &cookie)
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(r#"{"command": "stop_acquisition"}"#))
            .expect("request");
        let gave_up = tokio::time::timeout(
            std::time::Duration::from_millis(50),
            crate::app(state.clone()).oneshot(request),
        )
        .await;
        assert!(gave_up.is_err(), "the stop answered within 50 ms");

        let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs(15);
        let entry = loop {
            let audit = state.storage.list_audit(10, None).await.expect("audit");
            if let Some(entry) = audit.into_iter().next() {
                break entry;
            }
            assert!(
                tokio::time::Instant::now() < deadline,
                "the dropped command was never audited"
            );
            tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        };
        assert_eq!(
            (entry.command.as_str(), entry.user.as_str(), entry.ok),
            ("stop_acquisition", "anna", true),
            "{entry:?}"
        );
        assert!(!instrument.status().recording, "the instrument did stop");
    }
}
