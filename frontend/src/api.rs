//! Calls to the server's JSON API.
//!
//! Every answer is decoded by [`decode`], one decoder for all of them (see
//! `taratura_shared::lean_de`): a second one, e.g. `from_value` or gloo's `Response::json`
//! beside it, would instantiate every answer type's decoder again in the .wasm.

use std::future::Future;
use std::marker::PhantomData;
use std::pin::Pin;

use leptos::prelude::*;
use serde::de::DeserializeOwned;
use taratura_shared::lean_de;

/// Decodes one JSON answer.
pub fn decode<T: DeserializeOwned>(text: &str) -> serde_json::Result<T> {
    lean_de::from_str(text)
}

// The requests themselves are not generic (only the encoding of a body and the decoding of an
// answer are): one copy of each in the .wasm, not one per answer type.

/// GETs `path` and decodes the JSON body, turning every failure into a message for the page.
pub async fn get_json<T: DeserializeOwned>(path: &str) -> Result<T, String> {
    let text = get_ok(path).await?;
    decode(&text).map_err(|e| format!("{path}: unexpected answer: {e}"))
}

/// The body of a successful GET of `path`.
async fn get_ok(path: &str) -> Result<String, String> {
    let response = gloo_net::http::Request::get(path)
        .send()
        .await
        .map_err(|e| format!("cannot reach the server: {e}"))?;
    if !response.ok() {
        return Err(refusal(response, &format!("{path}: ")).await);
    }
    response
        .text()
        .await
        .map_err(|e| format!("{path}: unexpected answer: {e}"))
}

/// POSTs `body` as JSON and decodes the JSON answer; an error answer's `error` text becomes
/// the message.
pub async fn post_json<B: serde::Serialize, T: DeserializeOwned>(
    path: &str,
    body: &B,
) -> Result<T, String> {
    send_json(gloo_net::http::Request::post(path), path, body).await
}

/// PUTs `body` as JSON, as [`post_json`] does.
pub async fn put_json<B: serde::Serialize, T: DeserializeOwned>(
    path: &str,
    body: &B,
) -> Result<T, String> {
    send_json(gloo_net::http::Request::put(path), path, body).await
}

async fn send_json<B: serde::Serialize, T: DeserializeOwned>(
    request: gloo_net::http::RequestBuilder,
    path: &str,
    body: &B,
) -> Result<T, String> {
    let body =
        serde_json::to_string(body).map_err(|e| format!("cannot encode the request: {e}"))?;
    // `null` for an answer without a body (204), decoded by the one decoder of every answer.
    let text = send_ok(request, path, body)
        .await?
        .unwrap_or_else(|| "null".to_string());
    decode(&text).map_err(|e| format!("{path}: unexpected answer: {e}"))
}

/// The body of a successful request with the JSON `body`; `None` for 204 No Content.
async fn send_ok(
    request: gloo_net::http::RequestBuilder,
    path: &str,
    body: String,
) -> Result<Option<String>, String> {
    let response = request
        .header("Content-Type", "application/json")
        .body(body)
        .map_err(|e| format!("cannot encode the request: {e}"))?
        .send()
        .await
        .map_err(|e| format!("cannot reach the server: {e}"))?;
    if !response.ok() {
        return Err(refusal(response, "").await);
    }
    if response.status() == 204 {
        return Ok(None);
    }
    response
        .text()
        .await
        .map(Some)
        .map_err(|e| format!("{path}: unexpected answer: {e}"))
}

/// The message for an error answer: the server's words ("not logged in"), the bare status
/// only where the answer has none (after `prefix`). Not generic, like the requests.
async fn refusal(response: gloo_net::http::Response, prefix: &str) -> String {
    let status = response.status();
    response
        .text()
        .await
        .ok()
        .and_then(|text| error_text(&text))
        .unwrap_or_else(|| format!("{prefix}HTTP {status}"))
}

/// The `error` text of an error answer (`{"error": "…"}`).
fn error_text(text: &str) -> Option<String> {
    decode::<serde_json::Value>(text)
        .ok()
        .and_then(|v| v["error"].as_str().map(str::to_string))
}

/// GETs `path` as text (a converted IAGA-2002 day); an error answer's `error` text becomes the
/// message.
pub async fn get_text(path: &str) -> Result<String, String> {
    let response = gloo_net::http::Request::get(path)
        .send()
        .await
        .map_err(|e| format!("cannot reach the server: {e}"))?;
    let status = response.status();
    let text = response
        .text()
        .await
        .map_err(|e| format!("{path}: unreadable answer: {e}"))?;
    if !(200..300).contains(&status) {
        return Err(error_text(&text).unwrap_or_else(|| format!("{path}: HTTP {status}")));
    }
    Ok(text)
}

/// A JSON answer the page shows: GET `path()` again whenever a signal `path` reads changes,
/// read reactively (`get`) or awaited inside `<Suspense>` (`answer`).
///
/// The resource holds the answer's text, decoded where it is read: one `LocalResource` type for
/// every answer, so Leptos' resource machinery is in the .wasm once instead of once per answer
/// type (≈ 5 KB each).
pub struct Fetched<T> {
    text: LocalResource<Result<Answer, String>>,
    ty: PhantomData<fn() -> T>,
}

/// A successful answer: where it came from (for the message if it does not decode) and its
/// text.
#[derive(Clone)]
struct Answer {
    path: String,
    text: String,
}

type AnswerFuture = Pin<Box<dyn Future<Output = Result<Answer, String>>>>;

impl<T> Clone for Fetched<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Fetched<T> {}

impl<T: DeserializeOwned> Fetched<T> {
    pub fn new(path: impl Fn() -> String + 'static) -> Fetched<T> {
        Fetched {
            text: answers(Box::new(move || fetch(path()))),
            ty: PhantomData,
        }
    }

    /// The answer once it is in (reactive).
    pub fn get(&self) -> Option<Result<T, String>> {
        self.text.with(|answer| answer.as_ref().map(Self::decoded))
    }

    /// The answer, waiting for it (inside `<Suspense>`, as `LocalResource`'s `.await`).
    pub async fn answer(self) -> Result<T, String> {
        Self::decoded(&self.text.await)
    }

    fn decoded(answer: &Result<Answer, String>) -> Result<T, String> {
        let Answer { path, text } = answer.as_ref().map_err(Clone::clone)?;
        decode(text).map_err(|e| format!("{path}: unexpected answer: {e}"))
    }
}

/// The one resource type of every [`Fetched`].
fn answers(fetcher: Box<dyn Fn() -> AnswerFuture>) -> LocalResource<Result<Answer, String>> {
    LocalResource::new(fetcher)
}

fn fetch(path: String) -> AnswerFuture {
    Box::pin(async move {
        let text = get_ok(&path).await?;
        Ok(Answer { path, text })
    })
}
