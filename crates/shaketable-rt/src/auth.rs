//! The link's shared key: HMAC-SHA256 (RFC 2104, FIPS 180-4) over every frame, and the session
//! ids drawn from the operating system's random source.
//!
//! ```text
//!  tag = HMAC-SHA256(key, frame bytes [0, 44 + 8k))      appended after the CRC, 32 bytes
//! ```
//!
//! The key is prepared once ([`LinkKey::new`]); tagging and checking a frame then clone the
//! prepared HMAC state (a stack copy) and allocate nothing, so the controller tick stays
//! allocation-free. The key bytes are never printed: `Debug` and [`LinkKey::fingerprint`] show
//! the first 8 bytes of SHA-256 of the key, enough for an operator to see that both ends hold
//! the same key.

use hmac::{Hmac, Mac};
use sha2::{Digest, Sha256};

/// Length of the HMAC-SHA256 tag, bytes.
pub const TAG_LEN: usize = 32;
/// Shortest key accepted, bytes (128 bits).
pub const MIN_KEY_LEN: usize = 16;

/// Why a key was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    /// Fewer than [`MIN_KEY_LEN`] bytes.
    #[error("the link key has {got} bytes, at least {MIN_KEY_LEN} are needed")]
    TooShort { got: usize },
}

/// A prepared shared key.
#[derive(Clone)]
pub struct LinkKey {
    mac: Hmac<Sha256>,
    fingerprint: [u8; 8],
}

impl LinkKey {
    /// Prepare `key` (at least [`MIN_KEY_LEN`] bytes; any length above is fine, HMAC hashes
    /// keys longer than its 64-byte block).
    pub fn new(key: &[u8]) -> Result<Self, KeyError> {
        if key.len() < MIN_KEY_LEN {
            return Err(KeyError::TooShort { got: key.len() });
        }
        let mac =
            <Hmac<Sha256> as Mac>::new_from_slice(key).map_err(|_| KeyError::TooShort { got: key.len() })?;
        let digest = Sha256::digest(key);
        let mut fingerprint = [0u8; 8];
        fingerprint.copy_from_slice(&digest[..8]);
        Ok(Self { mac, fingerprint })
    }

    /// First 8 bytes of SHA-256 of the key, hex: the same on both ends when the keys agree.
    pub fn fingerprint(&self) -> String {
        self.fingerprint.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The tag of `bytes`. No allocation.
    pub fn tag(&self, bytes: &[u8]) -> [u8; TAG_LEN] {
        let mut mac = self.mac.clone();
        mac.update(bytes);
        let mut out = [0u8; TAG_LEN];
        out.copy_from_slice(&mac.finalize().into_bytes());
        out
    }

    /// True when `tag` is the tag of `bytes` (constant-time comparison). No allocation.
    pub fn verify(&self, bytes: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.mac.clone();
        mac.update(bytes);
        mac.verify_slice(tag).is_ok()
    }
}

impl std::fmt::Debug for LinkKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LinkKey(sha256 {}..)", self.fingerprint())
    }
}

/// Two keys are equal when their fingerprints are (64 bits of SHA-256: equal in practice only
/// for the same key).
impl PartialEq for LinkKey {
    fn eq(&self, other: &Self) -> bool {
        self.fingerprint == other.fingerprint
    }
}

impl Eq for LinkKey {}

/// A fresh, non-zero session id from the operating system's random source (`getrandom`).
pub fn random_session_id() -> Result<u64, getrandom::Error> {
    loop {
        let id = getrandom::u64()?;
        if id != 0 {
            return Ok(id);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tag_is_rfc_4231_hmac_sha256() {
        // RFC 4231 section 4.2, test case 1: 20-byte key 0x0b..0b, data "Hi There".
        let key = LinkKey::new(&[0x0b; 20]).unwrap();
        let tag = key.tag(b"Hi There");
        let hex: String = tag.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(
            hex,
            "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"
        );
        assert!(key.verify(b"Hi There", &tag));
        assert!(!key.verify(b"Hi there", &tag));
        assert!(!key.verify(b"Hi There", &tag[..31]));
    }

    #[test]
    fn short_keys_are_refused_and_debug_hides_the_key() {
        assert_eq!(LinkKey::new(b"short").unwrap_err(), KeyError::TooShort { got: 5 });
        let key = LinkKey::new(b"0123456789abcdef-secret").unwrap();
        let shown = format!("{key:?}");
        assert!(
            !shown.contains("secret") && shown.contains(&key.fingerprint()),
            "{shown}"
        );
        assert_ne!(key, LinkKey::new(b"0123456789abcdef-other").unwrap());
    }

    #[test]
    fn session_ids_are_random_and_non_zero() {
        let a = random_session_id().unwrap();
        let b = random_session_id().unwrap();
        assert!(a != 0 && b != 0);
        assert_ne!(a, b, "two 64-bit draws from the OS source should differ");
    }
}
