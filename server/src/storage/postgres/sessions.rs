//! The `sessions` table: SHA-256 of login tokens, their user and expiry.

use chrono::{TimeDelta, Utc};
use sqlx::PgPool;
use taratura_shared::api::UserInfo;

use crate::auth::token::{is_well_formed, new_session_token, token_hash};
use crate::storage::StorageError;
use crate::storage::rows::parse_role;

/// Longest lifetime honoured (either way): keeps the expiry inside what a time can hold.
const LONGEST_LIFETIME: TimeDelta = TimeDelta::days(100 * 366);

pub(super) async fn create(
    pool: &PgPool,
    user: &str,
    lifetime: TimeDelta,
) -> Result<String, StorageError> {
    let now = Utc::now();
    let expires = now + lifetime.clamp(-LONGEST_LIFETIME, LONGEST_LIFETIME);
    let mut transaction = pool.begin().await?;
    sqlx::query("DELETE FROM sessions WHERE expires_at <= $1")
        .bind(now)
        .execute(&mut *transaction)
        .await?;
    let canonical: Option<String> =
        sqlx::query_scalar("SELECT name FROM users WHERE lower(name) = lower($1)")
            .bind(user)
            .fetch_optional(&mut *transaction)
            .await?;
    let Some(canonical) = canonical else {
        return Err(StorageError::UnknownUser(user.to_string()));
    };
    let token = new_session_token();
    sqlx::query(
        "INSERT INTO sessions (token_sha256, user_name, created_at, expires_at) \
         VALUES ($1, $2, $3, $4)",
    )
    .bind(token_hash(&token))
    .bind(canonical)
    .bind(now)
    .bind(expires)
    .execute(&mut *transaction)
    .await?;
    transaction.commit().await?;
    Ok(token)
}

pub(super) async fn user_for(pool: &PgPool, token: &str) -> Result<Option<UserInfo>, StorageError> {
    if !is_well_formed(token) {
        return Ok(None);
    }
    let row: Option<(String, String)> = sqlx::query_as(
        "SELECT users.name, users.role FROM sessions JOIN users ON users.name = sessions.user_name \
         WHERE sessions.token_sha256 = $1 AND sessions.expires_at > $2",
    )
    .bind(token_hash(token))
    .bind(Utc::now())
    .fetch_optional(pool)
    .await?;
    row.map(|(name, role)| {
        let role = parse_role(&name, &role)?;
        Ok(UserInfo { name, role })
    })
    .transpose()
}

pub(super) async fn delete(pool: &PgPool, token: &str) -> Result<bool, StorageError> {
    if !is_well_formed(token) {
        return Ok(false);
    }
    let deleted = sqlx::query("DELETE FROM sessions WHERE token_sha256 = $1")
        .bind(token_hash(token))
        .execute(pool)
        .await?;
    Ok(deleted.rows_affected() > 0)
}

pub(super) async fn operator_has_session(pool: &PgPool, user: &str) -> Result<bool, StorageError> {
    let count: i64 = sqlx::query_scalar(
        "SELECT COUNT(*) FROM sessions JOIN users ON users.name = sessions.user_name \
         WHERE lower(users.name) = lower($1) AND users.role = 'operator' \
         AND sessions.expires_at > $2",
    )
    .bind(user)
    .bind(Utc::now())
    .fetch_one(pool)
    .await?;
    Ok(count > 0)
}
