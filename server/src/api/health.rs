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
    use axum::http::{Method, StatusCode};

    use crate::AppState;
    use crate::api::test_support::call;

    #[tokio::test]
    async fn health_reports_version_and_shared_value() {
        let state = AppState::for_tests().await;
        let response = call(&state, Method::GET, "/api/health", None, None).await;
        assert_eq!(response.status, StatusCode::OK);
        let json = response.json;
        assert_eq!(json["status"], "ok");
        assert_eq!(json["server_version"], env!("CARGO_PKG_VERSION"));
        let k1 = json["k1_check_nt_per_code"].as_f64().expect("number");
        assert!((k1 - 92_010.0 / 42_000.0).abs() < 1e-12, "k1 {k1}");
    }

    #[tokio::test]
    async fn unknown_api_path_is_a_json_404() {
        let state = AppState::for_tests().await;
        let response = call(&state, Method::GET, "/api/nope", None, None).await;
        assert_eq!(response.status, StatusCode::NOT_FOUND);
        assert!(
            response.json["error"]
                .as_str()
                .expect("message")
                .contains("/api/nope")
        );
    }
}
