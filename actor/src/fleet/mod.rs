//! The actor's side of the fleet (docs/design.md §6): the epsilon schedule, the
//! disk-backed outbox, the uplink that sends it and applies the replay
//! service's acknowledgements, the weights follower, the status put for
//! monitors, and the loop that ties them to an environment.

pub mod epsilon;
pub mod follower;
pub mod outbox;
pub mod run;
pub mod status;
pub mod uplink;

pub use epsilon::{EpsilonSchedule, EpsilonScope};
pub use run::{run_actor, ActorRun};
