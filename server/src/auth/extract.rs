//! Axum extractors for who is asking: [`CurrentUser`] (anyone logged in) and [`Operator`]
//! (logged in with the operator role).

use std::sync::Arc;

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use taratura_shared::api::{Role, UserInfo};

use super::cookie::session_token;
use crate::AppState;
use crate::error::ApiError;

/// The logged-in user of the request; 401 `{"error": ...}` when there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentUser(pub UserInfo);

/// The logged-in user, who must be an operator; 401 when not logged in, 403 for observers.
#[derive(Debug, Clone, PartialEq)]
pub struct Operator(pub UserInfo);

impl CurrentUser {
    pub fn name(&self) -> &str {
        &self.0.name
    }
}

impl Operator {
    pub fn name(&self) -> &str {
        &self.0.name
    }
}

impl FromRequestParts<Arc<AppState>> for CurrentUser {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, Self::Rejection> {
        let Some(token) = session_token(&parts.headers) else {
            return Err(ApiError::Unauthorized("not logged in".into()));
        };
        match state.storage.user_for_session(token).await? {
            Some(user) => Ok(CurrentUser(user)),
            None => Err(ApiError::Unauthorized(
                "the login session has ended: log in again".into(),
            )),
        }
    }
}

impl FromRequestParts<Arc<AppState>> for Operator {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, Self::Rejection> {
        let CurrentUser(user) = CurrentUser::from_request_parts(parts, state).await?;
        match user.role {
            Role::Operator => Ok(Operator(user)),
            Role::Observer => Err(ApiError::Forbidden(
                "observers cannot change the instrument".into(),
            )),
        }
    }
}
