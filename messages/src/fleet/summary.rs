//! What an actor did, printed at its end as one JSON line after
//! [`SUMMARY_MARKER`] on stdout, for the launcher and the tests to read.

use crate::NUM_ACTIONS;
use serde::{Deserialize, Serialize};

/// The marker of the summary line on stdout.
pub const SUMMARY_MARKER: &str = "HRI-ACTOR-SUMMARY ";

/// The line on a monitor's stdout that gives its page's address (the
/// launcher and the tests read it; with `--listen 127.0.0.1:0` the port is
/// the system's pick).
pub const MONITOR_SERVING_MARKER: &str = "hri-monitor: serving ";

/// The page's address (`http://HOST:PORT/`) in a monitor's stdout, if it printed it.
pub fn monitor_address(stdout: &str) -> Option<String> {
    stdout.lines().find_map(|l| l.strip_prefix(MONITOR_SERVING_MARKER)).map(|a| a.trim().to_string())
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActorSummary {
    pub site: String,
    pub robot: String,
    pub steps: usize,
    pub episodes: usize,
    pub actions: [usize; NUM_ACTIONS],
    /// How often each event followed a step: handshake, eye contact, smile.
    /// Absent in a summary of an older build: 0.
    #[serde(default)]
    pub events: [usize; 3],
    /// Weights versions acted with, in the order they came.
    pub versions: Vec<u64>,
    pub final_version: u64,
    pub steps_per_second: f64,
    /// Steps not acknowledged when the actor stopped.
    pub outbox_depth: usize,
    pub acknowledged: u64,
    /// Times the uplink went back and resent unacknowledged steps (outages).
    pub resends: u64,
    /// The robot's outbox and how many steps it ever held (its next seq).
    pub outbox: u64,
    pub next_seq: u64,
    /// The outbox's content chain over steps `0..next_seq` (hex), to compare
    /// with the replay's; None for an outbox begun before chains were kept.
    pub digest: Option<String>,
    /// Messages this robot refused: weights that failed a check (not the
    /// ones merely older than what it has) and unreadable or impossible
    /// acknowledgements. Absent in a summary of an older build: 0.
    #[serde(default)]
    pub refused: u64,
    /// A real robot's side of the step (`--env robot`): its replies taken,
    /// refused, its error replies and the commands it left unanswered. None
    /// for the other environments.
    #[serde(default)]
    pub robot_io: Option<RobotIoCounts>,
}

/// What an actor made of its robot's replies (docs/robot-protocol.md).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RobotIoCounts {
    /// Commands sent, retries included.
    pub commands: u64,
    /// Replies taken: one per step and one per episode start.
    pub taken: u64,
    /// Replies refused (bad header, wrong step id, wrong sizes or count,
    /// truncated frames, NaN depth, ...): each one's command was sent again.
    pub refused: u64,
    /// Error replies of the driver (it could not act or capture).
    pub errors: u64,
    /// Commands left without an answer in time (a robot down or restarting).
    pub unanswered: u64,
    /// Replies beyond the first to one command (two drivers on one key).
    pub extra: u64,
}

impl ActorSummary {
    /// The summary line in a process's stdout, if there is one.
    pub fn find_in(stdout: &str) -> Option<Result<ActorSummary, serde_json::Error>> {
        stdout.lines().find_map(|l| l.strip_prefix(SUMMARY_MARKER)).map(serde_json::from_str)
    }

    pub fn to_line(&self) -> String {
        format!("{SUMMARY_MARKER}{}", serde_json::to_string(self).expect("serialisable"))
    }
}
