//! The `sessions` table: SHA-256 of login tokens, their user and expiry.

use chrono::{TimeDelta, Utc};
use sqlx::SqlitePool;
use taratura_shared::api::UserInfo;

use crate::auth::token::{is_well_formed, new_session_token, token_hash};
use crate::storage::StorageError;
use crate::storage::rows::parse_role;

pub(super) async fn create(
    pool: &SqlitePool,
    user: &str,
    lifetime: TimeDelta,
) -> Result<String, StorageError> {
    let now = Utc::now().timestamp();
    let expires = now.saturating_add(lifetime.num_seconds());
    let mut transaction = pool.begin().await?;
    sqlx::query("DELETE FROM sessions WHERE expires_unix <= ?")
        .bind(now)
        .execute(&mut *transaction)
        .await?;
    let canonical: Option<String> = sqlx::query_scalar("SELECT name FROM users WHERE name = ?")
        .bind(user)
        .fetch_optional(&mut *transaction)
        .await?;
    let Some(canonical) = canonical else {
        return Err(StorageError::UnknownUser(user.to_string()));
    };
    let token = new_session_token();
    sqlx::query(
        "INSERT INTO sessions (token_sha256, user_name, created_unix, expires_unix) \
         VALUES (?, ?, ?, ?)",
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

pub(super) async fn user_for(
    pool: &SqlitePool,
    token: &str,
) -> Result<Option<UserInfo>, StorageError> {
    if !is_well_formed(token) {
        return Ok(None);
    }
    let row: Option<(String, String)> = sqlx::query_as(
        "SELECT users.name, users.role FROM sessions JOIN users ON users.name = sessions.user_name \
         WHERE sessions.token_sha256 = ? AND sessions.expires_unix > ?",
    )
    .bind(token_hash(token))
    .bind(Utc::now().timestamp())
    .fetch_optional(pool)
    .await?;
    row.map(|(name, role)| {
        let role = parse_role(&name, &role)?;
        Ok(UserInfo { name, role })
    })
    .transpose()
}

pub(super) async fn delete(pool: &SqlitePool, token: &str) -> Result<bool, StorageError> {
    if !is_well_formed(token) {
        return Ok(false);
    }
    let deleted = sqlx::query("DELETE FROM sessions WHERE token_sha256 = ?")
        .bind(token_hash(token))
        .execute(pool)
        .await?;
    Ok(deleted.rows_affected() > 0)
}

pub(super) async fn operator_has_session(
    pool: &SqlitePool,
    user: &str,
) -> Result<bool, StorageError> {
    let count: i64 = sqlx::query_scalar(
        "SELECT COUNT(*) FROM sessions JOIN users ON users.name = sessions.user_name \
         WHERE sessions.user_name = ? AND users.role = 'operator' AND sessions.expires_unix > ?",
    )
    .bind(user)
    .bind(Utc::now().timestamp())
    .fetch_one(pool)
    .await?;
    Ok(count > 0)
}
