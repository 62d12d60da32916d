//! JSON API, one router per resource.

use std::sync::Arc;

use axum::Router;

use crate::AppState;

pub mod health;

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .merge(health::router())
        .merge(crate::live::router())
        .fallback(crate::error::api_not_found)
}
