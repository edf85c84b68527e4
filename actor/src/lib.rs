//! hri-actor: the robot side of the fleet.
//!
//! Today it holds [`toy_scene`], a minimal synthetic world whose event rules
//! are known, used by the learning tests and by the README's first command to
//! record a dataset for offline training. The simulated public place, the
//! replay-fed environment and the epsilon-greedy actor come with later issues.

pub mod toy_scene;

pub use toy_scene::ToyScene;
