//! Users and their logins: the `users` table (names, roles, Argon2id password hashes) and the
//! `sessions` table (SHA-256 of login tokens, their user and expiry).
//!
//! Names are unique without regard to ASCII case (a unique index on `lower(name)`), and every
//! lookup compares `lower(name) = lower($1)`: `Anna` logs in as `anna`; results carry the name
//! as created.

use async_trait::async_trait;
use chrono::{SubsecRound, TimeDelta, Utc};
use taratura_shared::api::{Role, UserInfo};

use macro_rules_attribute::apply;

use super::{Dialect, Store, for_every_backend};
use crate::auth::token::{is_well_formed, new_session_token, token_hash};
use crate::storage::error::is_unique_violation;
use crate::storage::passwords::{decoy_hash, hash_off_thread, verify_off_thread};
use crate::storage::rows::{UserRow, parse_role};
use crate::storage::validate::{check_password, check_user_name};
use crate::storage::{StorageError, UserRecord};

/// Longest session lifetime honoured (either way): keeps the expiry inside what a time can hold.
const LONGEST_LIFETIME: TimeDelta = TimeDelta::days(100 * 366);

/// The users of this server and their login sessions.
#[async_trait]
pub trait UserStore: Send + Sync {
    /// Creates a user; the password is checked ([`crate::storage::validate::check_password`])
    /// and stored only as an Argon2id hash.
    async fn create_user(
        &self,
        name: &str,
        role: Role,
        password: &str,
    ) -> Result<UserRecord, StorageError>;
    async fn get_user(&self, name: &str) -> Result<Option<UserRecord>, StorageError>;
    /// All users, by name (without regard to case).
    async fn list_users(&self) -> Result<Vec<UserRecord>, StorageError>;
    async fn count_users(&self) -> Result<u64, StorageError>;
    /// Replaces a user's password and ends all of that user's login sessions.
    async fn set_password(&self, name: &str, password: &str) -> Result<(), StorageError>;
    /// The user, if `name` exists and `password` is theirs; `None` otherwise (which of the two
    /// is not told, and costs the same time).
    async fn verify_password(
        &self,
        name: &str,
        password: &str,
    ) -> Result<Option<UserInfo>, StorageError>;

    /// Starts a login session for an existing user, valid for `lifetime`; returns the token
    /// (only its hash is stored). Expired sessions are swept out on the way.
    async fn create_session(&self, user: &str, lifetime: TimeDelta)
    -> Result<String, StorageError>;
    /// The user of a live (unexpired) session.
    async fn user_for_session(&self, token: &str) -> Result<Option<UserInfo>, StorageError>;
    /// Ends a session; true if it existed.
    async fn delete_session(&self, token: &str) -> Result<bool, StorageError>;
    /// Whether `user` is an operator with at least one live (unexpired) session: whether they
    /// can still act on the instrument control they hold.
    async fn operator_has_session(&self, user: &str) -> Result<bool, StorageError>;
}

