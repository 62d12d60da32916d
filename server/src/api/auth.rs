//! `POST /api/login`, `POST /api/logout`, `GET /api/me`.

use std::sync::Arc;
use std::time::Instant;

use anyhow::anyhow;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use taratura_shared::api::{LoginRequest, UserInfo};

use super::json::ApiJson;
use crate::AppState;
use crate::auth::cookie::{clear_session_cookie, session_token, set_session_cookie};
use crate::auth::throttle::Refusal;
use crate::auth::{CurrentUser, SESSION_LIFETIME};
use crate::error::ApiError;
use crate::storage::validate::check_user_name;

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/login", post(login))
        .route("/logout", post(logout))
        .route("/me", get(me))
}

/// Checks the password, starts a session, sets the cookie and answers with the user.
async fn login(
    State(state): State<Arc<AppState>>,
    ApiJson(request): ApiJson<LoginRequest>,
) -> Result<Response, ApiError> {
    // A name that cannot exist is told so, and takes no room in the throttle.
    check_user_name(&request.name).map_err(|error| ApiError::BadRequest(error.to_string()))?;
    // A locked name is refused before its password is even hashed.
    let lock = match state.login_throttle.begin(&request.name, Instant::now()) {
        Ok(lock) => lock,
        Err(refusal) => {
            let (wait, message) = match refusal {
                Refusal::Locked(wait) => (
                    wait,
                    format!("too many failed logins as '{}'", request.name),
                ),
                Refusal::Saturated(wait) => {
                    (wait, "too many failed logins on this server".to_string())
                }
            };
            let seconds = wait.as_secs() + 1;
            tracing::warn!(name = ?request.name, seconds, "login refused: locked after failures");
            return Err(ApiError::TooManyRequests {
                message: format!("{message}: try again in {seconds} s"),
                retry_after_s: seconds,
            });
        }
    };
    let Some(user) = state
        .storage
        .verify_password(&request.name, &request.password)
        .await?
    else {
        tracing::warn!(name = ?request.name, locked_s = lock.map(|l| l.as_secs()), "login refused");
        // Which of the two was wrong is not told.
        let message = match lock {
            Some(lock) => format!(
                "wrong user name or password; after repeated failures, logins as '{}' are \
                 paused for {} s",
                request.name,
                lock.as_secs()
            ),
            None => "wrong user name or password".into(),
        };
        return Err(ApiError::Unauthorized(message));
    };
    state.login_throttle.succeeded(&request.name);
    let token = state
        .storage
        .create_session(&user.name, SESSION_LIFETIME)
        .await?;
    let cookie = set_session_cookie(&token, SESSION_LIFETIME, state.https)
        .ok_or_else(|| anyhow!("a session token is not a valid header value"))?;
    tracing::info!(user = %user.name, role = user.role.as_str(), "logged in");
    Ok(([(header::SET_COOKIE, cookie)], Json(user)).into_response())
}

/// Ends the session (if any), releases instrument control if this user held it, clears the
/// cookie. Always succeeds: logging out twice is not an error.
async fn logout(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    if let Some(token) = session_token(&headers) {
        if let Some(user) = state.storage.user_for_session(token).await? {
            if state.control.release_if_held_by(&user.name) {
                state.publish_controller();
                tracing::info!(user = %user.name, "instrument control released on logout");
            }
            tracing::info!(user = %user.name, "logged out");
        }
        state.storage.delete_session(token).await?;
    }
    Ok((
        StatusCode::NO_CONTENT,
        [(header::SET_COOKIE, clear_session_cookie())],
    )
        .into_response())
}

async fn me(CurrentUser(user): CurrentUser) -> Json<UserInfo> {
    Json(user)
}

#[cfg(test)]
mod tests {
    use axum::http::{Method, StatusCode, header};
    use serde_json::json;

    use crate::api::test_support::{call, login, state_with_users};

    #[tokio::test]
    async fn login_sets_an_http_only_strict_cookie_and_returns_the_user() {
        let state = state_with_users().await;
        let response = call(
            &state,
            Method::POST,
            "/api/login",
            None,
            Some(r#"{"name": "anna", "password": "anna-password"}"#),
        )
        .await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.json);
        assert_eq!(response.json, json!({"name": "anna", "role": "operator"}));
        let cookie = response.headers[header::SET_COOKIE]
            .to_str()
            .expect("ascii");
        let (pair, attributes) = cookie.split_once("; ").expect("attributes");
        let token = pair.strip_prefix("taratura_session=").expect("our cookie");
        assert_eq!(token.len(), 64);
        assert_eq!(
            attributes,
            "HttpOnly; SameSite=Strict; Path=/; Max-Age=604800"
        );
    }

