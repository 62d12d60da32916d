//! Login-session tokens: 256 random bits sent to the browser, only their SHA-256 kept on disk
//! (a copied database file does not let anyone in).

use rand::RngCore;
use sha2::{Digest, Sha256};

/// Bytes of randomness in a session token.
const TOKEN_BYTES: usize = 32;

/// A fresh token: 64 lowercase hex digits of 256 random bits (thread RNG: ChaCha seeded and
/// reseeded from the operating system).
pub fn new_session_token() -> String {
    let mut bytes = [0u8; TOKEN_BYTES];
    rand::rng().fill_bytes(&mut bytes);
    hex(&bytes)
}

/// Whether `token` has the shape of a token we issue (so junk is refused before any lookup).
pub fn is_well_formed(token: &str) -> bool {
    token.len() == 2 * TOKEN_BYTES
        && token
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// What the database stores for `token`: its SHA-256 as lowercase hex.
pub fn token_hash(token: &str) -> String {
    hex(&Sha256::digest(token.as_bytes()))
}

fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut text = String::with_capacity(bytes.len() * 2);
    for byte in bytes {
        text.push(char::from(DIGITS[usize::from(byte >> 4)]));
        text.push(char::from(DIGITS[usize::from(byte & 0x0f)]));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_64_hex_digits_and_distinct() {
        let first = new_session_token();
        let second = new_session_token();
        assert!(is_well_formed(&first), "{first}");
        assert!(is_well_formed(&second), "{second}");
        assert_ne!(first, second);
    }

    #[test]
    fn token_hash_is_the_sha256_of_the_text() {
        // SHA-256("abc"), FIPS 180-2 appendix B.1.
        assert_eq!(
            token_hash("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let token = new_session_token();
        assert_ne!(token_hash(&token), token);
        assert_eq!(token_hash(&token).len(), 64);
    }

    #[test]
    fn malformed_tokens_are_recognised() {
        assert!(!is_well_formed(""));
        assert!(!is_well_formed(&"a".repeat(63)));
        assert!(!is_well_formed(&"A".repeat(64)));
        assert!(!is_well_formed(&"g".repeat(64)));
        assert!(is_well_formed(&"0f".repeat(32)));
    }
}
