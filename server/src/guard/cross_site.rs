//! Cross-site request forgery: a form or `fetch` on another site, sent by the operator's browser
//! with the operator's cookie. `SameSite=Strict` keeps today's browsers from attaching the
//! cookie, but the server must not depend on every browser and every proxy getting that right:
//! a request that changes something and comes from a page of a foreign origin is refused here,
//! before any handler sees it. Browsers name the page's origin in `Origin` on every such
//! request; clients that are not browsers send none and are judged by their credentials alone.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderMap, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::origin::origin_allowed;
use crate::AppState;
use crate::error::ApiError;

/// The methods that change nothing: everything else may change the instrument or the records.
fn changes_state(method: &Method) -> bool {
    !matches!(
        *method,
        Method::GET | Method::HEAD | Method::OPTIONS | Method::TRACE
    )
}

/// Whether a state-changing request may go on: no `Origin` and no `Sec-Fetch-Site` saying the
/// request is cross-site (a script, the command line, another observatory's archive push), or
/// an `Origin` that is this server's own or one of `--allow-origin`.
pub fn write_allowed(headers: &HeaderMap, extra_allowed: &[String]) -> bool {
    if headers.contains_key(header::ORIGIN) {
        return origin_allowed(headers, extra_allowed);
    }
    // Browsers that send fetch metadata say so even where they leave `Origin` out.
    !headers
        .get("sec-fetch-site")
        .and_then(|value| value.to_str().ok())
        .is_some_and(|site| site.eq_ignore_ascii_case("cross-site"))
}

/// Middleware: refuses a state-changing request from a foreign origin with 403 and its words.
pub async fn refuse_cross_site_writes(
    State(state): State<Arc<AppState>>,
    request: Request,
    next: Next,
) -> Response {
    if changes_state(request.method()) && !write_allowed(request.headers(), &state.allowed_origins)
    {
        let origin = request
            .headers()
            .get(header::ORIGIN)
            .and_then(|value| value.to_str().ok())
            .unwrap_or("a cross-site page")
            .to_string();
        tracing::warn!(method = %request.method(), path = %request.uri().path(), %origin,
            "refused a state-changing request from a foreign origin");
        return ApiError::Forbidden(format!(
            "{} {} sent by a page of {origin} refused: only this server's own pages (and the \
             origins given with --allow-origin) may change anything here",
            request.method(),
            request.uri().path()
        ))
        .into_response();
    }
    next.run(request).await
}

#[cfg(test)]
mod unit {
    use axum::http::HeaderValue;

    use super::*;

    fn headers(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut map = HeaderMap::new();
        map.insert(header::HOST, HeaderValue::from_static("127.0.0.1:8025"));
        for (name, value) in pairs {
            map.insert(*name, HeaderValue::from_str(value).expect("value"));
        }
        map
    }

    #[test]
    fn only_reading_methods_change_nothing() {
        for method in [Method::GET, Method::HEAD, Method::OPTIONS] {
            assert!(!changes_state(&method), "{method}");
        }
        for method in [Method::POST, Method::PUT, Method::PATCH, Method::DELETE] {
            assert!(changes_state(&method), "{method}");
        }
    }

    #[test]
    fn own_pages_and_non_browsers_may_write_foreign_pages_may_not() {
        assert!(write_allowed(&headers(&[]), &[]));
        assert!(write_allowed(
            &headers(&[("origin", "http://127.0.0.1:8025")]),
            &[]
        ));
        assert!(write_allowed(
            &headers(&[("sec-fetch-site", "same-origin")]),
            &[]
        ));
        assert!(!write_allowed(
            &headers(&[("origin", "http://evil.example")]),
            &[]
        ));
        assert!(!write_allowed(&headers(&[("origin", "null")]), &[]));
        assert!(!write_allowed(
            &headers(&[("sec-fetch-site", "cross-site")]),
            &[]
        ));
        let dev = vec!["http://127.0.0.1:8080".to_string()];
        assert!(write_allowed(
            &headers(&[("origin", "http://127.0.0.1:8080")]),
            &dev
        ));
    }
}