    #[tokio::test]
    async fn repeated_wrong_passwords_lock_the_name_for_a_while() {
        let state = state_with_users().await;
        let attempt = |name: &'static str, password: &'static str| {
            let state = state.clone();
            async move {
                let body = format!(r#"{{"name": "{name}", "password": "{password}"}}"#);
                call(&state, Method::POST, "/api/login", None, Some(&body)).await
            }
        };
        for _ in 0..crate::auth::throttle::FREE_ATTEMPTS {
            let response = attempt("anna", "guess").await;
            assert_eq!(response.status, StatusCode::UNAUTHORIZED);
            assert_eq!(
                response.json,
                json!({"error": "wrong user name or password"})
            );
        }
        let response = attempt("anna", "guess").await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED);
        assert_eq!(
            response.json["error"],
            "wrong user name or password; after repeated failures, logins as 'anna' are \
             paused for 30 s"
        );
        // Now even the right password waits, and the client is told how long.
        let response = attempt("anna", "anna-password").await;
        assert_eq!(response.status, StatusCode::TOO_MANY_REQUESTS);
        let retry: u64 = response.headers[header::RETRY_AFTER]
            .to_str()
            .expect("ascii")
            .parse()
            .expect("seconds");
        assert!((1..=31).contains(&retry), "{retry}");
        assert_eq!(
            response.json["error"],
            format!("too many failed logins as 'anna': try again in {retry} s")
        );
        // Another spelling of the same account shares its lock.
        assert_eq!(
            attempt("ANNA", "anna-password").await.status,
            StatusCode::TOO_MANY_REQUESTS
        );
        // A name that cannot exist is told so.
        let response = attempt("anna admin", "x").await;
        assert_eq!(response.status, StatusCode::BAD_REQUEST);
        assert!(
            response.json["error"]
                .as_str()
                .expect("message")
                .contains("only letters, digits"),
            "{}",
            response.json
        );
        // Other accounts are not affected.
        assert_eq!(attempt("zoe", "zoe-password").await.status, StatusCode::OK);
    }

    #[tokio::test]
    async fn me_answers_who_is_logged_in() {
        let state = state_with_users().await;
        let cookie = login(&state, "zoe", "zoe-password").await;
        let response = call(&state, Method::GET, "/api/me", Some(&cookie), None).await;
        assert_eq!(response.status, StatusCode::OK);
        assert_eq!(response.json, json!({"name": "zoe", "role": "observer"}));
    }

    #[tokio::test]
    async fn me_without_or_with_a_bad_session_is_401_json() {
        let state = state_with_users().await;
        let response = call(&state, Method::GET, "/api/me", None, None).await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED);
        assert_eq!(response.json, json!({"error": "not logged in"}));
        let forged = format!("taratura_session={}", "a".repeat(64));
        let response = call(&state, Method::GET, "/api/me", Some(&forged), None).await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED);
        assert_eq!(
            response.json,
            json!({"error": "the login session has ended: log in again"})
        );
    }

    #[tokio::test]
    async fn a_wrong_password_or_unknown_user_is_401_without_a_cookie() {
        let state = state_with_users().await;
        for body in [
            r#"{"name": "anna", "password": "zoe-password"}"#,
            r#"{"name": "nobody", "password": "anna-password"}"#,
        ] {
            let response = call(&state, Method::POST, "/api/login", None, Some(body)).await;
            assert_eq!(response.status, StatusCode::UNAUTHORIZED, "{body}");
            assert_eq!(
                response.json,
                json!({"error": "wrong user name or password"})
            );
            assert!(response.headers.get(header::SET_COOKIE).is_none());
        }
    }

    #[tokio::test]
    async fn bad_login_bodies_are_400_json_naming_the_problem() {
        let state = state_with_users().await;
        let cases = [
            (r#"{"name": "anna"}"#, "missing field `password`"),
            ("{name: anna}", "line 1 column 2"),
            (
                r#"{"name": "anna", "password": "x", "role": "operator"}"#,
                "unknown field `role`",
            ),
        ];
        for (body, expected) in cases {
            let response = call(&state, Method::POST, "/api/login", None, Some(body)).await;
            assert_eq!(response.status, StatusCode::BAD_REQUEST, "{body}");
            let message = response.json["error"].as_str().expect("message");
            assert!(message.starts_with("invalid request body: "), "{message}");
            assert!(message.contains(expected), "{body}: {message}");
        }
    }

    #[tokio::test]
    async fn logout_ends_the_session_and_clears_the_cookie() {
        let state = state_with_users().await;
        let cookie = login(&state, "anna", "anna-password").await;
        let response = call(&state, Method::POST, "/api/logout", Some(&cookie), None).await;
        assert_eq!(response.status, StatusCode::NO_CONTENT);
        let cleared = response.headers[header::SET_COOKIE]
            .to_str()
            .expect("ascii");
        assert!(cleared.starts_with("taratura_session=;"), "{cleared}");
        assert!(cleared.contains("Max-Age=0"), "{cleared}");
        let response = call(&state, Method::GET, "/api/me", Some(&cookie), None).await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED);
        // Again, and without any cookie: still fine.
        let response = call(&state, Method::POST, "/api/logout", Some(&cookie), None).await;
        assert_eq!(response.status, StatusCode::NO_CONTENT);
        let response = call(&state, Method::POST, "/api/logout", None, None).await;
        assert_eq!(response.status, StatusCode::NO_CONTENT);
    }
}
