//! JSON API, one router per resource.

use std::sync::Arc;

use axum::Router;

use crate::AppState;

pub mod auth;
pub mod calibrations;
pub mod control;
pub mod health;
pub mod history;
pub mod json;
pub mod users;

pub mod instrument;
pub mod recordings;
pub mod reference;
#[cfg(test)]
pub(crate) mod test_support;

pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .merge(health::router())
        .merge(crate::live::router())
        .merge(auth::router())
        .merge(users::router())
        .merge(control::router())
        .merge(reference::router())
        .merge(instrument::router())
        .merge(calibrations::router())
        .merge(history::router())
        .merge(recordings::router())
        .fallback(crate::error::api_not_found)
}
