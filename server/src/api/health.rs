//! `GET /api/health`: is the server up, which version, and a check value from the shared core.

use std::sync::Arc;

use axum::{Json, Router, routing::get};
use taratura_shared::api::{Health, k1_check_value};

use crate::AppState;

pub fn router() -> Router<Arc<AppState>> {
    Router::new().route("/health", get(health))
}

async fn health() -> Json<Health> {
    Json(Health {
        status: "ok".into(),
        server_version: env!("CARGO_PKG_VERSION").into(),
        shared_version: taratura_shared::VERSION.into(),
        k1_check_nt_per_code: k1_check_value(),
    })
}

#[cfg(test)]
mod tests {
    use axum::body::Body;
    use axum::http::{Request, StatusCode};
    use http_body_util::BodyExt;
    use tower::ServiceExt;

    use crate::{AppState, app};

    #[tokio::test]
    async fn health_reports_version_and_shared_value() {
        let response = app(AppState::for_tests().await)
            .oneshot(
                Request::get("/api/health")
                    .body(Body::empty())
                    .expect("request"),
            )
            .await
            .expect("response");
        assert_eq!(response.status(), StatusCode::OK);
        let body = response
            .into_body()
            .collect()
            .await
            .expect("body")
            .to_bytes();
        let json: serde_json::Value = serde_json::from_slice(&body).expect("json");
        assert_eq!(json["status"], "ok");
        assert_eq!(json["server_version"], env!("CARGO_PKG_VERSION"));
        let k1 = json["k1_check_nt_per_code"].as_f64().expect("number");
        assert!((k1 - 92_010.0 / 42_000.0).abs() < 1e-12, "k1 {k1}");
    }

    #[tokio::test]
    async fn unknown_api_path_is_a_json_404() {
        let response = app(AppState::for_tests().await)
            .oneshot(
                Request::get("/api/nope")
                    .body(Body::empty())
                    .expect("request"),
            )
            .await
            .expect("response");
        assert_eq!(response.status(), StatusCode::NOT_FOUND);
        let body = response
            .into_body()
            .collect()
            .await
            .expect("body")
            .to_bytes();
        let json: serde_json::Value = serde_json::from_slice(&body).expect("json");
        assert!(
            json["error"]
                .as_str()
                .expect("message")
                .contains("/api/nope")
        );
    }
}
