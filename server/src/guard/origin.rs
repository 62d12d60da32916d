//! Which origins may act on this server with a browser's cookie: the server's own (the `Origin`
//! names the `Host` the request was sent to), the ones `--allow-origin` adds, and clients that
//! are not browsers (no `Origin` at all: the command line, a script, another observatory's push).

use axum::http::HeaderMap;
use axum::http::header::{HOST, ORIGIN};

/// True when the request carries no `Origin` (a non-browser client such as a script)
/// or an `Origin` whose host and port are this server's `Host`, or one of `extra_allowed`
/// (full origins like `http://observatory-pc:8080`, e.g. a development server).
pub fn origin_allowed(headers: &HeaderMap, extra_allowed: &[String]) -> bool {
    let Some(origin) = headers.get(ORIGIN) else {
        return true;
    };
    let Ok(origin) = origin.to_str() else {
        return false;
    };
    if extra_allowed
        .iter()
        .any(|allowed| allowed.eq_ignore_ascii_case(origin))
    {
        return true;
    }
    let Some(host) = headers.get(HOST).and_then(|h| h.to_str().ok()) else {
        return false;
    };
    let origin_host = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"))
        .unwrap_or("");
    !origin_host.is_empty() && origin_host.eq_ignore_ascii_case(host)
}

#[cfg(test)]
mod tests {
    use axum::http::HeaderValue;

    use super::*;

    fn headers(origin: Option<&str>, host: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(HOST, HeaderValue::from_str(host).expect("host"));
        if let Some(o) = origin {
            h.insert(ORIGIN, HeaderValue::from_str(o).expect("origin"));
        }
        h
    }

    #[test]
    fn same_origin_and_scripts_are_allowed() {
        assert!(origin_allowed(
            &headers(Some("http://127.0.0.1:8025"), "127.0.0.1:8025"),
            &[]
        ));
        assert!(origin_allowed(&headers(None, "127.0.0.1:8025"), &[]));
    }

    #[test]
    fn foreign_origins_are_refused() {
        let host = "127.0.0.1:8025";
        assert!(!origin_allowed(
            &headers(Some("http://evil.example"), host),
            &[]
        ));
        assert!(!origin_allowed(
            &headers(Some("http://127.0.0.1:9999"), host),
            &[]
        ));
        assert!(!origin_allowed(&headers(Some("null"), host), &[]));
        // A look-alike that merely starts with our host.
        assert!(!origin_allowed(
            &headers(Some("http://127.0.0.1:8025.evil.example"), host),
            &[]
        ));
    }

    #[test]
    fn configured_extra_origins_are_allowed() {
        let extra = vec!["http://127.0.0.1:8080".to_string()];
        assert!(origin_allowed(
            &headers(Some("http://127.0.0.1:8080"), "127.0.0.1:8025"),
            &extra
        ));
    }
}
