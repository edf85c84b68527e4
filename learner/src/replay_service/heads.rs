//! The streams' heads file (`heads.json` beside the log's segments): where
//! every outbox stands (position, content chain, steps ahead, counts),
//! written before the log deletes a segment, at start and at stop, with the
//! project's one durable write.
//!
//! The log alone cannot say this once its oldest segments are compacted away
//! (FIFO): rebuilt from what is left, a stream would seem to start at its
//! first surviving step, its acknowledgement would fall back and the robot's
//! next steps would look beyond its window. Records appended after the last
//! save are accepted again on restart, as new, so a crash between a sync and
//! a save loses nothing.

use super::store::StreamHead;
use crate::{LearnerError, Result};
use std::path::Path;

const FILE: &str = "heads.json";

/// The heads saved in `dir`, or None when there are none yet (a new log, or
/// one written before heads were kept).
pub fn load(dir: &Path) -> Result<Option<Vec<StreamHead>>> {
    let path = dir.join(FILE);
    match std::fs::read(&path) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| LearnerError::Io { path, source: std::io::Error::other(e) }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(LearnerError::Io { path, source }),
    }
}

/// Saves `heads` in `dir`, durably ([`hri_common::durable::write_file`]).
pub fn save(dir: &Path, heads: &[StreamHead]) -> Result<()> {
    hri_common::durable::write_file(&dir.join(FILE), &serde_json::to_vec(heads).expect("serialisable"))
        .map_err(|e| LearnerError::Io { path: e.path.clone(), source: e.into() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_common::fleet::{RobotId, StepChain};

    #[test]
    fn heads_round_trip_and_a_missing_file_is_none() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(load(dir.path()).unwrap(), None);
        let mut chain = StepChain::default();
        chain.extend(&[3; 32]);
        let head = StreamHead {
            robot: RobotId::new("s", "r").unwrap(),
            outbox: 9,
            chain,
            ahead: [(4u64, [1u8; 32])].into_iter().collect(),
            stored: 2,
            duplicates: 1,
        };
        save(dir.path(), std::slice::from_ref(&head)).unwrap();
        assert_eq!(load(dir.path()).unwrap(), Some(vec![head]));
        std::fs::write(dir.path().join(FILE), b"{not json").unwrap();
        assert!(load(dir.path()).is_err(), "a damaged heads file is an error, not an empty memory");
    }
}
