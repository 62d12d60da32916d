//! Password hashing (Argon2id, PHC strings) and generated passwords.

use argon2::Argon2;
use argon2::password_hash::phc::PasswordHash;
use argon2::password_hash::{PasswordHasher, PasswordVerifier};
use rand::Rng;

/// Characters of generated passwords: letters and digits without the look-alikes
/// (0/O/o, 1/l/I), so a password read off a terminal can be typed without guessing.
const UNAMBIGUOUS: &[u8] = b"abcdefghijkmnpqrstuvwxyzABCDEFGHJKLMNPQRSTUVWXYZ23456789";

/// Length of generated passwords: 20 characters of a 56-letter alphabet ≈ 116 bits.
pub const GENERATED_PASSWORD_LEN: usize = 20;

/// Hashing failed (a random-number or parameter problem, never the password's content).
#[derive(Debug, thiserror::Error)]
#[error("password hashing failed: {0}")]
pub struct HashError(String);

/// The Argon2id PHC string (`$argon2id$v=19$...`) of `password`, with a fresh random salt.
pub fn hash_password(password: &str) -> Result<String, HashError> {
    Argon2::default()
        .hash_password(password.as_bytes())
        .map(|hash| hash.to_string())
        .map_err(|err| HashError(err.to_string()))
}

/// Whether `password` matches the PHC string `stored`. A malformed stored hash matches nothing.
pub fn verify_password(stored: &str, password: &str) -> bool {
    let Ok(parsed) = PasswordHash::new(stored) else {
        tracing::error!("a stored password hash is not a valid PHC string");
        return false;
    };
    Argon2::default()
        .verify_password(password.as_bytes(), &parsed)
        .is_ok()
}

/// A random password of [`GENERATED_PASSWORD_LEN`] unambiguous characters (thread RNG, a
/// CSPRNG seeded from the operating system).
pub fn generate_password() -> String {
    let mut rng = rand::rng();
    (0..GENERATED_PASSWORD_LEN)
        .map(|_| char::from(UNAMBIGUOUS[rng.random_range(0..UNAMBIGUOUS.len())]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hash_verifies_its_password_and_nothing_else() {
        let hash = hash_password("correct horse").expect("hash");
        assert!(hash.starts_with("$argon2id$"), "{hash}");
        assert!(verify_password(&hash, "correct horse"));
        assert!(!verify_password(&hash, "correct hors"));
        assert!(!verify_password(&hash, ""));
    }

    #[test]
    fn the_same_password_gets_a_different_salt_each_time() {
        let first = hash_password("same").expect("hash");
        let second = hash_password("same").expect("hash");
        assert_ne!(first, second);
        assert!(verify_password(&first, "same") && verify_password(&second, "same"));
    }

    #[test]
    fn a_malformed_stored_hash_matches_nothing() {
        assert!(!verify_password("not a phc string", "not a phc string"));
        assert!(!verify_password("", ""));
    }

    #[test]
    fn generated_passwords_use_only_the_unambiguous_alphabet() {
        let passwords: Vec<String> = (0..50).map(|_| generate_password()).collect();
        for password in &passwords {
            assert_eq!(password.len(), GENERATED_PASSWORD_LEN);
            assert!(
                password.bytes().all(|b| UNAMBIGUOUS.contains(&b)),
                "{password}"
            );
            assert!(!password.contains(['0', 'O', 'o', '1', 'l', 'I']));
        }
        let distinct: std::collections::HashSet<&String> = passwords.iter().collect();
        assert_eq!(distinct.len(), passwords.len());
    }
}
