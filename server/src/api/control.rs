//! `GET /api/control`, `POST /api/control/take`, `POST /api/control/release`: which operator
//! may change the instrument.

use std::sync::Arc;

use axum::extract::State;
use axum::routing::{get, post};
use axum::{Json, Router};
use chrono::Utc;
use serde_json::json;
use taratura_shared::api::{ControlStatus, TakeControl};

use super::json::ApiJson;
use crate::AppState;
use crate::auth::{CurrentUser, Operator, Taken};
use crate::error::ApiError;
use crate::storage::NewAuditEntry;

/// Audit-trail command name of taking control away from another operator.
pub const FORCE_TAKE_AUDIT_COMMAND: &str = "force_take_control";

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/control", get(status))
        .route("/control/take", post(take))
        .route("/control/release", post(release))
}

fn current(state: &AppState) -> Json<ControlStatus> {
    state.publish_controller();
    Json(ControlStatus {
        holder: state.control.holder(),
    })
}

/// Anyone logged in may see who holds control.
async fn status(State(state): State<Arc<AppState>>, _user: CurrentUser) -> Json<ControlStatus> {
    current(&state)
}

/// Takes control (body optional: `{"force": true}` takes it from another operator, recorded in
/// the audit trail). 409 when someone else holds it and `force` is not set.
async fn take(
    State(state): State<Arc<AppState>>,
    operator: Operator,
    body: Option<ApiJson<TakeControl>>,
) -> Result<Json<ControlStatus>, ApiError> {
    let force = body.is_some_and(|ApiJson(request)| request.force);
    // In a task of its own: a request dropped half-way must not leave control moved and the
    // move unaudited.
    let task = tokio::spawn(async move {
        let taken = state
            .control
            .take(operator.name(), force)
            .map_err(|err| ApiError::Conflict(err.to_string()))?;
        match taken {
            Taken::From { from } => {
                tracing::warn!(user = operator.name(), from = %from, "instrument control taken by force");
                let audited = state
                    .storage
                    .append_audit(NewAuditEntry {
                        time: Utc::now(),
                        user: operator.name().to_string(),
                        command: FORCE_TAKE_AUDIT_COMMAND.into(),
                        arguments: json!({ "from": from }),
                        outcome: "ok".into(),
                        ok: true,
                    })
                    .await;
                if let Err(error) = audited {
                    // Not audited, not done: control goes back to its holder.
                    let _ = state.control.take(&from, true);
                    state.publish_controller();
                    return Err(error.into());
                }
            }
            Taken::Free => tracing::info!(user = operator.name(), "instrument control taken"),
            Taken::AlreadyHeld => {}
        }
        Ok(current(&state))
    });
    match task.await {
        Ok(result) => result,
        Err(join) => Err(ApiError::Internal(anyhow::anyhow!(
            "the control task failed: {join}"
        ))),
    }
}

/// Releases control; 409 unless the caller holds it.
async fn release(
    State(state): State<Arc<AppState>>,
    operator: Operator,
) -> Result<Json<ControlStatus>, ApiError> {
    state
        .control
        .release(operator.name())
        .map_err(|err| ApiError::Conflict(err.to_string()))?;
    tracing::info!(user = operator.name(), "instrument control released");
    Ok(current(&state))
}

#[cfg(test)]
mod tests {
    use axum::http::{Method, StatusCode};
    use serde_json::json;

    use crate::api::test_support::{call, login, state_with_users};
    use crate::auth::{Operator, require_control};

    #[tokio::test]
    async fn an_operator_takes_and_releases_control() {
        let state = state_with_users().await;
        let anna = login(&state, "anna", "anna-password").await;
        let response = call(&state, Method::GET, "/api/control", Some(&anna), None).await;
        assert_eq!(response.json, json!({"holder": null}));

        // No body at all is the same as `{"force": false}`.
        let response = call(&state, Method::POST, "/api/control/take", Some(&anna), None).await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.json);
        assert_eq!(response.json, json!({"holder": "anna"}));
        let response = call(
            &state,
            Method::POST,
            "/api/control/take",
            Some(&anna),
            Some("{}"),
        )
        .await;
        assert_eq!(
            response.json,
            json!({"holder": "anna"}),
            "taking again is fine"
        );

