//! hri-actor: the robot side of the fleet.
//!
//! - [`fleet`]: the actor in the fleet: epsilon schedule, outbox, uplink,
//!   weights follower, status, the run loop;
//! - [`robot`]: a real robot as an [`hri_sim::env::Environment`], over the
//!   robot protocol (docs/robot-protocol.md).
//!
//! The simulated place, the other environments, the policies and the
//! recording tools are `hri-sim`'s.

pub mod cli;
pub mod fleet;
pub mod robot;
