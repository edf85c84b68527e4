//! The launcher's own Zenoh sessions (to watch the learner and ask the
//! replay service), and what it reads back from the processes it started.

use crate::processes::{Proc, ProcessError};
use hri_broker::acl::MONITOR_USER;
use hri_broker::session::{load_config, load_config_with, Endpoints};
use hri_messages::fleet::keys::stats_key;
use hri_messages::fleet::{ActorSummary, ReplayStats};
use std::path::Path;
use std::time::Duration;
use zenoh::Wait;

/// Asks the replay shard for its stats.
pub fn replay_stats(session: &zenoh::Session, shard: &str) -> Option<ReplayStats> {
    let replies = session.get(stats_key(shard)).timeout(Duration::from_secs(10)).wait().ok()?;
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            return ReplayStats::from_bytes(&sample.payload().to_bytes()).ok();
        }
    }
    None
}

/// A client session of the launcher itself on the local profile.
pub fn client(configs: &Path, endpoint: &str) -> Result<zenoh::Session, ProcessError> {
    let config =
        load_config(&configs.join("learner.json5"), &Endpoints { listen: vec![], connect: vec![endpoint.into()] })
            .map_err(|e| ProcessError::failed("launcher", e.to_string()))?;
    zenoh::open(config).wait().map_err(|e| ProcessError::failed("launcher", e.to_string()))
}

/// The launcher's session on the secure profile: a monitor (stats, episode
/// reports, liveliness), with the monitor's certificate and password.
pub fn monitor_client(configs: &Path, endpoint: &str, secrets: &Path) -> Result<zenoh::Session, ProcessError> {
    let config = load_config_with(
        &configs.join("monitor.json5"),
        &Endpoints { listen: vec![], connect: vec![endpoint.into()] },
        Some(secrets),
        Some(&secrets.join("credentials").join(MONITOR_USER)),
    )
    .map_err(|e| ProcessError::failed("launcher", e.to_string()))?;
    zenoh::open(config).wait().map_err(|e| ProcessError::failed("launcher", e.to_string()))
}

/// Reads an actor's summary line from its stdout file.
pub fn actor_summary(p: &Proc) -> Result<ActorSummary, ProcessError> {
    let text = std::fs::read_to_string(&p.stdout).unwrap_or_default();
    match ActorSummary::find_in(&text) {
        Some(Ok(line)) => Ok(line),
        Some(Err(e)) => Err(ProcessError::failed(&p.name, format!("bad summary line: {e}"))),
        None => Err(ProcessError::failed(&p.name, format!("printed no summary; log:\n{}", p.log_tail(15)))),
    }
}
