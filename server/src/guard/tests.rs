//! The guards through the whole app, as a hostile page and as the server's own page send.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode, header};
use serde_json::json;
use tower::ServiceExt;

use crate::AppState;
use crate::api::test_support::{TestResponse, call, login, send, state_with_users};
use crate::storage::{SqliteStorage, UserStore};

const HOST: &str = "127.0.0.1:8025";

/// A request as a browser sends it: to this server's `Host`, from a page of `origin`.
fn from_page(
    method: Method,
    path: &str,
    origin: &str,
    cookie: &str,
    body: Option<&str>,
) -> Request<Body> {
    let builder = Request::builder()
        .method(method)
        .uri(path)
        .header(header::HOST, HOST)
        .header(header::ORIGIN, origin)
        .header(header::COOKIE, cookie);
    match body {
        Some(text) => builder
            .header(header::CONTENT_TYPE, "application/json")
            .body(Body::from(text.to_string())),
        None => builder.body(Body::empty()),
    }
    .expect("request")
}

fn refusal_words(response: &TestResponse) -> String {
    response.json["error"]
        .as_str()
        .unwrap_or_default()
        .to_string()
}

/// A server of its own with one operator, `anna`, set up further by `configure` (an
/// instrument, allowed origins, TLS) before it starts answering.
async fn state_with_anna(configure: impl FnOnce(&mut AppState)) -> Arc<AppState> {
    let storage = SqliteStorage::in_memory().await.expect("database");
    storage
        .create_user(
            "anna",
            taratura_shared::api::Role::Operator,
            "anna-password",
        )
        .await
        .expect("user");
    let mut state = AppState::build(None, Arc::new(storage));
    configure(&mut state);
    Arc::new(state)
}

#[tokio::test]
async fn a_foreign_page_cannot_take_control_with_the_operators_cookie() {
    let state = state_with_users().await;
    let anna = login(&state, "anna", "anna-password").await;
    let evil = send(
        &state,
        from_page(
            Method::POST,
            "/api/control/take",
            "http://evil.example",
            &anna,
            None,
        ),
    )
    .await;
    assert_eq!(evil.status, StatusCode::FORBIDDEN, "{}", evil.json);
    let words = refusal_words(&evil);
    assert!(
        words.contains("http://evil.example") && words.contains("/api/control/take"),
        "{words}"
    );
    assert_eq!(state.control.holder(), None, "control was taken");

    // The same request from the server's own page goes through.
    let own = send(
        &state,
        from_page(
            Method::POST,
            "/api/control/take",
            &format!("http://{HOST}"),
            &anna,
            None,
        ),
    )
    .await;
    assert_eq!(own.status, StatusCode::OK, "{}", own.json);
    assert_eq!(state.control.holder().as_deref(), Some("anna"));
}

#[tokio::test]
async fn a_foreign_page_cannot_set_a_dac_code_and_nothing_is_audited() {
    use crate::instrument::tests::fake::{FakeConfig, connect};

    let (instrument, _received) = connect(FakeConfig::default()).await;
    let state = state_with_anna(|state| state.instrument = Some(instrument)).await;
    let anna = login(&state, "anna", "anna-password").await;
    state.control.take("anna", false).expect("free");

    let body = json!({"command": "set_dac", "axis": "x", "code": 1234}).to_string();
    for origin in [
        "http://evil.example",
        "null",
        "http://127.0.0.1:8025.evil.example",
    ] {
        let response = send(
            &state,
            from_page(
                Method::POST,
                "/api/instrument/commands",
                origin,
                &anna,
                Some(&body),
            ),
        )
        .await;
        assert_eq!(
            response.status,
            StatusCode::FORBIDDEN,
            "{origin}: {}",
            response.json
        );
    }
    let audit = state.storage.list_audit(10, None).await.expect("audit");
    assert!(
        audit.is_empty(),
        "a refused command reached the audit: {audit:?}"
    );
}

#[tokio::test]
async fn an_allowed_development_origin_may_write_and_scripts_without_origin_too() {
    let state = state_with_anna(|state| {
        state.allowed_origins = vec!["http://127.0.0.1:8080".into()];
    })
    .await;
    // `login` sends no Origin, as a script does.
    let anna = login(&state, "anna", "anna-password").await;
    let dev = send(
        &state,
        from_page(
            Method::POST,
            "/api/control/take",
            "http://127.0.0.1:8080",
            &anna,
            None,
        ),
    )
    .await;
    assert_eq!(dev.status, StatusCode::OK, "{}", dev.json);
    // A cross-site request without Origin, told by its fetch metadata, is refused too.
    let request = Request::post("/api/control/release")
        .header(header::HOST, HOST)
        .header(header::COOKIE, &anna)
        .header("sec-fetch-site", "cross-site")
        .body(Body::empty())
        .expect("request");
    let response = send(&state, request).await;
    assert_eq!(response.status, StatusCode::FORBIDDEN, "{}", response.json);
    assert_eq!(state.control.holder().as_deref(), Some("anna"));
}

#[tokio::test]
async fn every_answer_carries_the_security_headers() {
    let state = state_with_users().await;
    for (method, path) in [
        (Method::GET, "/api/health"),
        (Method::GET, "/api/me"),
        (Method::POST, "/api/no-such-route"),
    ] {
        let response = call(&state, method.clone(), path, None, None).await;
        let headers = &response.headers;
        assert_eq!(headers[header::X_CONTENT_TYPE_OPTIONS], "nosniff", "{path}");
        assert_eq!(headers[header::X_FRAME_OPTIONS], "DENY", "{path}");
        assert_eq!(headers[header::REFERRER_POLICY], "no-referrer", "{path}");
        assert_eq!(
            headers[header::CONTENT_SECURITY_POLICY],
            crate::guard::headers::NOTHING_POLICY,
            "{path}"
        );
    }
}

#[tokio::test]
async fn bodies_are_bounded_per_route() {
    let state = state_with_users().await;
    // A login is a few bytes: a megabyte is refused before it is parsed.
    let big = format!(
        "{{\"name\": \"anna\", \"password\": \"{}\"}}",
        "x".repeat(1024 * 1024)
    );
    let response = crate::app(state.clone())
        .oneshot(
            Request::post("/api/login")
                .header(header::CONTENT_TYPE, "application/json")
                .body(Body::from(big))
                .expect("request"),
        )
        .await
        .expect("response")
        .status();
    assert_eq!(response, StatusCode::PAYLOAD_TOO_LARGE);
    // A body just under the limit is read (and refused for what it says).
    let fits = format!(
        "{{\"name\": \"anna\", \"password\": \"{}\"}}",
        "x".repeat(crate::guard::BODY_LIMIT - 100)
    );
    let response = call(&state, Method::POST, "/api/login", None, Some(&fits)).await;
    assert_ne!(
        response.status,
        StatusCode::PAYLOAD_TOO_LARGE,
        "{}",
        response.json
    );
    assert!(response.status.is_client_error(), "{}", response.json);
}

#[tokio::test]
async fn the_session_cookie_is_secure_under_tls_only() {
    let body = json!({"name": "anna", "password": "anna-password"}).to_string();
    for https in [false, true] {
        let state = state_with_anna(|state| state.https = https).await;
        let response = call(&state, Method::POST, "/api/login", None, Some(&body)).await;
        assert_eq!(response.status, StatusCode::OK, "{}", response.json);
        let cookie = response.headers[header::SET_COOKIE]
            .to_str()
            .expect("ascii");
        assert!(
            cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
            "{cookie}"
        );
        assert_eq!(
            cookie.ends_with("; Secure"),
            https,
            "https {https}: {cookie}"
        );
    }
}
