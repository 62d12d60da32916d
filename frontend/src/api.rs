//! Calls to the server's JSON API.

use serde::de::DeserializeOwned;

/// GETs `path` and decodes the JSON body, turning every failure into a message for the page.
pub async fn get_json<T: DeserializeOwned>(path: &str) -> Result<T, String> {
    let response = gloo_net::http::Request::get(path)
        .send()
        .await
        .map_err(|e| format!("cannot reach the server: {e}"))?;
    if !response.ok() {
        return Err(format!("{path}: HTTP {}", response.status()));
    }
    response
        .json::<T>()
        .await
        .map_err(|e| format!("{path}: unexpected answer: {e}"))
}
