//! API keys: generated from the operating system's random source, stored only as SHA-256 hashes.
//! Keys carry 256 bits of entropy, so a fast unsalted hash is enough: there is nothing to guess.

use rand::TryRngCore;
use rand::rngs::OsRng;
use sha2::{Digest, Sha256};

/// Prefix of every key, so a leaked key is recognisable in logs and scanners.
pub const KEY_PREFIX: &str = "sprung_";

/// A new random key: the prefix and 64 hex digits (32 random bytes).
pub fn generate_key() -> Result<String, rand::rand_core::OsError> {
    let mut bytes = [0u8; 32];
    OsRng.try_fill_bytes(&mut bytes)?;
    Ok(format!("{KEY_PREFIX}{}", to_hex(&bytes)))
}

/// The stored form of a key: hex SHA-256.
pub fn hash_key(key: &str) -> String {
    sha256_hex(key.as_bytes())
}

/// Hex SHA-256 of bytes (also used to recognise a retried request body).
pub fn sha256_hex(bytes: &[u8]) -> String {
    to_hex(&Sha256::digest(bytes))
}

fn to_hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_distinct_and_hash_to_the_sha256_of_their_text() {
        let a = generate_key().unwrap();
        let b = generate_key().unwrap();
        assert_ne!(a, b);
        assert!(a.starts_with(KEY_PREFIX) && a.len() == KEY_PREFIX.len() + 64);
        // SHA-256("abc") from FIPS 180-2, appendix B.1.
        assert_eq!(
            hash_key("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
