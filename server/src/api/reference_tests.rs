//! The reference API through the router, as a browser would call it.

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode, header};
use serde_json::{Value, json};
use taratura_shared::api::{ReferenceReading, ReferenceSource};

use crate::AppState;
use crate::api::test_support::{login, state_with_users};

/// Sends `request` through the whole app; without a cookie of its own it goes as the operator
/// `anna`, holding instrument control (the reference feeds her calibration).
async fn call(state: &Arc<AppState>, mut request: Request<Body>) -> (StatusCode, Value) {
    if !request.headers().contains_key(header::COOKIE) {
        let cookie = login(state, "anna", "anna-password").await;
        let take = crate::api::test_support::call(
            state,
            Method::POST,
            "/api/control/take",
            Some(&cookie),
            None,
        )
        .await;
        assert_eq!(take.status, StatusCode::OK, "{}", take.json);
        request
            .headers_mut()
            .insert(header::COOKIE, cookie.parse().expect("cookie header"));
    }
    let response = crate::api::test_support::send(state, request).await;
    (response.status, response.json)
}

fn post(uri: &str, body: impl Into<Body>) -> Request<Body> {
    Request::post(uri).body(body.into()).expect("request")
}

fn get(uri: &str) -> Request<Body> {
    Request::get(uri).body(Body::empty()).expect("request")
}

const IAGA: &str = " Format                 IAGA-2002                                    |
 IAGA CODE              BOU                                          |
DATE       TIME         DOY     BOUH      BOUD      BOUZ      BOUF   |
2026-12-12 10:00:00.000 346     20873.75     -9.99  47477.30  52397.00
2026-12-12 10:01:00.000 346     20873.82    -10.00  47477.23  99999.00
2026-12-12 10:02:00.000 346     20873.94    -10.01  47477.21  52399.00
2026-12-12 10:03:00.000 346     20874.00    -10.02  47477.18  52401.00
";

