//! Password hashing for the user tables of every backend: Argon2id off the async worker
//! threads, and a decoy hash so that an unknown name costs as long as a wrong password.

use std::sync::OnceLock;

use crate::auth::password;
use crate::storage::StorageError;

/// Argon2 is deliberately slow: hash off the async worker threads.
pub(crate) async fn hash_off_thread(password: &str) -> Result<String, StorageError> {
    let password = password.to_string();
    Ok(tokio::task::spawn_blocking(move || password::hash_password(&password)).await??)
}

pub(crate) async fn verify_off_thread(
    stored: String,
    password: &str,
) -> Result<bool, StorageError> {
    let password = password.to_string();
    Ok(tokio::task::spawn_blocking(move || password::verify_password(&stored, &password)).await?)
}

/// A hash of nothing anyone knows, verified against when the user does not exist, so that a
/// wrong name takes as long as a wrong password.
pub(crate) fn decoy_hash() -> String {
    static DECOY: OnceLock<String> = OnceLock::new();
    DECOY
        .get_or_init(|| password::hash_password(&password::generate_password()).unwrap_or_default())
        .clone()
}
