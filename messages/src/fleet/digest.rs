//! A digest of everything one outbox sent, for checking content, not counts.
//!
//! Counting steps cannot tell a stored step from a forged one under the same
//! sequence number (a test measured exactly that: 9 real steps dropped as
//! duplicates of forged copies while the counts still matched). So both ends
//! keep a chain over the encoded step messages in sequence order:
//!
//! `head(0) = 0^32`, `head(n + 1) = SHA-256(head(n) || n as u64 LE || SHA-256(bytes of step n))`
//!
//! The actor extends it as it writes its outbox; the replay service extends
//! it as its contiguous prefix grows (steps that arrive ahead wait with their
//! digest). The two heads are equal at the same position only if every step
//! stored is byte for byte the step the robot sent.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// SHA-256 of one encoded step message.
pub fn step_digest(bytes: &[u8]) -> [u8; 32] {
    Sha256::digest(bytes).into()
}

/// The chain over steps `0..next` of one outbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepChain {
    /// Steps folded in: the next sequence number the chain takes.
    pub next: u64,
    pub head: [u8; 32],
}

impl Default for StepChain {
    fn default() -> Self {
        StepChain { next: 0, head: [0; 32] }
    }
}

impl StepChain {
    /// Folds in step `self.next`, given its digest.
    pub fn extend(&mut self, digest: &[u8; 32]) {
        let mut h = Sha256::new();
        h.update(self.head);
        h.update(self.next.to_le_bytes());
        h.update(digest);
        self.head = h.finalize().into();
        self.next += 1;
    }

    /// The head as lowercase hex, as summaries and stats carry it.
    pub fn hex(&self) -> String {
        to_hex(&self.head)
    }
}

/// Lowercase hex of bytes.
pub fn to_hex(bytes: &[u8]) -> String {
    hex::encode(bytes)
}

/// Bytes from hex (either case, spaces around it ignored); None when it is not hex.
pub fn from_hex(s: &str) -> Option<Vec<u8>> {
    hex::decode(s.trim()).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_depends_on_every_steps_content_and_position() {
        let steps: Vec<Vec<u8>> = (0..4u8).map(|i| vec![i; 10]).collect();
        let chain_of = |steps: &[Vec<u8>]| {
            let mut c = StepChain::default();
            for s in steps {
                c.extend(&step_digest(s));
            }
            c
        };
        let a = chain_of(&steps);
        assert_eq!((a.next, a), (4, chain_of(&steps)));
        let mut replaced = steps.clone();
        replaced[2][9] ^= 1;
        assert_ne!(chain_of(&replaced).head, a.head, "one changed byte");
        let mut swapped = steps.clone();
        swapped.swap(1, 2);
        assert_ne!(chain_of(&swapped).head, a.head, "two steps swapped");
        assert_eq!(chain_of(&steps[..3]).next, 3);
        assert_eq!(a.hex().len(), 64);
        assert_eq!(from_hex(&a.hex()).unwrap(), a.head.to_vec());
        assert_eq!(from_hex("0g"), None);
        assert_eq!(from_hex("abc"), None);
    }
}
