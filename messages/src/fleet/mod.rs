//! What travels between the fleet's processes: the key space ([`keys`]), the
//! wire format ([`wire`]), the messages ([`messages`]), the robots'
//! status ([`status`]), the weights'
//! signatures ([`signing`]) and the steps' content chain ([`digest`]). No sockets here:
//! the Zenoh sessions live in the actor, the replay service, the learner and
//! the router.

pub mod digest;
pub mod keys;
pub mod messages;
pub mod signing;
pub mod status;
pub mod summary;
pub mod wire;

pub use digest::StepChain;
pub use keys::RobotId;
pub use messages::{
    AckMessage, ChoiceInfo, EpisodeReport, Frames, ReplayStats, RobotCounts, SampleChunk, SampleRequest, StepMessage,
    TransitionMessage, WeightsMessage, UPLINK_WINDOW,
};
pub use signing::{SignatureError, WeightsKey, WeightsSigner};
pub use status::{RecentSteps, RobotStatus, STATUS_EVERY_MS, STATUS_WINDOW};
pub use summary::{monitor_address, ActorSummary, RobotIoCounts, MONITOR_SERVING_MARKER, SUMMARY_MARKER};
pub use wire::WireError;
