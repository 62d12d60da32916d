//! The router: the API under `/api`, the front end everywhere else, behind the guards.

use std::sync::Arc;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::middleware;
use tower_http::trace::TraceLayer;

use crate::{AppState, api, guard, ui};

/// The whole HTTP application. Tests drive it with `tower::ServiceExt::oneshot`.
pub fn app(state: Arc<AppState>) -> Router {
    with_guards(routes(state.clone()), state)
}

/// The routes every server has; `serve` nests the archive's and the simulator's beside them
/// before [`with_guards`].
pub fn routes(state: Arc<AppState>) -> Router {
    Router::new()
        .nest("/api", api::router())
        .fallback(ui::serve_ui)
        .with_state(state)
}

/// The guards around every route (a layer covers only the routes added before it): the body
/// limit of the routes that set none, the foreign-origin refusal, the security headers.
pub fn with_guards(router: Router, state: Arc<AppState>) -> Router {
    router
        .layer(DefaultBodyLimit::max(guard::BODY_LIMIT))
        .layer(middleware::from_fn_with_state(
            state,
            guard::refuse_cross_site_writes,
        ))
        .layer(middleware::from_fn(guard::security_headers))
        .layer(TraceLayer::new_for_http())
}