#[apply(for_every_backend!)]
#[async_trait]
impl<DB: Dialect> UserStore for Store<DB> {
    async fn create_user(
        &self,
        name: &str,
        role: Role,
        password: &str,
    ) -> Result<UserRecord, StorageError> {
        check_user_name(name)?;
        check_password(password)?;
        let hash = hash_off_thread(password).await?;
        // PostgreSQL keeps microseconds: return the time as every database reads it back.
        let created_at = Utc::now().trunc_subsecs(6);
        sqlx::query(
            "INSERT INTO users (name, role, password_hash, created_at) VALUES ($1, $2, $3, $4)",
        )
        .bind(name)
        .bind(role.as_str())
        .bind(hash)
        .bind(created_at)
        .execute(&self.pool)
        .await
        .map_err(|err| {
            // The primary key or the index on lower(name): either way the name is taken.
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

    async fn get_user(&self, name: &str) -> Result<Option<UserRecord>, StorageError> {
        sqlx::query_as::<_, UserRow>(
            "SELECT name, role, created_at FROM users WHERE lower(name) = lower($1)",
        )
        .bind(name)
        .fetch_optional(&self.pool)
        .await?
        .map(UserRow::into_record)
        .transpose()
    }

    async fn list_users(&self) -> Result<Vec<UserRecord>, StorageError> {
        sqlx::query_as::<_, UserRow>(
            "SELECT name, role, created_at FROM users ORDER BY lower(name)",
        )
        .fetch_all(&self.pool)
        .await?
        .into_iter()
        .map(UserRow::into_record)
        .collect()
    }

    async fn count_users(&self) -> Result<u64, StorageError> {
        let count: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM users")
            .fetch_one(&self.pool)
            .await?;
        Ok(u64::try_from(count).unwrap_or(0))
    }

    async fn set_password(&self, name: &str, password: &str) -> Result<(), StorageError> {
        check_password(password)?;
        let hash = hash_off_thread(password).await?;
        let mut transaction = self.pool.begin().await?;
        let canonical: Option<String> = sqlx::query_scalar(
            "UPDATE users SET password_hash = $1 WHERE lower(name) = lower($2) RETURNING name",
        )
        .bind(hash)
        .bind(name)
        .fetch_optional(&mut *transaction)
        .await?;
        let Some(canonical) = canonical else {
            return Err(StorageError::UnknownUser(name.to_string()));
        };
        // A new password locks out whoever may have learnt the old one.
        sqlx::query("DELETE FROM sessions WHERE user_name = $1")
            .bind(canonical)
            .execute(&mut *transaction)
            .await?;
        transaction.commit().await?;
        Ok(())
    }

    async fn verify_password(
        &self,
        name: &str,
        password: &str,
    ) -> Result<Option<UserInfo>, StorageError> {
        let row: Option<(String, String, String)> = sqlx::query_as(
            "SELECT name, role, password_hash FROM users WHERE lower(name) = lower($1)",
        )
        .bind(name)
        .fetch_optional(&self.pool)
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

    async fn create_session(
        &self,
        user: &str,
        lifetime: TimeDelta,
    ) -> Result<String, StorageError> {
        let now = Utc::now().trunc_subsecs(6);
        let expires = now + lifetime.clamp(-LONGEST_LIFETIME, LONGEST_LIFETIME);
        let mut transaction = self.pool.begin().await?;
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

    async fn user_for_session(&self, token: &str) -> Result<Option<UserInfo>, StorageError> {
        if !is_well_formed(token) {
            return Ok(None);
        }
        let row: Option<(String, String)> = sqlx::query_as(
            "SELECT users.name, users.role FROM sessions \
             JOIN users ON users.name = sessions.user_name \
             WHERE sessions.token_sha256 = $1 AND sessions.expires_at > $2",
        )
        .bind(token_hash(token))
        .bind(Utc::now())
        .fetch_optional(&self.pool)
        .await?;
        row.map(|(name, role)| {
            let role = parse_role(&name, &role)?;
            Ok(UserInfo { name, role })
        })
        .transpose()
    }

    async fn delete_session(&self, token: &str) -> Result<bool, StorageError> {
        if !is_well_formed(token) {
            return Ok(false);
        }
        let deleted = sqlx::query("DELETE FROM sessions WHERE token_sha256 = $1")
            .bind(token_hash(token))
            .execute(&self.pool)
            .await?;
        Ok(DB::rows_affected(&deleted) > 0)
    }

    async fn operator_has_session(&self, user: &str) -> Result<bool, StorageError> {
        let count: i64 = sqlx::query_scalar(
            "SELECT COUNT(*) FROM sessions JOIN users ON users.name = sessions.user_name \
             WHERE lower(users.name) = lower($1) AND users.role = 'operator' \
             AND sessions.expires_at > $2",
        )
        .bind(user)
        .bind(Utc::now())
        .fetch_one(&self.pool)
        .await?;
        Ok(count > 0)
    }
}
