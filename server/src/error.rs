//! The one error type of the HTTP API: logs the internals, returns a clean JSON message.

use axum::Json;
use axum::extract::OriginalUri;
use axum::extract::rejection::JsonRejection;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::json;

use crate::storage::StorageError;

/// Every handler error; the response is `{"error": message}` with the variant's status.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    #[error("not found: {0}")]
    NotFound(String),
    #[error("{0}")]
    BadRequest(String),
    /// Not logged in (or the session ended): 401.
    #[error("{0}")]
    Unauthorized(String),
    /// Logged in, but the role does not allow it: 403.
    #[error("{0}")]
    Forbidden(String),
    /// The request clashes with the current state (e.g. someone else holds control): 409.
    #[error("{0}")]
    Conflict(String),
    /// A request body over its route's limit: 413.
    #[error("{0}")]
    PayloadTooLarge(String),
    /// Nothing to talk to (no instrument configured, the link is down): 503.
    #[error("{0}")]
    Unavailable(String),
    /// Too many failed logins for a name: 429, with the seconds to wait in `Retry-After`.
    #[error("{message}")]
    TooManyRequests { message: String, retry_after_s: u64 },
    /// The instrument did not do what was asked (timeout, bad answer, read-back mismatch): 502.
    #[error("{0}")]
    Instrument(String),
    #[error("internal error")]
    Internal(#[from] anyhow::Error),
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = match &self {
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::BadRequest(_) => StatusCode::BAD_REQUEST,
            ApiError::Unauthorized(_) => StatusCode::UNAUTHORIZED,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::Conflict(_) => StatusCode::CONFLICT,
            ApiError::PayloadTooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::Unavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::Instrument(_) => StatusCode::BAD_GATEWAY,
            ApiError::TooManyRequests { retry_after_s, .. } => {
                let body = Json(json!({ "error": self.to_string() }));
                let retry = [(axum::http::header::RETRY_AFTER, retry_after_s.to_string())];
                return (StatusCode::TOO_MANY_REQUESTS, retry, body).into_response();
            }
            ApiError::Internal(err) => {
                tracing::error!(error = ?err, "internal error");
                StatusCode::INTERNAL_SERVER_ERROR
            }
        };
        (status, Json(json!({ "error": self.to_string() }))).into_response()
    }
}

/// A body that is not JSON, not the expected shape, or not labelled `application/json`: 400,
/// with axum's explanation (it names the missing field, the line and column...).
impl From<JsonRejection> for ApiError {
    fn from(rejection: JsonRejection) -> Self {
        if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
            return ApiError::PayloadTooLarge(format!(
                "request body too large for this route: {}",
                rejection.body_text()
            ));
        }
        ApiError::BadRequest(format!("invalid request body: {}", rejection.body_text()))
    }
}

/// The caller's mistakes keep their message; the database's problems are internal errors.
impl From<StorageError> for ApiError {
    fn from(err: StorageError) -> Self {
        match err {
            StorageError::UserExists(_) => ApiError::Conflict(err.to_string()),
            StorageError::UnknownUser(_) => ApiError::NotFound(err.to_string()),
            StorageError::InvalidUserName { .. }
            | StorageError::PasswordTooShort { .. }
            | StorageError::PasswordTooLong { .. }
            | StorageError::Coefficients(_) => ApiError::BadRequest(err.to_string()),
            other => ApiError::Internal(anyhow::Error::new(other)),
        }
    }
}

/// Fallback for `/api/*` paths that match no route: a JSON 404 rather than the UI page.
pub async fn api_not_found(OriginalUri(uri): OriginalUri) -> ApiError {
    ApiError::NotFound(format!("no API endpoint at {}", uri.path()))
}
