//! The security headers of every answer, and the Content-Security-Policy of the pages.
//!
//! The front end is Trunk's bundle: its `index.html` starts the wasm from one inline module
//! script, and the wasm needs `'wasm-unsafe-eval'` to be compiled. Everything else (scripts,
//! style sheets, catalogues, the live WebSocket) comes from this server. So a page's policy
//! allows exactly the inline scripts and `<style>`s the page carries, by their SHA-256 — no
//! `'unsafe-inline'` or `'unsafe-eval'` for scripts — and answers that are not pages get a
//! policy that allows nothing. One concession: `style` attributes (`style-src-attr`), which
//! run no script. The interface's own components set none (the progress bar and the gauges
//! are SVG geometry), but the charts' library does: plotters measures every label with a
//! temporary `<span>` whose font is set by a style attribute (plotters 0.3.7,
//! `style/font/web.rs`), and refused, the labels are laid out in the wrong font size.
//! `<style>` elements and style sheets from elsewhere stay refused.

use axum::extract::Request;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::middleware::Next;
use axum::response::Response;
use base64::Engine as _;
use sha2::{Digest, Sha256};

/// The policy of every answer that does not set its own (JSON, files, errors): nothing may be
/// loaded, run or framed by it.
pub const NOTHING_POLICY: &str =
    "default-src 'none'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'";

/// Middleware: `nosniff`, no framing, no referrer, and [`NOTHING_POLICY`] unless the handler
/// gave the answer a policy of its own.
pub async fn security_headers(request: Request, next: Next) -> Response {
    let mut response = next.run(request).await;
    add_security_headers(response.headers_mut());
    response
}

fn add_security_headers(headers: &mut HeaderMap) {
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    headers.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    headers.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    if !headers.contains_key(header::CONTENT_SECURITY_POLICY) {
        headers.insert(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(NOTHING_POLICY),
        );
    }
}

/// `'sha256-…'`: how a policy names one inline script or style.
fn hash_source(content: &str) -> String {
    let digest = Sha256::digest(content.as_bytes());
    format!(
        "'sha256-{}'",
        base64::engine::general_purpose::STANDARD.encode(digest)
    )
}

/// The policy of a page of this server whose inline `<script>`s and `<style>`s are `scripts`
/// and `styles` (their text exactly as between the tags).
pub fn document_policy(scripts: &[&str], styles: &[&str]) -> String {
    let hashes = |items: &[&str]| -> String {
        items
            .iter()
            .map(|text| format!(" {}", hash_source(text)))
            .collect()
    };
    format!(
        "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'{}; style-src 'self'{}; \
         style-src-attr 'unsafe-inline'; img-src 'self' data:; connect-src 'self'; \
         object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'none'",
        hashes(scripts),
        hashes(styles)
    )
}

/// The policy of a page that runs nothing (a certificate): its inline styles, by hash, and
/// images in `data:` URLs; nothing else is loaded.
pub fn static_page_policy(styles: &[&str]) -> String {
    let styles: String = styles
        .iter()
        .map(|text| format!(" {}", hash_source(text)))
        .collect();
    format!(
        "default-src 'none'; style-src{styles}; img-src data:; base-uri 'none'; \
         form-action 'none'; frame-ancestors 'none'"
    )
}

/// The policy of an HTML page of the bundle: its inline scripts and styles found in the text.
/// The page is Trunk's output of our own `frontend/index.html`, not arbitrary HTML: tags are
/// lower case and an inline script is a `<script` tag without `src`.
pub fn bundle_page_policy(html: &str) -> String {
    let scripts = inline_contents(html, "script");
    let styles = inline_contents(html, "style");
    document_policy(&scripts, &styles)
}

/// The text inside each `<tag …>…</tag>` that has no `src` attribute.
fn inline_contents<'a>(html: &'a str, tag: &str) -> Vec<&'a str> {
    let open = format!("<{tag}");
    let close = format!("</{tag}>");
    let mut found = Vec::new();
    let mut rest = html;
    while let Some(start) = rest.find(&open) {
        let after_name = &rest[start + open.len()..];
        // `<scripts>` or `<style-x>` are other tags.
        if !after_name.starts_with(['>', ' ', '\t', '\n', '\r']) {
            rest = after_name;
            continue;
        }
        let Some(tag_end) = after_name.find('>') else {
            break;
        };
        let attributes = &after_name[..tag_end];
        let body = &after_name[tag_end + 1..];
        let Some(body_end) = body.find(&close) else {
            break;
        };
        if !attributes.contains("src=") {
            found.push(&body[..body_end]);
        }
        rest = &body[body_end + close.len()..];
    }
    found
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn the_hash_is_the_one_browsers_compute() {
        // The CSP specification's own example: alert('Hello, world.');
        assert_eq!(
            hash_source("alert('Hello, world.');"),
            "'sha256-qznLcsROx4GACP2dm0UCKCzCG+HiZ1guq6ZZDob/Tng='"
        );
    }

    #[test]
    fn inline_scripts_and_styles_are_found_and_external_ones_are_not() {
        let html = "<head><script type=\"module\" src=\"/a.js\"></script>\
                    <script type=\"module\">import init from '/x.js';\nawait init();</script>\
                    <style>body{margin:0}</style><scripts>no</scripts></head>";
        assert_eq!(
            inline_contents(html, "script"),
            vec!["import init from '/x.js';\nawait init();"]
        );
        assert_eq!(inline_contents(html, "style"), vec!["body{margin:0}"]);
        let policy = bundle_page_policy(html);
        assert!(policy.contains(&hash_source("import init from '/x.js';\nawait init();")));
        assert!(policy.contains(&hash_source("body{margin:0}")));
        let script_src = directive(&policy, "script-src");
        let style_src = directive(&policy, "style-src");
        assert!(!script_src.contains("unsafe-inline"), "{policy}");
        assert!(!style_src.contains("unsafe-inline"), "{policy}");
        assert!(!policy.contains("'unsafe-eval'"), "{policy}");
        assert_eq!(directive(&policy, "style-src-attr"), "'unsafe-inline'");
        // … and only there.
        assert_eq!(policy.matches("'unsafe-inline'").count(), 1, "{policy}");
        assert!(policy.contains("'wasm-unsafe-eval'"), "{policy}");
        assert!(policy.contains("frame-ancestors 'none'"), "{policy}");
    }

    /// The sources of one directive of a policy.
    fn directive<'a>(policy: &'a str, name: &str) -> &'a str {
        policy
            .split(';')
            .map(str::trim)
            .find_map(|d| d.strip_prefix(name)?.strip_prefix(' '))
            .unwrap_or_else(|| panic!("no {name} in {policy}"))
    }

    #[test]
    fn an_unclosed_tag_ends_the_scan_without_a_panic() {
        assert!(inline_contents("<script>never closed", "script").is_empty());
        assert!(inline_contents("<script", "script").is_empty());
    }

    #[test]
    fn a_handlers_own_policy_is_kept_and_the_rest_added() {
        let mut headers = HeaderMap::new();
        headers.insert(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static("default-src 'self'"),
        );
        add_security_headers(&mut headers);
        assert_eq!(
            headers[header::CONTENT_SECURITY_POLICY],
            "default-src 'self'"
        );
        assert_eq!(headers[header::X_CONTENT_TYPE_OPTIONS], "nosniff");
        assert_eq!(headers[header::X_FRAME_OPTIONS], "DENY");
        let mut bare = HeaderMap::new();
        add_security_headers(&mut bare);
        assert_eq!(bare[header::CONTENT_SECURITY_POLICY], NOTHING_POLICY);
    }
}
