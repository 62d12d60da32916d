//! The very first start: an empty user table gets one operator, `admin`, with a generated
//! password shown once. There is no default password.

use taratura_shared::api::Role;

use super::password::generate_password;
use crate::storage::{StorageError, UserStore};

/// Name of the operator created on first start.
pub const FIRST_OPERATOR: &str = "admin";

/// If there are no users, creates the operator `admin` with a random password and returns
/// `(name, password)` for the caller to show once; `None` when users already exist.
pub async fn ensure_first_operator(
    storage: &dyn UserStore,
) -> Result<Option<(String, String)>, StorageError> {
    if storage.count_users().await? > 0 {
        return Ok(None);
    }
    let password = generate_password();
    match storage
        .create_user(FIRST_OPERATOR, Role::Operator, &password)
        .await
    {
        Ok(user) => Ok(Some((user.name, password))),
        // Another process (a `taratura user add`) got there first: users exist now.
        Err(StorageError::UserExists(_)) => Ok(None),
        Err(err) => Err(err),
    }
}

/// The line `serve` prints on stdout when it created the first operator.
pub fn first_operator_notice(name: &str, password: &str) -> String {
    format!(
        "first start: created operator '{name}' with password {password} — change it with \
         'taratura user passwd {name}'"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::storage::SqliteStorage;

    #[tokio::test]
    async fn an_empty_database_gets_an_admin_operator_once() {
        let storage = SqliteStorage::in_memory().await.expect("database");
        let (name, password) = ensure_first_operator(&storage)
            .await
            .expect("ensure")
            .expect("created");
        assert_eq!(name, "admin");
        assert_eq!(password.len(), 20);
        let user = storage
            .verify_password("admin", &password)
            .await
            .expect("verify")
            .expect("the password works");
        assert_eq!(user.role, Role::Operator);

        assert_eq!(ensure_first_operator(&storage).await.expect("ensure"), None);
        assert_eq!(storage.count_users().await.expect("count"), 1);
    }

    #[tokio::test]
    async fn existing_users_mean_no_admin() {
        let storage = SqliteStorage::in_memory().await.expect("database");
        storage
            .create_user("anna", Role::Observer, "anna-password")
            .await
            .expect("create");
        assert_eq!(ensure_first_operator(&storage).await.expect("ensure"), None);
        assert_eq!(storage.get_user("admin").await.expect("get"), None);
    }

    #[test]
    fn the_notice_names_the_user_password_and_how_to_change_it() {
        assert_eq!(
            first_operator_notice("admin", "Secret23"),
            "first start: created operator 'admin' with password Secret23 — change it with \
             'taratura user passwd admin'"
        );
    }
}
