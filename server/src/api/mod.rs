//! JSON API, one router per resource.

use std::sync::Arc;

use axum::Router;

use crate::AppState;

pub mod health;
pub mod reference;

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .merge(health::router())
        .fallback(crate::error::api_not_found)
}
