//! hri-launcher: the whole fleet on one machine, as separate processes.
//!
//! - [`processes`]: children with their output in log files, SIGTERM for a
//!   clean stop, none left behind;
//! - [`argv`] and [`cmdlines`]: each child's command line, built from its
//!   binary's own argument type;
//! - [`secrets`]: the weights' signing keys and a secure fleet's certificates;
//! - [`clients`]: the launcher's own sessions, and what it reads back;
//! - [`fleet`]: [`run_fleet`], the main job's run, and [`report`], what it prints;
//! - [`main_job`]: the main job's sites.
//!
//! Binaries: `hri-fleet` (the main job) and `hri-fleet-bench` (the fleet's
//! transport benchmarks). The multi-process tests (`tests/`) start their
//! fleets with this crate too.

pub mod argv;
pub mod clients;
pub mod cmdlines;
pub mod fleet;
pub mod main_job;
pub mod monitor;
pub mod processes;
pub mod report;
pub mod secrets;

pub use clients::{actor_summary, client, monitor_client, replay_stats};
pub use cmdlines::{learner_args, ActorEnv, ActorSpec, Cmdlines};
pub use fleet::{run_fleet, BesideSpec, FleetOptions};
pub use monitor::{start_monitor, start_monitor_named};
pub use report::FleetReport;
pub use secrets::{make_secrets, SigningKeys};
