//! The router: the API under `/api`, the front end everywhere else.

use std::sync::Arc;

use axum::Router;
use tower_http::trace::TraceLayer;

use crate::{AppState, api, ui};

/// The whole HTTP application. Tests drive it with `tower::ServiceExt::oneshot`.
pub fn app(state: Arc<AppState>) -> Router {
    Router::new()
        .nest("/api", api::router())
        .fallback(ui::serve_ui)
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}
