//! What can go wrong in storage, each message naming the thing at fault.

use std::path::PathBuf;

use taratura_shared::coefficients::DefWriteError;

#[derive(Debug, thiserror::Error)]
pub enum StorageError {
    #[error("user '{0}' already exists")]
    UserExists(String),
    #[error("no user '{0}'")]
    UnknownUser(String),
    #[error("invalid user name {name:?}: {reason}")]
    InvalidUserName { name: String, reason: &'static str },
    #[error("password too short: it needs at least {min} characters")]
    PasswordTooShort { min: usize },
    #[error("password too long: at most {max} characters")]
    PasswordTooLong { max: usize },
    #[error("cannot create the data folder {path}: {source}")]
    CreateDir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("no database at {0} (is --data-dir right?)")]
    NoDatabase(PathBuf),
    #[error("cannot open the database {path}: {source}")]
    Open { path: PathBuf, source: sqlx::Error },
    /// A PostgreSQL database that cannot be reached; `target` is its URL without the password.
    #[error("cannot connect to the database {target}: {source}")]
    Connect { target: String, source: sqlx::Error },
    #[error("database migration failed: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    #[error("coefficients cannot be saved: {0}")]
    Coefficients(#[from] DefWriteError),
    #[error("coefficients cannot be encoded as JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("corrupt {table} row {key}: {detail}")]
    Corrupt {
        table: &'static str,
        key: String,
        detail: String,
    },
    #[error("{instrument} already has an active calibration: session {id}")]
    ActiveCalibration { instrument: String, id: i64 },
    #[error("an archive token named '{0}' already exists (revoke it first to issue a new one)")]
    TokenExists(String),
    #[error("{0}")]
    Unsupported(String),
    #[error("no calibration session {0}")]
    UnknownCalibration(i64),
    #[error(transparent)]
    Hashing(#[from] crate::auth::password::HashError),
    #[error("password hashing task failed: {0}")]
    HashingTask(#[from] tokio::task::JoinError),
}

/// True when `err` is the database (SQLite or PostgreSQL) refusing a duplicate in a UNIQUE /
/// PRIMARY KEY column or unique index.
pub(crate) fn is_unique_violation(err: &sqlx::Error) -> bool {
    err.as_database_error()
        .is_some_and(|db| db.is_unique_violation())
}
