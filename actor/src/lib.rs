//! hri-actor: the robot side of the fleet.
//!
//! - [`env`]: the [`env::Environment`] trait and its implementations: the
//!   simulated public place, the toy scene, and recorded datasets played back
//!   as if live;
//! - [`sim`]: the simulated public place: people, scene presets, the camera's
//!   rendering, the human response model and the human-evaluator labeller;
//! - [`policy`]: random and (epsilon-)greedy Qnet policies;
//! - [`oracle`]: what a perfect predictor could know: forks of the hidden
//!   world, the ceilings of every learned figure, the calibration targets;
//! - [`record`]: running an environment with a policy into a dataset folder;
//! - [`contact_sheet`]: one state's frames, action, events and label as a PNG;
//! - [`toy_scene`]: a minimal synthetic world whose event rules are known,
//!   used by the learning tests.
//!
//! - [`fleet`]: the actor in the fleet: epsilon schedule, outbox, uplink,
//!   weights follower.

pub mod contact_sheet;
pub mod env;
pub mod fleet;
pub mod oracle;
pub mod policy;
pub mod record;
pub mod sim;
pub mod toy_scene;

pub use toy_scene::ToyScene;
