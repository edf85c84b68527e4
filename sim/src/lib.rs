//! hri-sim: the simulated public place, what is measured on it, and the
//! environments and tools that need no robot and no socket.
//!
//! - [`env`]: the [`env::Environment`] trait every actor acts through, and
//!   the environments without a robot: the toy scene and recorded datasets
//!   played back as if live (the robot's own lives in `hri-actor`);
//! - [`place`]: the simulated public place: people, scene presets, the
//!   camera's rendering, the human response model and the human-evaluator
//!   labeller;
//! - [`policy`]: random and (epsilon-)greedy Qnet policies;
//! - [`oracle`]: what a perfect predictor could know: forks of the hidden
//!   world, the ceilings of every learned figure, the calibration targets;
//! - [`record`]: running an environment with a policy into a dataset folder;
//! - [`contact_sheet`]: one state's frames, action, events and label as a PNG;
//! - [`cli`]: the environment flags and recording, as `hri-sim` and
//!   `hri-actor run` take them;
//! - [`toy_scene`]: a minimal synthetic world whose event rules are known,
//!   used by the learning tests.
//!
//! It stands apart from the fleet's actor so that the evaluation, which runs
//! the simulator and the oracle but never the fleet, builds without Zenoh.

pub mod cli;
pub mod contact_sheet;
pub mod env;
pub mod oracle;
pub mod place;
pub mod policy;
pub mod record;
pub mod toy_scene;

pub use toy_scene::ToyScene;
