//! Rules for user names and passwords, checked before anything is stored.

use super::StorageError;

/// Longest user name accepted.
pub const MAX_NAME_LEN: usize = 64;
/// Shortest password accepted (generated ones are 20).
pub const MIN_PASSWORD_LEN: usize = 8;
/// Longest password accepted: bounds the hashing work a request can cause.
pub const MAX_PASSWORD_LEN: usize = 1024;

/// A user name is 1–64 ASCII letters, digits, `.`, `_` or `-`, starting with a letter or digit:
/// it appears in logs, the audit trail and command lines, so nothing needing quotes.
pub fn check_user_name(name: &str) -> Result<(), StorageError> {
    let invalid = |reason| {
        Err(StorageError::InvalidUserName {
            name: name.to_string(),
            reason,
        })
    };
    if name.is_empty() {
        return invalid("it is empty");
    }
    if name.len() > MAX_NAME_LEN {
        return invalid("it is longer than 64 characters");
    }
    if !name
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
    {
        return invalid("only letters, digits, '.', '_' and '-' are allowed");
    }
    if !name.as_bytes()[0].is_ascii_alphanumeric() {
        return invalid("it must start with a letter or digit");
    }
    Ok(())
}

/// Length limits on a new password, counted in characters.
pub fn check_password(password: &str) -> Result<(), StorageError> {
    let length = password.chars().count();
    if length < MIN_PASSWORD_LEN {
        return Err(StorageError::PasswordTooShort {
            min: MIN_PASSWORD_LEN,
        });
    }
    if length > MAX_PASSWORD_LEN {
        return Err(StorageError::PasswordTooLong {
            max: MAX_PASSWORD_LEN,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_names_pass() {
        for name in [
            "admin",
            "anna",
            "m.rossi",
            "obs_2",
            "a-b",
            "7",
            &"x".repeat(64),
        ] {
            assert!(check_user_name(name).is_ok(), "{name}");
        }
    }

    #[test]
    fn bad_names_say_why() {
        let reason = |name: &str| match check_user_name(name) {
            Err(StorageError::InvalidUserName { reason, .. }) => reason,
            other => panic!("{name:?}: {other:?}"),
        };
        assert_eq!(reason(""), "it is empty");
        assert_eq!(reason(&"x".repeat(65)), "it is longer than 64 characters");
        assert!(reason("anna rossi").contains("only letters"));
        assert!(reason("anna;").contains("only letters"));
        assert!(reason("añna").contains("only letters"));
        assert_eq!(reason("-anna"), "it must start with a letter or digit");
        assert_eq!(reason(".anna"), "it must start with a letter or digit");
    }

    #[test]
    fn password_lengths_are_counted_in_characters() {
        assert!(matches!(
            check_password("seven77"),
            Err(StorageError::PasswordTooShort { min: 8 })
        ));
        assert!(check_password("eight888").is_ok());
        // 8 characters, 16 bytes.
        assert!(check_password("éééééééé").is_ok());
        assert!(check_password(&"p".repeat(1024)).is_ok());
        assert!(matches!(
            check_password(&"p".repeat(1025)),
            Err(StorageError::PasswordTooLong { max: 1024 })
        ));
    }
}
