//! The `users` table: names, roles and Argon2id password hashes.

use chrono::Utc;
use sqlx::SqlitePool;
use taratura_shared::api::{Role, UserInfo};

use crate::storage::error::is_unique_violation;
use crate::storage::passwords::{decoy_hash, hash_off_thread, verify_off_thread};
use crate::storage::rows::{UserRow, parse_role};
use crate::storage::validate::{check_password, check_user_name};
use crate::storage::{StorageError, UserRecord};

pub(super) async fn create(
    pool: &SqlitePool,
    name: &str,
    role: Role,
    password: &str,
) -> Result<UserRecord, StorageError> {
    check_user_name(name)?;
    check_password(password)?;
    let hash = hash_off_thread(password).await?;
    let created_at = Utc::now();
    sqlx::query("INSERT INTO users (name, role, password_hash, created_at) VALUES (?, ?, ?, ?)")
        .bind(name)
        .bind(role.as_str())
        .bind(hash)
        .bind(created_at)
        .execute(pool)
        .await
        .map_err(|err| {
            if is_unique_violation(&err) {
                StorageError::UserExists(name.to_string())
            } else {
                StorageError::Database(err)
            }
        })?;
    Ok(UserRecord {
        name: name.to_string(),
        role,
        created_at,
    })
}

pub(super) async fn get(pool: &SqlitePool, name: &str) -> Result<Option<UserRecord>, StorageError> {
    sqlx::query_as::<_, UserRow>("SELECT name, role, created_at FROM users WHERE name = ?")
        .bind(name)
        .fetch_optional(pool)
        .await?
        .map(UserRow::into_record)
        .transpose()
}

pub(super) async fn list(pool: &SqlitePool) -> Result<Vec<UserRecord>, StorageError> {
    sqlx::query_as::<_, UserRow>("SELECT name, role, created_at FROM users ORDER BY name")
        .fetch_all(pool)
        .await?
        .into_iter()
        .map(UserRow::into_record)
        .collect()
}

pub(super) async fn count(pool: &SqlitePool) -> Result<u64, StorageError> {
    let count: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM users")
        .fetch_one(pool)
        .await?;
    Ok(u64::try_from(count).unwrap_or(0))
}

pub(super) async fn set_password(
    pool: &SqlitePool,
    name: &str,
    password: &str,
) -> Result<(), StorageError> {
    check_password(password)?;
    let hash = hash_off_thread(password).await?;
    let mut transaction = pool.begin().await?;
    let updated = sqlx::query("UPDATE users SET password_hash = ? WHERE name = ?")
        .bind(hash)
        .bind(name)
        .execute(&mut *transaction)
        .await?;
    if updated.rows_affected() == 0 {
        return Err(StorageError::UnknownUser(name.to_string()));
    }
    // A new password locks out whoever may have learnt the old one.
    sqlx::query("DELETE FROM sessions WHERE user_name = (SELECT name FROM users WHERE name = ?)")
        .bind(name)
        .execute(&mut *transaction)
        .await?;
    transaction.commit().await?;
    Ok(())
}

pub(super) async fn verify_password(
    pool: &SqlitePool,
    name: &str,
    password: &str,
) -> Result<Option<UserInfo>, StorageError> {
    let row: Option<(String, String, String)> =
        sqlx::query_as("SELECT name, role, password_hash FROM users WHERE name = ?")
            .bind(name)
            .fetch_optional(pool)
            .await?;
    let Some((name, role, stored)) = row else {
        verify_off_thread(decoy_hash(), password).await?;
        return Ok(None);
    };
    if !verify_off_thread(stored, password).await? {
        return Ok(None);
    }
    let role = parse_role(&name, &role)?;
    Ok(Some(UserInfo { name, role }))
}
