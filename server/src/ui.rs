//! The front end: the Trunk bundle (`dist/`), embedded in release builds so that deploying to an
//! observatory PC is copying one file, with a single-page-app fallback to `index.html`.
//!
//! A remote supervisor may be on a mobile link, so the bundle is sent compressed when the
//! browser accepts it: `build.rs` compresses each file once (brotli and gzip, best level) and
//! names each variant by the SHA-256 of the bytes it expands to. A request looks up the variant
//! of exactly the bytes it would send (embedded, or read from `--ui-dir`), so a stale or
//! missing variant can only mean an uncompressed answer, never a wrong one. Nothing is
//! compressed per request.

use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use rust_embed::RustEmbed;
use sha2::{Digest, Sha256};

use crate::AppState;

/// In debug builds rust-embed reads these files from disk at run time (so `trunk build --watch`
/// is picked up without recompiling the server); in release builds they are inside the binary.
#[derive(RustEmbed)]
#[folder = "$CARGO_MANIFEST_DIR/../dist"]
#[allow_missing = true]
struct Bundle;

/// The compressed variants made by `build.rs`: `<sha256 hex of the original>.br` and `.gz`.
#[derive(RustEmbed)]
#[folder = "$OUT_DIR/compressed"]
#[allow_missing = true]
struct Compressed;

/// A content coding the server can send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Coding {
    Brotli,
    Gzip,
}

impl Coding {
    const fn token(self) -> &'static str {
        match self {
            Coding::Brotli => "br",
            Coding::Gzip => "gzip",
        }
    }

    const fn suffix(self) -> &'static str {
        match self {
            Coding::Brotli => "br",
            Coding::Gzip => "gz",
        }
    }
}

/// The codings `accept_encoding` allows, best first: by the client's q-values, brotli before
/// gzip when equal; a coding with `q=0` (or not listed and not covered by `*`) is refused.
fn acceptable_codings(accept_encoding: Option<&str>) -> Vec<Coding> {
    let Some(header) = accept_encoding else {
        return Vec::new();
    };
    let mut exact: Vec<(String, f32)> = Vec::new();
    let mut any = None;
    for item in header.split(',') {
        let mut parts = item.split(';');
        let name = parts.next().unwrap_or_default().trim().to_ascii_lowercase();
        if name.is_empty() {
            continue;
        }
        let q = parts
            .filter_map(|p| {
                p.trim()
                    .strip_prefix("q=")
                    .or_else(|| p.trim().strip_prefix("Q="))
            })
            .find_map(|v| v.trim().parse::<f32>().ok())
            .unwrap_or(1.0);
        if name == "*" {
            any = Some(q);
        } else {
            exact.push((name, q));
        }
    }
    let q_of = |coding: Coding| {
        exact
            .iter()
            .find(|(name, _)| name == coding.token())
            .map(|(_, q)| *q)
            .or(any)
            .unwrap_or(0.0)
    };
    let mut codings: Vec<(Coding, f32)> = [Coding::Brotli, Coding::Gzip]
        .into_iter()
        .map(|c| (c, q_of(c)))
        .filter(|(_, q)| *q > 0.0)
        .collect();
    // Stable sort: brotli stays first on equal q.
    codings.sort_by(|a, b| b.1.total_cmp(&a.1));
    codings.into_iter().map(|(c, _)| c).collect()
}

/// Whether a file's type is compressed by `build.rs` (its list of extensions).
fn compressible(path: &str) -> bool {
    matches!(
        Path::new(path).extension().and_then(|e| e.to_str()),
        Some("html" | "js" | "css" | "wasm" | "json" | "svg" | "txt" | "map")
    )
}

const NOT_BUILT: &str = "<!doctype html><html><head><meta charset=\"utf-8\"><title>Taratura</title></head>\
<body><h1>Taratura</h1><p>The front end has not been built into this server. Run <code>make build</code> \
(or <code>make run</code>) and start it again.</p></body></html>";

/// Serves a bundle file, or `index.html` for any other path so that client-side routes
/// (`/calibrate`, `/history`, …) survive a reload.
pub async fn serve_ui(
    State(state): State<Arc<AppState>>,
    uri: Uri,
    headers: HeaderMap,
) -> Response {
    let codings = acceptable_codings(
        headers
            .get(header::ACCEPT_ENCODING)
            .and_then(|v| v.to_str().ok()),
    );
    let path = uri.path().trim_start_matches('/');
    let path = if path.is_empty() { "index.html" } else { path };
    if let Some(response) = file_response(&state, path, &codings).await {
        return response;
    }
    // A missing asset (a path with an extension) is a real 404; anything else is a client route.
    if Path::new(path).extension().is_some() && path != "index.html" {
        return (StatusCode::NOT_FOUND, format!("no such file: /{path}")).into_response();
    }
    match file_response(&state, "index.html", &codings).await {
        Some(response) => response,
        None => (
            StatusCode::SERVICE_UNAVAILABLE,
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/html; charset=utf-8"),
            )],
            NOT_BUILT,
        )
            .into_response(),
    }
}

