//! The actor's disk-backed outbox: every step is written here before it is
//! sent, and leaves only when the replay service has acknowledged it. Acting
//! never waits for the network, and nothing is lost while the uplink is down
//! or when the actor restarts: the outbox drains, in order, when the link is
//! back (a Zenoh `put` returns Ok for samples a dying link drops later, so
//! only an end-to-end acknowledgement counts).
//!
//! Layout: `outbox.json` (the outbox's random id, the acknowledged position
//! and the content chain up to it) and one file per unacknowledged step,
//! `{seq:012}.step`, holding the encoded step message. Every file goes through
//! [`hri_common::durable::write_file`] (temporary name, fsync, rename, fsync of
//! the folder); a write a crash cut short leaves only a temporary file, removed
//! when the outbox is opened again.
//!
//! The outbox keeps the content chain ([`StepChain`]) over every step it ever
//! held, so what the replay service stored can be compared with what this
//! robot sent, byte for byte, not only counted.

use hri_common::fleet::digest::step_digest;
use hri_common::fleet::StepChain;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("outbox {path}: {source}")]
pub struct OutboxError {
    pub path: String,
    pub source: io::Error,
}

/// Why an acknowledgement was not applied.
#[derive(Debug, thiserror::Error)]
pub enum AckError {
    #[error("an acknowledgement of every step below {next_expected}, but this outbox never sent one at or beyond {next_seq}: refused")]
    BeyondSent { next_expected: u64, next_seq: u64 },
    #[error(transparent)]
    Outbox(#[from] OutboxError),
}

fn err(path: &Path) -> impl Fn(io::Error) -> OutboxError + '_ {
    move |source| OutboxError { path: path.display().to_string(), source }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct OutboxState {
    id: u64,
    /// Every seq below this is acknowledged.
    acked: u64,
    /// Episodes this outbox has started: a restarted actor numbers its
    /// episodes from here, so no (episode, step) is ever used twice.
    #[serde(default)]
    episodes: u32,
    /// The content chain over steps `0..acked`; None in an outbox written
    /// before chains were kept (with steps acknowledged already).
    #[serde(default)]
    acked_chain: Option<StepChain>,
}

struct Pending {
    path: PathBuf,
    digest: [u8; 32],
}

pub struct Outbox {
    dir: PathBuf,
    state: OutboxState,
    next_seq: u64,
    pending: BTreeMap<u64, Pending>,
    /// The content chain over steps `0..next_seq`.
    chain: Option<StepChain>,
}

impl Outbox {
    /// Opens the outbox in `dir`, creating it (with a fresh random id) if needed.
    pub fn open(dir: &Path) -> Result<Outbox, OutboxError> {
        std::fs::create_dir_all(dir).map_err(err(dir))?;
        hri_common::durable::remove_stale_temporaries(dir)
            .map_err(|e| OutboxError { path: e.path.display().to_string(), source: e.into() })?;
        let state_path = dir.join("outbox.json");
        let state = match std::fs::read(&state_path) {
            Ok(bytes) => serde_json::from_slice(&bytes)
                .map_err(|e| OutboxError { path: state_path.display().to_string(), source: io::Error::other(e) })?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let state = OutboxState {
                    id: rand::rng().random(),
                    acked: 0,
                    episodes: 0,
                    acked_chain: Some(StepChain::default()),
                };
                write_synced(&state_path, &serde_json::to_vec(&state).expect("serialisable"))?;
                state
            }
            Err(e) => return Err(err(&state_path)(e)),
        };
        let mut pending = BTreeMap::new();
        for entry in std::fs::read_dir(dir).map_err(err(dir))? {
            let path = entry.map_err(err(dir))?.path();
            let seq = path
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.strip_suffix(".step"))
                .and_then(|n| n.parse::<u64>().ok());
            match seq {
                Some(seq) if seq < state.acked => std::fs::remove_file(&path).map_err(err(&path))?,
                Some(seq) => {
                    let digest = step_digest(&std::fs::read(&path).map_err(err(&path))?);
                    pending.insert(seq, Pending { path, digest });
                }
                None => {}
            }
        }
        let mut state = state;
        if state.acked_chain.is_none() && state.acked == 0 {
            state.acked_chain = Some(StepChain::default());
        }
        let next_seq = pending.keys().next_back().map_or(state.acked, |s| s + 1).max(state.acked);
        let mut outbox = Outbox { dir: dir.to_path_buf(), state, next_seq, pending, chain: None };
        outbox.chain = outbox.state.acked_chain.and_then(|c| outbox.fold(c, next_seq));
        Ok(outbox)
    }

    /// `chain` extended with the pending steps up to `to`; None when one is missing.
    fn fold(&self, mut chain: StepChain, to: u64) -> Option<StepChain> {
        while chain.next < to {
            chain.extend(&self.pending.get(&chain.next)?.digest);
        }
        Some(chain)
    }

    /// The content chain over every step this outbox held (`0..next_seq`).
    pub fn chain(&self) -> Option<StepChain> {
        self.chain
    }

    pub fn id(&self) -> u64 {
        self.state.id
    }

    /// The sequence number the next step gets.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// Every seq below this is acknowledged.
    pub fn acked(&self) -> u64 {
        self.state.acked
    }

    /// Episodes started by this outbox's actors so far (the next one's number).
    pub fn episodes(&self) -> u32 {
        self.state.episodes
    }

    /// Records that episode `episode` has started (persisted).
    pub fn start_episode(&mut self, episode: u32) -> Result<(), OutboxError> {
        if episode < self.state.episodes {
            return Ok(());
        }
        self.state.episodes = episode + 1;
        write_synced(&self.dir.join("outbox.json"), &serde_json::to_vec(&self.state).expect("serialisable"))
    }

    /// Steps waiting for an acknowledgement.
    pub fn depth(&self) -> usize {
        self.pending.len()
    }

    /// Stores the message `encode(seq)` under the next seq, durably, and returns the seq.
    pub fn push(&mut self, encode: impl FnOnce(u64) -> Vec<u8>) -> Result<u64, OutboxError> {
        let seq = self.next_seq;
        let path = self.dir.join(format!("{seq:012}.step"));
        let bytes = encode(seq);
        write_synced(&path, &bytes)?;
        let digest = step_digest(&bytes);
        self.pending.insert(seq, Pending { path, digest });
        if let Some(c) = &mut self.chain {
            c.extend(&digest);
        }
        self.next_seq += 1;
        Ok(seq)
    }

    /// The pending seqs from `from` on, in order, at most `limit`.
    pub fn pending_from(&self, from: u64, limit: usize) -> Vec<u64> {
        self.pending.range(from..).take(limit).map(|(s, _)| *s).collect()
    }

    pub fn read(&self, seq: u64) -> Result<Option<Vec<u8>>, OutboxError> {
        match self.pending.get(&seq) {
            Some(p) => std::fs::read(&p.path).map(Some).map_err(err(&p.path)),
            None => Ok(None),
        }
    }

    /// The replay service has every seq below `next_expected`: those leave.
    /// Returns how many left.
    pub fn acknowledge(&mut self, next_expected: u64) -> Result<usize, AckError> {
        if next_expected <= self.state.acked {
            return Ok(0);
        }
        // The replay service acknowledges only what it received: an
        // acknowledgement past what this outbox ever sent is not its, and
        // taking it would delete steps nobody stored.
        if next_expected > self.next_seq {
            return Err(AckError::BeyondSent { next_expected, next_seq: self.next_seq });
        }
        self.state.acked_chain = self.state.acked_chain.and_then(|c| self.fold(c, next_expected));
        self.state.acked = next_expected;
        write_synced(&self.dir.join("outbox.json"), &serde_json::to_vec(&self.state).expect("serialisable"))?;
        let gone: Vec<u64> = self.pending.range(..next_expected).map(|(s, _)| *s).collect();
        for seq in &gone {
            if let Some(p) = self.pending.remove(seq) {
                std::fs::remove_file(&p.path).map_err(err(&p.path))?;
            }
        }
        Ok(gone.len())
    }
}