#[tokio::test]
async fn an_uploaded_file_feeds_the_window() {
    let state = state_with_users().await;
    let (status, body) = call(&state, post("/api/reference/iaga", IAGA)).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(
        body,
        json!({
            "added": 3,
            "readings": 3,
            "skipped": 1,
            "first": "2026-12-12T10:00:00Z",
            "last": "2026-12-12T10:03:00Z",
            "station": "BOU",
        })
    );
    assert_eq!(state.reference.len(), 3);

    let (status, body) = call(
        &state,
        get("/api/reference/window?from=2026-12-12T10:00:00Z&to=2026-12-12T10:02:30Z"),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["count"], 2);
    assert_eq!(body["mean_nt"], 52_398.0);
    assert_eq!(body["min"], 52_397.0);
    assert_eq!(body["max"], 52_399.0);
    let std_dev = body["std_dev_nt"].as_f64().expect("two readings");
    assert!((std_dev - 2f64.sqrt()).abs() < 1e-9, "{std_dev}");
    assert_eq!(body["first"], "2026-12-12T10:00:00Z");
    assert_eq!(body["last"], "2026-12-12T10:02:00Z");

    // An offset with an unescaped `+` (a space once decoded) is understood.
    let (status, body) = call(
        &state,
        get("/api/reference/window?from=2026-12-12T11:02:30+01:00&to=2026-12-12T11:10:00%2B01:00"),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(
        (body["count"].clone(), body["mean_nt"].clone()),
        (json!(1), json!(52_401.0))
    );
    assert_eq!(body["std_dev_nt"], Value::Null);
}

#[tokio::test]
async fn malformed_uploads_are_400_with_the_reason() {
    let state = state_with_users().await;
    let no_f = IAGA.replace("BOUF", "BOUG");
    let (status, body) = call(&state, post("/api/reference/iaga", no_f)).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert_eq!(
        body["error"],
        "no F column: the file has columns H, D, Z, G"
    );

    let broken = IAGA.replace("52399.00", "52x99.00");
    let (status, body) = call(&state, post("/api/reference/iaga", broken)).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let message = body["error"].as_str().expect("message");
    assert!(
        message.starts_with("malformed IAGA-2002 file: line 6: bad number \"52x99.00\""),
        "{message}"
    );
    let (status, _) = call(&state, post("/api/reference/iaga", "not a file")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(state.reference.is_empty(), "nothing stored from bad files");
}

#[tokio::test]
async fn a_manual_reading_is_stored_and_sent_live() {
    let state = state_with_users().await;
    let mut live = state.reference.subscribe();
    let (status, body) = call(
        &state,
        post(
            "/api/reference/manual",
            r#"{"time": "2026-12-12T10:30:00+01:00", "f_nt": 47513.2}"#,
        ),
    )
    .await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    let expected = ReferenceReading {
        time: "2026-12-12T09:30:00Z".parse().expect("time"),
        f_nt: 47_513.2,
        quality: None,
        source: ReferenceSource::Manual,
    };
    assert_eq!(body, serde_json::to_value(&expected).expect("json"));
    assert_eq!(live.try_recv().expect("broadcast"), expected);

    let (status, body) = call(&state, get("/api/reference/recent?n=5")).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(
        body,
        json!([serde_json::to_value(&expected).expect("json")])
    );
}

#[tokio::test]
async fn bad_manual_readings_are_400_naming_the_problem() {
    let state = state_with_users().await;
    let cases = [
        ("{", "bad manual reading: EOF while parsing an object"),
        (
            r#"{"time": "2026-12-12T10:30:00Z"}"#,
            "bad manual reading: missing field `f_nt`",
        ),
        (
            r#"{"time": "2026-12-12T10:30:00Z", "f_nt": "47000"}"#,
            "bad manual reading: invalid type: string \"47000\", expected f64",
        ),
        (
            r#"{"time": "half past ten", "f_nt": 47000}"#,
            "time \"half past ten\" is not an ISO 8601 date and time with offset",
        ),
        (
            r#"{"time": "2026-12-12T10:30:00Z", "f_nt": 470}"#,
            "f_nt 470 nT is outside the plausible range 15000-120000 nT",
        ),
    ];
    for (body, expected) in cases {
        let (status, answer) = call(&state, post("/api/reference/manual", body)).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
        let message = answer["error"].as_str().expect("message");
        assert!(message.starts_with(expected), "{body}: {message}");
    }
    assert!(state.reference.is_empty());
}

#[tokio::test]
async fn recent_lists_the_last_readings_oldest_first() {
    let state = state_with_users().await;
    for minute in 0..5 {
        state
            .reference
            .push(ReferenceReading {
                time: format!("2026-12-12T10:0{minute}:00Z")
                    .parse()
                    .expect("time"),
                f_nt: 47_000.0 + f64::from(minute),
                quality: Some(99),
                source: ReferenceSource::Gsm90,
            })
            .expect("stored");
    }
    let (status, body) = call(&state, get("/api/reference/recent?n=2")).await;
    assert_eq!(status, StatusCode::OK);
    let f: Vec<f64> = body
        .as_array()
        .expect("array")
        .iter()
        .map(|r| r["f_nt"].as_f64().expect("f_nt"))
        .collect();
    assert_eq!(f, [47_003.0, 47_004.0]);
    assert_eq!(body[0]["source"], "gsm90");
    let (_, body) = call(&state, get("/api/reference/recent")).await;
    assert_eq!(body.as_array().expect("array").len(), 5);
    let (status, body) = call(&state, get("/api/reference/recent?n=many")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(
        body["error"].as_str().expect("message").contains("n"),
        "{body}"
    );
}

#[tokio::test]
async fn windows_with_bad_times_or_no_readings() {
    let state = state_with_users().await;
    let (status, body) = call(
        &state,
        get("/api/reference/window?from=yesterday&to=2026-12-12T10:00:00Z"),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(
        body["error"]
            .as_str()
            .expect("message")
            .starts_with("from \"yesterday\" is not an ISO 8601"),
        "{body}"
    );
    let (status, body) = call(
        &state,
        get("/api/reference/window?from=2026-12-12T10:00:00Z"),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(
        body["error"].as_str().expect("message").contains("to"),
        "{body}"
    );
    let (status, body) = call(
        &state,
        get("/api/reference/window?from=2026-12-12T11:00:00Z&to=2026-12-12T10:00:00Z"),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(
        body["error"]
            .as_str()
            .expect("message")
            .contains("before its start"),
        "{body}"
    );
    let (status, body) = call(
        &state,
        get("/api/reference/window?from=2026-12-12T10:00:00Z&to=2026-12-12T11:00:00Z"),
    )
    .await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(
        body["error"],
        "not found: no reference readings between 2026-12-12 10:00:00 UTC and 2026-12-12 11:00:00 UTC"
    );
}

#[tokio::test]
async fn a_one_second_day_file_is_accepted() {
    // 86 400 records: bigger than axum's default 2 MB body limit.
    let mut text = String::from(
        " IAGA CODE              BOU                                          |\n\
         DATE       TIME         DOY     BOUX      BOUY      BOUZ      BOUF   |\n",
    );
    for second in 0..86_400u32 {
        let (h, m, s) = (second / 3600, second / 60 % 60, second % 60);
        text.push_str(&format!(
            "2026-12-12 {h:02}:{m:02}:{s:02}.000 346     20873.75     -9.99  47477.30  52397.33\n"
        ));
    }
    assert!(text.len() > 6_000_000);
    let state = state_with_users().await;
    let (status, body) = call(&state, post("/api/reference/iaga", text)).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["added"], 86_400);
    assert_eq!(body["last"], "2026-12-12T23:59:59Z");
}

#[tokio::test]
async fn observers_cannot_add_reference_readings() {
    let state = state_with_users().await;
    let cookie = login(&state, "zoe", "zoe-password").await;
    let mut request = post(
        "/api/reference/manual",
        r#"{"time": "2026-12-12T10:30:00Z", "f_nt": 47513.2}"#,
    );
    request
        .headers_mut()
        .insert(header::COOKIE, cookie.parse().expect("cookie header"));
    let (status, body) = call(&state, request).await;
    assert_eq!(status, StatusCode::FORBIDDEN, "{body}");
    assert!(state.reference.is_empty());
}

#[tokio::test]
async fn reference_data_need_a_login_to_read_and_control_to_change() {
    let state = state_with_users().await;
    for path in [
        "/api/reference/recent",
        "/api/reference/window?from=2026-12-12T10:00:00Z&to=2026-12-12T10:02:30Z",
    ] {
        let response = crate::api::test_support::call(&state, Method::GET, path, None, None).await;
        assert_eq!(response.status, StatusCode::UNAUTHORIZED, "{path}");
    }
    // An operator without control is told who has it, and nothing is stored.
    let (status, _) = call(&state, get("/api/reference/recent")).await;
    assert_eq!(status, StatusCode::OK, "anna takes control");
    let bruno = login(&state, "bruno", "bruno-password").await;
    let mut request = post(
        "/api/reference/manual",
        r#"{"time": "2026-12-12T10:30:00Z", "f_nt": 47513.2}"#,
    );
    request
        .headers_mut()
        .insert(header::COOKIE, bruno.parse().expect("cookie header"));
    let (status, body) = call(&state, request).await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert!(
        body["error"].as_str().expect("message").contains("anna"),
        "{body}"
    );
    assert!(state.reference.is_empty());
}

#[tokio::test]
async fn reference_changes_are_audited() {
    let state = state_with_users().await;
    let (status, _) = call(&state, post("/api/reference/iaga", IAGA)).await;
    assert_eq!(status, StatusCode::OK);
    let (status, _) = call(
        &state,
        post(
            "/api/reference/manual",
            r#"{"time": "2026-12-12T10:30:00Z", "f_nt": 47513.2}"#,
        ),
    )
    .await;
    assert_eq!(status, StatusCode::CREATED);
    let audit = state.storage.list_audit(10, None).await.expect("audit");
    let commands: Vec<(&str, &str)> = audit
        .iter()
        .map(|e| (e.command.as_str(), e.user.as_str()))
        .collect();
    assert_eq!(
        commands,
        [("reference_manual", "anna"), ("reference_upload", "anna")]
    );
    assert_eq!(audit[0].arguments["f_nt"], 47513.2);
    assert_eq!(audit[1].arguments["added"], 3);
}

#[tokio::test]
async fn a_reading_with_a_wrong_date_is_refused_and_wipes_nothing() {
    let state = state_with_users().await;
    let (status, _) = call(&state, post("/api/reference/iaga", IAGA)).await;
    assert_eq!(status, StatusCode::OK);
    // 2062 for 2026: the store's clock reads 2026-12-13 00:00 in these tests.
    let (status, body) = call(
        &state,
        post(
            "/api/reference/manual",
            r#"{"time": "2062-12-12T10:30:00Z", "f_nt": 47513.2}"#,
        ),
    )
    .await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert!(
        body["error"]
            .as_str()
            .expect("message")
            .starts_with("reading at 2062-12-12 10:30:00 UTC is later than the clock"),
        "{body}"
    );
    assert_eq!(
        state.reference.len(),
        3,
        "the uploaded readings are all still there"
    );

    // A file whose readings all lie before what is kept adds nothing, and says so.
    let old = IAGA
        .replace("2026-12-12", "2026-12-01")
        .replace(" 346 ", " 335 ");
    let (status, body) = call(&state, post("/api/reference/iaga", old)).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    let message = body["error"].as_str().expect("message");
    assert!(
        message.contains("is older than the 48 h kept") && message.contains("nothing was stored"),
        "{message}"
    );
}
