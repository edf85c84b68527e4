//! Follows the learner's weights: asks for the latest on start, then takes
//! every broadcast. A new Qnet is used only after it is checked: a Qnet
//! message, a newer version than the one in use, the environment's frame
//! size, every tensor's name, shape and finiteness (decoding builds the net).

use crate::policy::checked_qnet;
use hri_common::fleet::keys::{QNET, QNET_LATEST};
use hri_common::fleet::WeightsMessage;
use hri_common::model::DualQnet;
use std::sync::mpsc::Sender;
use std::time::Duration;
use tracing::{info, warn};

/// Weights checked and ready to act with.
pub struct NewWeights {
    pub qnet: DualQnet,
    pub version: u64,
    /// Steps the replay service held when the learner published them.
    pub fleet_steps: u64,
}

/// Checks a weights message; the reason when it is refused.
pub fn check(bytes: &[u8], frame_size: usize, newer_than: u64) -> Result<NewWeights, String> {
    let m = WeightsMessage::from_bytes(bytes).map_err(|e| e.to_string())?;
    if m.net != "qnet" {
        return Err(format!("a {} message on the qnet key", m.net));
    }
    if m.version <= newer_than {
        return Err(format!("version {} is not newer than {newer_than}", m.version));
    }
    if m.frame_size as usize != frame_size {
        return Err(format!("weights for {0}x{0} frames, this robot sees {frame_size}x{frame_size}", m.frame_size));
    }
    let (qnet, version) =
        checked_qnet(&m.safetensors, &format!("weights v{}", m.version)).map_err(|e| e.to_string())?;
    if version != m.version {
        return Err(format!("message says version {} but the file says {version}", m.version));
    }
    Ok(NewWeights { qnet, version, fleet_steps: m.fleet_steps })
}

/// Runs until the receiver is gone or the session closes.
pub async fn follow_weights(session: zenoh::Session, frame_size: usize, to_actor: Sender<NewWeights>) {
    let mut have = 0u64;
    let updates = match session.declare_subscriber(QNET).await {
        Ok(s) => s,
        Err(e) => {
            warn!(error = %e, "cannot subscribe to weights");
            return;
        }
    };
    let offer = |bytes: &[u8], have: &mut u64, via: &str| match check(bytes, frame_size, *have) {
        Ok(w) => {
            info!(version = w.version, via, "new weights");
            *have = w.version;
            to_actor.send(w).is_ok()
        }
        Err(reason) => {
            warn!(via, reason, "weights refused");
            true
        }
    };
    // The latest weights, so a starting robot need not wait for the next round.
    if let Ok(replies) = session.get(QNET_LATEST).timeout(Duration::from_secs(5)).await {
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                if !offer(&sample.payload().to_bytes(), &mut have, "latest") {
                    return;
                }
            }
        }
    }
    while let Ok(sample) = updates.recv_async().await {
        if !offer(&sample.payload().to_bytes(), &mut have, "broadcast") {
            return;
        }
    }
}
