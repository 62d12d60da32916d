//! The front end: the Trunk bundle (`dist/`), embedded in release builds so that deploying to an
//! observatory PC is copying one file, with a single-page-app fallback to `index.html`.

use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

use axum::extract::State;
use axum::http::{HeaderValue, StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use rust_embed::RustEmbed;

use crate::AppState;

/// In debug builds rust-embed reads these files from disk at run time (so `trunk build --watch`
/// is picked up without recompiling the server); in release builds they are inside the binary.
#[derive(RustEmbed)]
#[folder = "$CARGO_MANIFEST_DIR/../dist"]
#[allow_missing = true]
struct Bundle;

const NOT_BUILT: &str = "<!doctype html><html><head><meta charset=\"utf-8\"><title>Taratura</title></head>\
<body><h1>Taratura</h1><p>The front end has not been built into this server. Run <code>make build</code> \
(or <code>make run</code>) and start it again.</p></body></html>";

/// Serves a bundle file, or `index.html` for any other path so that client-side routes
/// (`/calibrate`, `/history`, …) survive a reload.
pub async fn serve_ui(State(state): State<Arc<AppState>>, uri: Uri) -> Response {
    let path = uri.path().trim_start_matches('/');
    let path = if path.is_empty() { "index.html" } else { path };
    if let Some(response) = file_response(&state, path).await {
        return response;
    }
    // A missing asset (a path with an extension) is a real 404; anything else is a client route.
    if Path::new(path).extension().is_some() && path != "index.html" {
        return (StatusCode::NOT_FOUND, format!("no such file: /{path}")).into_response();
    }
    match file_response(&state, "index.html").await {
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

async fn file_response(state: &AppState, path: &str) -> Option<Response> {
    if path.split('/').any(|part| part == "..") {
        return None;
    }
    let body: Cow<'static, [u8]> = match &state.ui_dir {
        Some(dir) => Cow::Owned(tokio::fs::read(dir.join(path)).await.ok()?),
        None => Bundle::get(path)?.data,
    };
    let mime = mime_for(path);
    // Trunk puts a content hash in every asset name except index.html: cache those forever,
    // and always revalidate the page that names them.
    let cache = if path == "index.html" {
        "no-cache"
    } else {
        "public, max-age=31536000, immutable"
    };
    Some(
        (
            [
                (header::CONTENT_TYPE, HeaderValue::from_str(&mime).ok()?),
                (header::CACHE_CONTROL, HeaderValue::from_static(cache)),
            ],
            body,
        )
            .into_response(),
    )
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
