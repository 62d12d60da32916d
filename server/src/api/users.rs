//! `GET /api/users`: the user list, for operators.

use std::sync::Arc;

use axum::extract::State;
use axum::routing::get;
use axum::{Json, Router};

use crate::AppState;
use crate::auth::Operator;
use crate::error::ApiError;
use crate::storage::UserRecord;

pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/users", get(list))
}

/// All users by name: `[{name, role, created_at}]`.
async fn list(
    State(state): State<Arc<AppState>>,
    _operator: Operator,
) -> Result<Json<Vec<UserRecord>>, ApiError> {
    Ok(Json(state.storage.list_users().await?))
}

#[cfg(test)]
mod tests {
    use axum::http::{Method, StatusCode};
    use serde_json::json;

    use crate::api::test_support::{call, login, state_with_users};

    #[tokio::test]
    async fn operators_get_every_user_by_name() {
        let state = state_with_users().await;
        let cookie = login(&state, "bruno", "bruno-password").await;
        let response = call(&state, Method::GET, "/api/users", Some(&cookie), None).await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.json);
        let users = response.json.as_array().expect("array");
        let summary: Vec<(&str, &str)> = users
            .iter()
            .map(|u| {
                (
                    u["name"].as_str().expect("name"),
                    u["role"].as_str().expect("role"),
                )
            })
            .collect();
        assert_eq!(
            summary,
            [
                ("anna", "operator"),
                ("bruno", "operator"),
                ("zoe", "observer")
            ]
        );
        for user in users {
            let created = user["created_at"].as_str().expect("created_at");
            assert!(
                chrono::DateTime::parse_from_rfc3339(created).is_ok(),
                "{created}"
            );
            assert!(user.get("password_hash").is_none());
        }
    }

    #[tokio::test]
    async fn observers_are_403_and_strangers_401() {
        let state = state_with_users().await;
        let cookie = login(&state, "zoe", "zoe-password").await;
        let response = call(&state, Method::GET, "/api/users", Some(&cookie), None).await;
        assert_eq!(response.status, StatusCode::FORBIDDEN);
        assert_eq!(
            response.json,
            json!({"error": "observers cannot change the instrument"})
        );
        let response = call(&state, Method::GET, "/api/users", None, None).await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED);
    }
}
