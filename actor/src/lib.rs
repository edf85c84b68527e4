//! hri-actor: the robot side of the fleet.
//!
//! - [`env`]: the [`env::Environment`] trait and its implementations: the toy
//!   scene and recorded datasets played back as if live;
//! - [`policy`]: random and (epsilon-)greedy Qnet policies;
//! - [`record`]: running an environment with a policy into a dataset folder;
//! - [`toy_scene`]: a minimal synthetic world whose event rules are known,
//!   used by the learning tests and the README's first command.
//!
//! The simulated public place, the epsilon schedule, the outbox and the
//! weight follower come with later issues.

pub mod env;
pub mod policy;
pub mod record;
pub mod toy_scene;

pub use toy_scene::ToyScene;
