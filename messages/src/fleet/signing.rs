//! The learner's signature on every weights message (Ed25519, by ring).
//!
//! An access-control list on one router does not protect a robot behind a
//! misconfigured one, so a robot checks the weights themselves: the learner
//! signs each weights payload with its private key, and the actor refuses
//! any payload whose signature does not verify against the public key it
//! was configured with. The signature travels as the Zenoh sample's
//! attachment, over exactly the payload bytes received:
//!
//! attachment = `"HRIS"` · format 1 (u8) · key id (8 bytes: SHA-256 of the public key, first 8) · signature (64 bytes)
//!
//! signed message = `"hri/v1 weights\0"` · SHA-256(payload)
//!
//! Keys are files of hex text: the private one holds the 32-byte seed and
//! must not be readable by group or others (as ssh insists); the public one
//! holds the 32-byte key. `hri-learner keygen` writes a pair.

use super::digest::{from_hex, to_hex};
use ring::rand::{SecureRandom, SystemRandom};
use ring::signature::{Ed25519KeyPair, KeyPair, UnparsedPublicKey, ED25519};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 4] = b"HRIS";
const FORMAT: u8 = 1;
const DOMAIN: &[u8] = b"hri/v1 weights\0";
/// Bytes of a signature attachment.
pub const ATTACHMENT_LEN: usize = 4 + 1 + 8 + 64;

#[derive(Debug, thiserror::Error)]
pub enum KeyError {
    #[error("key file {path}: {reason}")]
    File { path: String, reason: String },
    #[error("key file {path} can be read by group or others (mode {mode:o}): chmod 600 it")]
    Exposed { path: String, mode: u32 },
    #[error("cannot make a key: {0}")]
    Generate(String),
}

/// Why a weights payload's signature was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SignatureError {
    #[error("weights without a signature (this robot accepts only weights signed by key {expected})")]
    Missing { expected: String },
    #[error("weights with a malformed signature attachment ({0})")]
    Malformed(String),
    #[error("weights signed by key {found}, this robot trusts key {expected}")]
    OtherKey { found: String, expected: String },
    #[error("weights whose signature does not verify against key {key}")]
    Bad { key: String },
}

fn signed_message(payload: &[u8]) -> Vec<u8> {
    let mut m = DOMAIN.to_vec();
    m.extend_from_slice(&Sha256::digest(payload));
    m
}

fn key_id(public: &[u8]) -> [u8; 8] {
    let h = Sha256::digest(public);
    let mut id = [0u8; 8];
    id.copy_from_slice(&h[..8]);
    id
}

fn read_hex_32(path: &Path) -> Result<[u8; 32], KeyError> {
    let file = |reason: String| KeyError::File { path: path.display().to_string(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| file(e.to_string()))?;
    let bytes = from_hex(&text).ok_or_else(|| file("not hex".into()))?;
    bytes.try_into().map_err(|b: Vec<u8>| file(format!("{} bytes, a key has 32", b.len())))
}

/// The learner's private key.
pub struct WeightsSigner {
    pair: Ed25519KeyPair,
}

impl WeightsSigner {
    pub fn from_seed(seed: &[u8; 32]) -> Result<WeightsSigner, KeyError> {
        let pair = Ed25519KeyPair::from_seed_unchecked(seed).map_err(|e| KeyError::Generate(e.to_string()))?;
        Ok(WeightsSigner { pair })
    }

    /// Reads a private key file, refusing one that others can read.
    pub fn load(path: &Path) -> Result<WeightsSigner, KeyError> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let meta = std::fs::metadata(path)
                .map_err(|e| KeyError::File { path: path.display().to_string(), reason: e.to_string() })?;
            let mode = meta.permissions().mode() & 0o777;
            if mode & 0o077 != 0 {
                return Err(KeyError::Exposed { path: path.display().to_string(), mode });
            }
        }
        WeightsSigner::from_seed(&read_hex_32(path)?)
    }

    pub fn public_key(&self) -> WeightsKey {
        let mut k = [0u8; 32];
        k.copy_from_slice(self.pair.public_key().as_ref());
        WeightsKey(k)
    }

    /// The attachment that signs `payload`.
    pub fn sign(&self, payload: &[u8]) -> Vec<u8> {
        let sig = self.pair.sign(&signed_message(payload));
        let mut a = Vec::with_capacity(ATTACHMENT_LEN);
        a.extend_from_slice(MAGIC);
        a.push(FORMAT);
        a.extend_from_slice(&self.public_key().id());
        a.extend_from_slice(sig.as_ref());
        a
    }
}

impl std::fmt::Debug for WeightsSigner {
    /// Names the key, never shows it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "WeightsSigner(key id {})", self.public_key().id_hex())
    }
}