/// Writes `bytes` to `path` with the project's one durable write
/// ([`hri_common::durable::write_file`]): the outbox holds the only copy of
/// unacknowledged steps, so its renames must survive a power cut too.
fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), OutboxError> {
    hri_common::durable::write_file(path, bytes)
        .map_err(|e| OutboxError { path: e.path.display().to_string(), source: e.into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_stay_until_acknowledged_and_survive_a_restart() {
        let dir = tempfile::tempdir().unwrap();
        let mut o = Outbox::open(dir.path()).unwrap();
        let id = o.id();
        for i in 0..5u8 {
            assert_eq!(o.push(|seq| vec![i, seq as u8]).unwrap(), i as u64);
        }
        assert_eq!(o.acknowledge(2).unwrap(), 2);
        assert_eq!((o.depth(), o.pending_from(0, 10)), (3, vec![2, 3, 4]));
        drop(o);
        let mut o = Outbox::open(dir.path()).unwrap();
        assert_eq!((o.id(), o.acked(), o.next_seq(), o.depth()), (id, 2, 5, 3));
        assert_eq!(o.read(3).unwrap(), Some(vec![3, 3]));
        assert_eq!(o.acknowledge(1).unwrap(), 0, "an old acknowledgement changes nothing");
        let err = o.acknowledge(99).unwrap_err().to_string();
        assert!(err.contains("99") && err.contains("never sent"), "{err}");
        assert_eq!(o.depth(), 3, "a refused acknowledgement deletes nothing");
        assert_eq!(o.acknowledge(5).unwrap(), 3);
        drop(o);
        let o = Outbox::open(dir.path()).unwrap();
        assert_eq!((o.acked(), o.next_seq(), o.depth()), (5, 5, 0));
        let mut o = o;
        o.start_episode(3).unwrap();
        drop(o);
        assert_eq!(Outbox::open(dir.path()).unwrap().episodes(), 4);
        // The chain covers every step held, across acknowledgements and restarts.
        let mut expected = StepChain::default();
        for i in 0..5u8 {
            expected.extend(&step_digest(&[i, i]));
        }
        let mut o = Outbox::open(dir.path()).unwrap();
        assert_eq!(o.chain(), Some(expected), "all acknowledged: from outbox.json alone");
        o.push(|seq| vec![9, seq as u8]).unwrap();
        drop(o);
        let o = Outbox::open(dir.path()).unwrap();
        expected.extend(&step_digest(&[9, 5]));
        assert_eq!(o.chain(), Some(expected), "folded again from the pending file on open");
        // Another folder is another outbox.
        let other = tempfile::tempdir().unwrap();
        assert_ne!(Outbox::open(other.path()).unwrap().id(), id);
    }
}
