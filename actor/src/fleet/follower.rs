//! Follows the learner's weights: asks for the latest on start, then takes
//! every broadcast. A new Qnet is used only after it is checked: the
//! learner's signature over the exact payload (when the robot is given the
//! learner's public key), a Qnet message, a newer version than the one in
//! use but not implausibly newer, the environment's frame size, every
//! tensor's name, shape and finiteness (decoding builds the net).
//!
//! The signature is checked first, before anything is read from the payload:
//! an access-control list on one router does not protect a robot behind a
//! misconfigured one. The version bound stops one bad (or leaked-key)
//! message from freezing a robot: without it, a version of 2^40 would make
//! every later version of the learner look old.

use hri_common::fleet::keys::{QNET, QNET_LATEST};
use hri_common::fleet::{WeightsKey, WeightsMessage};
use hri_common::model::DualQnet;
use hri_sim::policy::checked_qnet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::Duration;
use tracing::{debug, info, warn};

/// Weights checked and ready to act with.
pub struct NewWeights {
    pub qnet: DualQnet,
    pub version: u64,
    /// Steps the replay service held when the learner published them.
    pub fleet_steps: u64,
}

/// What a robot trusts weights from.
#[derive(Debug, Clone, Copy)]
pub struct WeightsTrust {
    /// The learner's public key; None: unsigned weights are taken (the local
    /// profile without keys; a warning says so at start).
    pub key: Option<WeightsKey>,
    /// A version more than this far above the one in use is refused.
    pub max_version_jump: u64,
}

/// The default bound on a version's jump: the learner publishes once per
/// learning phase, and the paper's schedule has 14.
pub const MAX_VERSION_JUMP: u64 = 1000;

/// Why weights were not taken.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// Good weights, but not newer than the ones in use: the same version
    /// comes twice in the normal course (the latest on start, then its
    /// broadcast), so this is not counted as a refusal.
    Stale(String),
    /// A message that failed a check: counted.
    Bad(String),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::Stale(r) | Refusal::Bad(r) => f.write_str(r),
        }
    }
}

/// Checks a weights message and its signature attachment; the reason when it is refused.
pub fn check(
    bytes: &[u8],
    attachment: Option<&[u8]>,
    trust: &WeightsTrust,
    frame_size: usize,
    newer_than: u64,
) -> Result<NewWeights, Refusal> {
    let bad = |e: &dyn std::fmt::Display| Refusal::Bad(e.to_string());
    if let Some(key) = &trust.key {
        key.verify(bytes, attachment).map_err(|e| bad(&e))?;
    }
    let m = WeightsMessage::from_bytes(bytes).map_err(|e| bad(&e))?;
    if m.net != "qnet" {
        return Err(bad(&format!("a {} message on the qnet key", m.net)));
    }
    if m.version <= newer_than {
        return Err(Refusal::Stale(format!("version {} is not newer than {newer_than}", m.version)));
    }
    if newer_than > 0 && m.version - newer_than > trust.max_version_jump {
        return Err(bad(&format!(
            "version {} jumps more than {} above {newer_than}: implausible, refused",
            m.version, trust.max_version_jump
        )));
    }
    if m.frame_size as usize != frame_size {
        return Err(bad(&format!(
            "weights for {0}x{0} frames, this robot sees {frame_size}x{frame_size}",
            m.frame_size
        )));
    }
    let (qnet, version) = checked_qnet(&m.safetensors, &format!("weights v{}", m.version)).map_err(|e| bad(&e))?;
    if version != m.version {
        return Err(bad(&format!("message says version {} but the file says {version}", m.version)));
    }
    Ok(NewWeights { qnet, version, fleet_steps: m.fleet_steps })
}