/// A public key robots trust weights from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WeightsKey(pub [u8; 32]);

impl WeightsKey {
    pub fn load(path: &Path) -> Result<WeightsKey, KeyError> {
        read_hex_32(path).map(WeightsKey)
    }

    pub fn id(&self) -> [u8; 8] {
        key_id(&self.0)
    }

    /// The key id as hex, as errors and logs name it.
    pub fn id_hex(&self) -> String {
        to_hex(&self.id())
    }

    /// Checks that `attachment` signs exactly `payload` with this key.
    pub fn verify(&self, payload: &[u8], attachment: Option<&[u8]>) -> Result<(), SignatureError> {
        let expected = self.id_hex();
        let a = attachment.ok_or_else(|| SignatureError::Missing { expected: expected.clone() })?;
        if a.len() != ATTACHMENT_LEN || &a[..4] != MAGIC {
            return Err(SignatureError::Malformed(format!("{} bytes, not an HRIS signature", a.len())));
        }
        if a[4] != FORMAT {
            return Err(SignatureError::Malformed(format!("signature format {}, this build reads {FORMAT}", a[4])));
        }
        if a[5..13] != self.id() {
            return Err(SignatureError::OtherKey { found: to_hex(&a[5..13]), expected });
        }
        UnparsedPublicKey::new(&ED25519, &self.0)
            .verify(&signed_message(payload), &a[13..])
            .map_err(|_| SignatureError::Bad { key: expected })
    }
}

/// Writes a fresh key pair as `{dir}/{name}.key` (mode 600) and
/// `{dir}/{name}.pub`; refuses to overwrite an existing private key.
pub fn write_key_pair(dir: &Path, name: &str) -> Result<(PathBuf, PathBuf), KeyError> {
    let private = dir.join(format!("{name}.key"));
    let public = dir.join(format!("{name}.pub"));
    let file = |p: &Path, reason: String| KeyError::File { path: p.display().to_string(), reason };
    if private.exists() {
        return Err(file(&private, "exists already: not overwritten".into()));
    }
    std::fs::create_dir_all(dir).map_err(|e| file(dir, e.to_string()))?;
    let mut seed = [0u8; 32];
    SystemRandom::new().fill(&mut seed).map_err(|_| KeyError::Generate("no system randomness".into()))?;
    let signer = WeightsSigner::from_seed(&seed)?;
    {
        use std::io::Write;
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options.mode(0o600);
        }
        let mut f = options.open(&private).map_err(|e| file(&private, e.to_string()))?;
        writeln!(f, "{}", to_hex(&seed)).map_err(|e| file(&private, e.to_string()))?;
    }
    std::fs::write(&public, format!("{}\n", to_hex(&signer.public_key().0)))
        .map_err(|e| file(&public, e.to_string()))?;
    Ok((private, public))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_exact_payload_signed_by_the_trusted_key_verifies() {
        let dir = tempfile::tempdir().unwrap();
        let (private, public) = write_key_pair(dir.path(), "learner").unwrap();
        let signer = WeightsSigner::load(&private).unwrap();
        let key = WeightsKey::load(&public).unwrap();
        assert_eq!(signer.public_key(), key);
        let payload = b"some weights".to_vec();
        let sig = signer.sign(&payload);
        assert_eq!(sig.len(), ATTACHMENT_LEN);
        assert_eq!(key.verify(&payload, Some(&sig)), Ok(()));

        let mut other_payload = payload.clone();
        other_payload[0] ^= 1;
        assert!(matches!(key.verify(&other_payload, Some(&sig)), Err(SignatureError::Bad { .. })));
        let mut flipped = sig.clone();
        flipped[40] ^= 1;
        assert!(matches!(key.verify(&payload, Some(&flipped)), Err(SignatureError::Bad { .. })));
        assert!(matches!(key.verify(&payload, None), Err(SignatureError::Missing { .. })));
        assert!(matches!(key.verify(&payload, Some(b"junk")), Err(SignatureError::Malformed(_))));
        let stranger = WeightsSigner::from_seed(&[7; 32]).unwrap();
        let err = key.verify(&payload, Some(&stranger.sign(&payload))).unwrap_err();
        assert!(matches!(err, SignatureError::OtherKey { .. }), "{err}");

        assert!(write_key_pair(dir.path(), "learner").is_err(), "an existing key is not overwritten");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&private, std::fs::Permissions::from_mode(0o644)).unwrap();
            assert!(matches!(WeightsSigner::load(&private), Err(KeyError::Exposed { .. })));
        }
        std::fs::write(&public, "abcd\n").unwrap();
        assert!(WeightsKey::load(&public).unwrap_err().to_string().contains("2 bytes, a key has 32"));
    }
}
