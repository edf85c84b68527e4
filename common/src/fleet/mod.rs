//! What travels between the fleet's processes: the key space ([`keys`]), the
//! wire format ([`wire`]) and the messages ([`messages`]). No sockets here:
//! the Zenoh sessions live in the actor, the replay service, the learner and
//! the router.

pub mod keys;
pub mod messages;
pub mod summary;
pub mod wire;

pub use keys::RobotId;
pub use messages::{
    AckMessage, ChoiceInfo, EpisodeReport, Frames, ReplayStats, RobotCounts, SampleChunk, SampleRequest, StepMessage,
    TransitionMessage, WeightsMessage,
};
pub use summary::{ActorSummary, SUMMARY_MARKER};
pub use wire::WireError;