/// Runs until the receiver is gone or the session closes; counts the
/// messages it refuses (not the stale ones) in `refused`.
pub async fn follow_weights(
    session: zenoh::Session,
    trust: WeightsTrust,
    frame_size: usize,
    to_actor: Sender<NewWeights>,
    refused: Arc<AtomicU64>,
) {
    let mut have = 0u64;
    let updates = match session.declare_subscriber(QNET).await {
        Ok(s) => s,
        Err(e) => {
            warn!(error = %e, "cannot subscribe to weights");
            return;
        }
    };
    let offer = |sample: &zenoh::sample::Sample, have: &mut u64, via: &str| {
        let attachment = sample.attachment().map(|a| a.to_bytes());
        let bytes = sample.payload().to_bytes();
        match check(&bytes, attachment.as_deref(), &trust, frame_size, *have) {
            Ok(w) => {
                info!(version = w.version, via, "new weights");
                *have = w.version;
                to_actor.send(w).is_ok()
            }
            Err(Refusal::Stale(reason)) => {
                debug!(via, reason, "weights not newer: kept the ones in use");
                true
            }
            Err(Refusal::Bad(reason)) => {
                refused.fetch_add(1, Ordering::Relaxed);
                warn!(via, reason, "weights refused");
                true
            }
        }
    };
    // The latest weights, so a starting robot need not wait for the next round.
    if let Ok(replies) = session.get(QNET_LATEST).timeout(Duration::from_secs(5)).await {
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                if !offer(&sample, &mut have, "latest") {
                    return;
                }
            }
        }
    }
    while let Ok(sample) = updates.recv_async().await {
        if !offer(&sample, &mut have, "broadcast") {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_common::fleet::WeightsSigner;
    use hri_common::model::weights::{decode_tensors, encode_tensors, encode_weights};
    use hri_common::model::{NetKind, NetParams, TrunkDims, WeightsMeta};

    fn weights(version: u64) -> Vec<u8> {
        let tensors = NetParams::new(NetKind::Qnet, TrunkDims::new(100).unwrap(), 1).unwrap().export().unwrap();
        let safetensors =
            encode_weights(WeightsMeta { net: NetKind::Qnet, version, frame_size: 100 }, &tensors).unwrap();
        WeightsMessage { net: "qnet".into(), version, frame_size: 100, fleet_steps: 0, safetensors }.to_bytes()
    }

    #[test]
    fn only_signed_plausible_newer_weights_are_taken() {
        let learner = WeightsSigner::from_seed(&[1; 32]).unwrap();
        let trust = WeightsTrust { key: Some(learner.public_key()), max_version_jump: 10 };
        let v3 = weights(3);
        let sig = learner.sign(&v3);
        assert_eq!(check(&v3, Some(&sig), &trust, 100, 0).unwrap().version, 3);
        assert_eq!(check(&v3, Some(&sig), &trust, 100, 2).unwrap().version, 3);

        let refused = |bytes: &[u8], sig: Option<&[u8]>, have: u64| {
            check(bytes, sig, &trust, 100, have).err().unwrap().to_string()
        };
        assert!(refused(&v3, None, 0).contains("without a signature"));
        let forger = WeightsSigner::from_seed(&[2; 32]).unwrap();
        assert!(refused(&v3, Some(&forger.sign(&v3)), 0).contains("signed by key"));
        // The signature of v3 does not sign v4.
        assert!(refused(&weights(4), Some(&sig), 0).contains("does not verify"));
        assert_eq!(
            check(&v3, Some(&sig), &trust, 100, 3).err(),
            Some(Refusal::Stale("version 3 is not newer than 3".into())),
            "the version already in use is stale, not bad"
        );
        let far = weights(1 << 40);
        let err = refused(&far, Some(&learner.sign(&far)), 3);
        assert!(err.contains("implausible"), "{err}");
        assert!(check(&v3, Some(&sig), &trust, 198, 0).err().unwrap().to_string().contains("this robot sees 198x198"));

        // Signed by the right key (a learner gone wrong) but with a NaN in a tensor.
        let m = WeightsMessage::from_bytes(&weights(4)).unwrap();
        let (metadata, mut tensors) = decode_tensors(&m.safetensors, "test").unwrap();
        tensors.values_mut().next().unwrap().data[0] = f32::NAN;
        let nan = WeightsMessage { safetensors: encode_tensors(metadata, &tensors).unwrap(), ..m }.to_bytes();
        match check(&nan, Some(&learner.sign(&nan)), &trust, 100, 3) {
            Err(Refusal::Bad(r)) => assert!(r.contains("finite"), "{r}"),
            other => panic!("NaN weights not refused: {:?}", other.err()),
        }

        // Without a key, unsigned weights are taken, and the bound still holds.
        let open = WeightsTrust { key: None, max_version_jump: 10 };
        assert_eq!(check(&v3, None, &open, 100, 1).unwrap().version, 3);
        assert!(matches!(check(&far, None, &open, 100, 3).err(), Some(Refusal::Bad(r)) if r.contains("implausible")));
    }
}