        let response = call(
            &state,
            Method::POST,
            "/api/control/release",
            Some(&anna),
            None,
        )
        .await;
        assert_eq!(response.status, StatusCode::OK);
        assert_eq!(response.json, json!({"holder": null}));
        assert_eq!(state.control.holder(), None);
    }

    #[tokio::test]
    async fn another_operator_gets_409_unless_forcing_which_is_audited() {
        let state = state_with_users().await;
        let anna = login(&state, "anna", "anna-password").await;
        let bruno = login(&state, "bruno", "bruno-password").await;
        call(&state, Method::POST, "/api/control/take", Some(&anna), None).await;

        let response = call(
            &state,
            Method::POST,
            "/api/control/take",
            Some(&bruno),
            Some(r#"{"force": false}"#),
        )
        .await;
        assert_eq!(response.status, StatusCode::CONFLICT);
        let message = response.json["error"].as_str().expect("message");
        assert!(message.contains("held by 'anna'"), "{message}");
        let response = call(
            &state,
            Method::POST,
            "/api/control/release",
            Some(&bruno),
            None,
        )
        .await;
        assert_eq!(response.status, StatusCode::CONFLICT);
        assert_eq!(
            response.json,
            json!({"error": "you do not hold instrument control ('anna' does)"})
        );
        assert!(
            state
                .storage
                .list_audit(10, None)
                .await
                .expect("audit")
                .is_empty()
        );

        let response = call(
            &state,
            Method::POST,
            "/api/control/take",
            Some(&bruno),
            Some(r#"{"force": true}"#),
        )
        .await;
        assert_eq!(response.status, StatusCode::OK);
        assert_eq!(response.json, json!({"holder": "bruno"}));
        let audit = state.storage.list_audit(10, None).await.expect("audit");
        assert_eq!(audit.len(), 1);
        assert_eq!(audit[0].user, "bruno");
        assert_eq!(audit[0].command, "force_take_control");
        assert_eq!(audit[0].arguments, json!({"from": "anna"}));
        assert!(audit[0].ok);
    }

    #[tokio::test]
    async fn observers_see_the_holder_but_cannot_take_control() {
        let state = state_with_users().await;
        let zoe = login(&state, "zoe", "zoe-password").await;
        let response = call(&state, Method::POST, "/api/control/take", Some(&zoe), None).await;
        assert_eq!(response.status, StatusCode::FORBIDDEN);
        assert_eq!(
            response.json,
            json!({"error": "observers cannot change the instrument"})
        );
        let response = call(&state, Method::GET, "/api/control", Some(&zoe), None).await;
        assert_eq!(response.status, StatusCode::OK);
        assert_eq!(response.json, json!({"holder": null}));
        let response = call(&state, Method::GET, "/api/control", None, None).await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED);
    }

    #[tokio::test]
    async fn a_bad_take_body_is_400() {
        let state = state_with_users().await;
        let anna = login(&state, "anna", "anna-password").await;
        let response = call(
            &state,
            Method::POST,
            "/api/control/take",
            Some(&anna),
            Some(r#"{"force": "yes"}"#),
        )
        .await;
        assert_eq!(response.status, StatusCode::BAD_REQUEST);
        let message = response.json["error"].as_str().expect("message");
        assert!(message.contains("force"), "{message}");
        assert_eq!(state.control.holder(), None);
    }

    #[tokio::test]
    async fn logging_out_releases_the_holders_control() {
        let state = state_with_users().await;
        let anna = login(&state, "anna", "anna-password").await;
        call(&state, Method::POST, "/api/control/take", Some(&anna), None).await;
        call(&state, Method::POST, "/api/logout", Some(&anna), None).await;
        assert_eq!(state.control.holder(), None);
    }

    #[tokio::test]
    async fn require_control_lets_only_the_holder_through() {
        let state = state_with_users().await;
        let anna = Operator(
            state
                .storage
                .verify_password("anna", "anna-password")
                .await
                .expect("verify")
                .expect("anna"),
        );
        let bruno = Operator(
            state
                .storage
                .verify_password("bruno", "bruno-password")
                .await
                .expect("verify")
                .expect("bruno"),
        );
        let err = require_control(&state, &anna).expect_err("nobody holds it");
        assert!(
            err.to_string().contains("take instrument control first"),
            "{err}"
        );
        state.control.take("anna", false).expect("free");
        assert!(require_control(&state, &anna).is_ok());
        let err = require_control(&state, &bruno).expect_err("anna holds it");
        assert!(matches!(err, crate::error::ApiError::Conflict(_)), "{err}");
        assert!(err.to_string().contains("held by 'anna'"), "{err}");
    }
}