async fn file_response(state: &AppState, path: &str, codings: &[Coding]) -> Option<Response> {
    if path.split('/').any(|part| part == "..") {
        return None;
    }
    let (body, sha256): (Cow<'static, [u8]>, [u8; 32]) = match &state.ui_dir {
        Some(dir) => {
            let bytes = tokio::fs::read(dir.join(path)).await.ok()?;
            let hash = Sha256::digest(&bytes).into();
            (Cow::Owned(bytes), hash)
        }
        None => {
            let file = Bundle::get(path)?;
            (file.data, file.metadata.sha256_hash())
        }
    };
    let mime = mime_for(path);
    // A page's policy allows the inline scripts it has (Trunk's loader), read from the very
    // bytes sent; `guard::security_headers` gives everything else a policy allowing nothing.
    let policy = if mime.starts_with("text/html") {
        let page = String::from_utf8_lossy(&body);
        HeaderValue::from_str(&crate::guard::headers::bundle_page_policy(&page)).ok()
    } else {
        None
    };
    let variant = if compressible(path) {
        let name = hex(&sha256);
        codings.iter().find_map(|coding| {
            Compressed::get(&format!("{name}.{}", coding.suffix())).map(|f| (*coding, f.data))
        })
    } else {
        None
    };
    // Trunk puts a content hash in every asset name except index.html: cache those forever,
    // and always revalidate the page that names them.
    let cache = if path == "index.html" {
        "no-cache"
    } else {
        "public, max-age=31536000, immutable"
    };
    let mut response = match variant {
        Some((coding, compressed)) => {
            let mut response = compressed.into_response();
            response.headers_mut().insert(
                header::CONTENT_ENCODING,
                HeaderValue::from_static(coding.token()),
            );
            response
        }
        None => body.into_response(),
    };
    let headers = response.headers_mut();
    if let Some(policy) = policy {
        headers.insert(header::CONTENT_SECURITY_POLICY, policy);
    }
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_str(&mime).ok()?);
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static(cache));
    if compressible(path) {
        // Caches must keep the compressed and the plain answer apart.
        headers.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
    }
    Some(response)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn mime_for(path: &str) -> String {
    match Path::new(path).extension().and_then(|e| e.to_str()) {
        Some("wasm") => "application/wasm".into(),
        Some("js") => "text/javascript; charset=utf-8".into(),
        Some("html") => "text/html; charset=utf-8".into(),
        Some("css") => "text/css; charset=utf-8".into(),
        _ => mime_guess::from_path(path)
            .first_or_octet_stream()
            .to_string(),
    }
}

#[cfg(test)]
mod tests {
    use axum::body::Body;
    use axum::http::{Request, StatusCode};
    use http_body_util::BodyExt;
    use tower::ServiceExt;

    use crate::{AppState, app};

