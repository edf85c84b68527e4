//! The replay service (docs/design.md §7): subscribes to every site's steps, keeps
//! them durably, acknowledges them to the actors, and answers the learner's
//! minibuffer queries and anyone's stats queries.
//!
//! - [`store`]: de-duplication, successor links, FIFO memory, ack state;
//! - [`log`]: the append-only log that makes an acknowledgement a promise;
//! - [`heads`]: where every stream stands, saved before the log drops a segment;
//! - [`service`]: the Zenoh side (feature `fleet`);
//! - [`export`]: the log as a dataset folder (`hri-replay export`).

#[cfg(feature = "fleet")]
pub mod cli;
pub mod export;
pub mod heads;
pub mod log;
#[cfg(feature = "fleet")]
pub mod service;
pub mod store;

#[cfg(feature = "fleet")]
pub use service::{run_replay, ReplayConfig};
