//! The secrets: API tokens, session ids and CSRF tokens, their digests, and a
//! constant-time comparison.
//!
//! A token is `hb_` followed by 64 hex digits (32 bytes from the thread-local CSPRNG,
//! ChaCha12 seeded by the operating system). Only its SHA-256 is stored. A slow password
//! hash (argon2, bcrypt) exists to make guessing *low-entropy* passwords from a stolen
//! digest expensive; with 256 random bits there is nothing to guess, so SHA-256 is enough.

use rand::RngCore;
use sha2::{Digest, Sha256};

/// What every token starts with (so a leaked one is recognisable, e.g. by secret scanners).
pub const TOKEN_PREFIX: &str = "hb_";

fn random_hex() -> String {
    let mut bytes = [0u8; 32];
    rand::rng().fill_bytes(&mut bytes);
    hex(&bytes)
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        write!(s, "{b:02x}").expect("writing to a String cannot fail");
    }
    s
}

/// A new API token's text: `hb_` and 64 hex digits.
pub fn new_token() -> String {
    format!("{TOKEN_PREFIX}{}", random_hex())
}

/// A new session id (the cookie's value): 64 hex digits.
pub fn new_session_id() -> String {
    random_hex()
}

/// Whether `text` has the shape of a token (so that junk is refused before any lookup).
pub fn looks_like_token(text: &str) -> bool {
    text.strip_prefix(TOKEN_PREFIX)
        .is_some_and(|h| h.len() == 64 && h.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// Whether `text` has the shape of a session id.
pub fn looks_like_session_id(text: &str) -> bool {
    text.len() == 64 && text.bytes().all(|b| b.is_ascii_hexdigit())
}

/// The stored digest of a token or session id: hex SHA-256 of its text.
pub fn digest(secret: &str) -> String {
    hex(&Sha256::digest(secret.as_bytes()))
}

/// The CSRF token of a session: SHA-256 of a fixed label and the session id. It needs no
/// storage, differs from the digest that is stored, and is useless without the cookie.
pub fn csrf_for(session_id: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"horseback csrf v1\0");
    h.update(session_id.as_bytes());
    hex(&h.finalize())
}

/// Equality whose time does not depend on where `a` and `b` first differ (only on their
/// lengths, which are public: every CSRF token has 64 characters).
pub fn ct_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let diff = a
        .iter()
        .zip(b)
        .fold(0u8, |acc, (x, y)| acc | std::hint::black_box(x ^ y));
    std::hint::black_box(diff) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_prefixed_random_and_recognised() {
        let a = new_token();
        let b = new_token();
        assert_ne!(a, b);
        assert!(looks_like_token(&a), "{a}");
        assert_eq!(a.len(), 3 + 64);
        assert!(!looks_like_token("hb_short"));
        assert!(!looks_like_token(&a.replace("hb_", "xx_")));
        assert!(looks_like_session_id(&new_session_id()));
    }

    #[test]
    fn the_digest_is_sha256_of_the_text() {
        // FIPS 180-2 test vector: SHA-256("abc").
        assert_eq!(
            digest("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_ne!(csrf_for("abc"), digest("abc"));
        assert_eq!(csrf_for("abc").len(), 64);
    }

    #[test]
    fn ct_eq_is_equality() {
        assert!(ct_eq(b"same", b"same"));
        assert!(!ct_eq(b"same", b"samf"));
        assert!(!ct_eq(b"same", b"sam"));
        assert!(ct_eq(b"", b""));
    }
}