    fn ui_fixture() -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("temp dir");
        std::fs::write(dir.path().join("index.html"), "<html>index</html>").expect("write");
        std::fs::write(dir.path().join("app-1234.wasm"), b"\0asm").expect("write");
        dir
    }

    async fn get(dir: &tempfile::TempDir, path: &str) -> (StatusCode, String, String) {
        let storage = crate::storage::SqliteStorage::in_memory()
            .await
            .expect("database");
        let state = AppState::new(Some(dir.path().to_path_buf()), std::sync::Arc::new(storage));
        let response = app(state)
            .oneshot(Request::get(path).body(Body::empty()).expect("request"))
            .await
            .expect("response");
        let status = response.status();
        let mime = response
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap_or_default().to_string())
            .unwrap_or_default();
        let body = response
            .into_body()
            .collect()
            .await
            .expect("body")
            .to_bytes();
        (status, mime, String::from_utf8_lossy(&body).into_owned())
    }

    #[tokio::test]
    async fn client_routes_fall_back_to_index() {
        let dir = ui_fixture();
        let (status, mime, body) = get(&dir, "/calibrate/z").await;
        assert_eq!(status, StatusCode::OK);
        assert!(mime.starts_with("text/html"));
        assert_eq!(body, "<html>index</html>");
    }

    #[tokio::test]
    async fn assets_have_their_mime_type_and_missing_ones_404() {
        let dir = ui_fixture();
        let (status, mime, _) = get(&dir, "/app-1234.wasm").await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(mime, "application/wasm");
        let (status, _, _) = get(&dir, "/app-9999.wasm").await;
        assert_eq!(status, StatusCode::NOT_FOUND);
    }

    #[test]
    fn accept_encoding_prefers_brotli_then_gzip_and_honours_q_values() {
        use super::{Coding, acceptable_codings};
        assert_eq!(acceptable_codings(None), vec![]);
        assert_eq!(
            acceptable_codings(Some("gzip, deflate, br, zstd")),
            vec![Coding::Brotli, Coding::Gzip]
        );
        assert_eq!(acceptable_codings(Some("gzip")), vec![Coding::Gzip]);
        assert_eq!(acceptable_codings(Some("identity")), vec![]);
        assert_eq!(acceptable_codings(Some("br;q=0, gzip")), vec![Coding::Gzip]);
        assert_eq!(
            acceptable_codings(Some("gzip;q=1.0, br;q=0.5")),
            vec![Coding::Gzip, Coding::Brotli]
        );
        assert_eq!(
            acceptable_codings(Some("*")),
            vec![Coding::Brotli, Coding::Gzip]
        );
        assert_eq!(
            acceptable_codings(Some("*;q=0.1, gzip;q=0")),
            vec![Coding::Brotli]
        );
        assert_eq!(
            acceptable_codings(Some(" BR ; Q=0.9 ")),
            vec![Coding::Brotli]
        );
    }

    async fn get_with(
        state: std::sync::Arc<AppState>,
        path: &str,
        accept: Option<&str>,
    ) -> (StatusCode, axum::http::HeaderMap, Vec<u8>) {
        let mut request = Request::get(path);
        if let Some(accept) = accept {
            request = request.header("accept-encoding", accept);
        }
        let response = app(state)
            .oneshot(request.body(Body::empty()).expect("request"))
            .await
            .expect("response");
        let status = response.status();
        let headers = response.headers().clone();
        let body = response
            .into_body()
            .collect()
            .await
            .expect("body")
            .to_bytes();
        (status, headers, body.to_vec())
    }

    /// The embedded .wasm, if this build embedded a bundle (`make build` makes one first).
    fn embedded_wasm() -> Option<(String, Vec<u8>)> {
        let name = super::Bundle::iter().find(|p| p.ends_with(".wasm"))?;
        let data = super::Bundle::get(&name)?.data.into_owned();
        Some((name.into_owned(), data))
    }

    #[tokio::test]
    async fn the_wasm_is_sent_compressed_as_accepted_and_expands_to_the_same_bytes() {
        let Some((name, plain)) = embedded_wasm() else {
            eprintln!("no bundle embedded in this build (dist/ was not built): skipped");
            return;
        };
        let storage = std::sync::Arc::new(
            crate::storage::SqliteStorage::in_memory()
                .await
                .expect("database"),
        );
        let state = AppState::new(None, storage);
        let path = format!("/{name}");

        let (status, headers, identity) = get_with(state.clone(), &path, None).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(identity, plain);
        assert!(headers.get("content-encoding").is_none());
        assert_eq!(headers["vary"], "accept-encoding");

        let (_, headers, br) = get_with(state.clone(), &path, Some("gzip, deflate, br")).await;
        assert_eq!(headers["content-encoding"], "br");
        assert_eq!(headers["content-type"], "application/wasm");
        assert_eq!(headers["vary"], "accept-encoding");
        assert!(
            br.len() < plain.len() / 2,
            "{} of {}",
            br.len(),
            plain.len()
        );
        let mut expanded = Vec::new();
        brotli::BrotliDecompress(&mut &br[..], &mut expanded).expect("brotli stream");
        assert_eq!(expanded, plain);

        let (_, headers, gz) = get_with(state.clone(), &path, Some("gzip")).await;
        assert_eq!(headers["content-encoding"], "gzip");
        let mut expanded = Vec::new();
        std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&gz[..]), &mut expanded)
            .expect("gzip stream");
        assert_eq!(expanded, plain);

        let (_, headers, body) = get_with(state, &path, Some("br;q=0, gzip;q=0")).await;
        assert!(headers.get("content-encoding").is_none());
        assert_eq!(body, plain);
    }

    #[tokio::test]
    async fn a_file_without_a_variant_of_its_exact_bytes_is_sent_plain() {
        let dir = ui_fixture();
        // The bundle's own wasm, byte for byte, in a --ui-dir: its variant applies.
        if let Some((name, plain)) = embedded_wasm() {
            std::fs::write(dir.path().join(&name), &plain).expect("write");
            let storage = crate::storage::SqliteStorage::in_memory()
                .await
                .expect("database");
            let state = AppState::new(Some(dir.path().to_path_buf()), std::sync::Arc::new(storage));
            let (_, headers, _) = get_with(state, &format!("/{name}"), Some("br")).await;
            assert_eq!(headers["content-encoding"], "br");
        }
        // Other bytes under a bundle's name: no variant matches them.
        std::fs::write(dir.path().join("app-1234.wasm"), vec![7u8; 4096]).expect("write");
        let storage = crate::storage::SqliteStorage::in_memory()
            .await
            .expect("database");
        let state = AppState::new(Some(dir.path().to_path_buf()), std::sync::Arc::new(storage));
        let (status, headers, body) = get_with(state, "/app-1234.wasm", Some("br, gzip")).await;
        assert_eq!(status, StatusCode::OK);
        assert!(headers.get("content-encoding").is_none());
        assert_eq!(headers["vary"], "accept-encoding");
        assert_eq!(body, vec![7u8; 4096]);
    }

    #[tokio::test]
    async fn path_traversal_is_refused() {
        let dir = ui_fixture();
        let (status, _, body) = get(&dir, "/../Cargo.toml").await;
        assert_ne!(
            body,
            std::fs::read_to_string("Cargo.toml").unwrap_or_default()
        );
        assert!(status == StatusCode::OK || status == StatusCode::NOT_FOUND);
    }
}
