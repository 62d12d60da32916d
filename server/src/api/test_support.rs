//! Helpers for API tests: one request through the whole app, logging in, a populated state.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{HeaderMap, Method, Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::Value;
use taratura_shared::api::Role;
use tower::ServiceExt;

use crate::{AppState, app};

/// Status, headers and the JSON body (`Null` when empty) of one response.
#[derive(Debug)]
pub(crate) struct TestResponse {
    pub status: StatusCode,
    pub headers: HeaderMap,
    pub json: Value,
}

/// Sends one request through [`app`]; `body`, if given, is sent as `application/json`.
pub(crate) async fn call(
    state: &Arc<AppState>,
    method: Method,
    path: &str,
    cookie: Option<&str>,
    body: Option<&str>,
) -> TestResponse {
    let mut request = Request::builder().method(method).uri(path);
    if let Some(cookie) = cookie {
        request = request.header(header::COOKIE, cookie);
    }
    let body = match body {
        Some(text) => {
            request = request.header(header::CONTENT_TYPE, "application/json");
            Body::from(text.to_string())
        }
        None => Body::empty(),
    };
    send(state, request.body(body).expect("request")).await
}

/// Sends a ready-made request through [`app`].
pub(crate) async fn send(state: &Arc<AppState>, request: Request<Body>) -> TestResponse {
    let response = app(state.clone()).oneshot(request).await.expect("response");
    let status = response.status();
    let headers = response.headers().clone();
    let bytes = response
        .into_body()
        .collect()
        .await
        .expect("body")
        .to_bytes();
    let json = if bytes.is_empty() {
        Value::Null
    } else {
        serde_json::from_slice(&bytes).expect("a JSON body")
    };
    TestResponse {
        status,
        headers,
        json,
    }
}

/// Logs in and returns the `Cookie` header value to send with later requests.
pub(crate) async fn login(state: &Arc<AppState>, name: &str, password: &str) -> String {
    let body = serde_json::json!({ "name": name, "password": password }).to_string();
    let response = call(state, Method::POST, "/api/login", None, Some(&body)).await;
    assert_eq!(
        response.status,
        StatusCode::OK,
        "login {name}: {}",
        response.json
    );
    let set_cookie = response.headers[header::SET_COOKIE]
        .to_str()
        .expect("ascii cookie");
    set_cookie
        .split(';')
        .next()
        .expect("name=value")
        .to_string()
}

/// A state with operators `anna` and `bruno` and observer `zoe`, password `<name>-password`.
pub(crate) async fn state_with_users() -> Arc<AppState> {
    let state = AppState::for_tests().await;
    for (name, role) in [
        ("anna", Role::Operator),
        ("bruno", Role::Operator),
        ("zoe", Role::Observer),
    ] {
        state
            .storage
            .create_user(name, role, &format!("{name}-password"))
            .await
            .expect("create user");
    }
    state
}
