//! hri-broker: the fleet's Zenoh plumbing.
//!
//! - the json5 configs beside this crate (`local/`, `multi-site/`, `secure/`), every one
//!   with multicast scouting off, embedded in the binaries by [`profiles`];
//! - [`session`]: opening a session from one of them, with endpoint overrides
//!   and the secrets that stay out of config files;
//! - [`acl`]: the secure profile's access control (`secure/`);
//! - [`router`]: the project's own router command (`hri-router`), whose
//!   arguments are [`cli`]'s.
//!
//! The whole fleet on one machine (`hri-fleet`) is the launcher's, `hri-launcher`.

pub mod acl;
pub mod cli;
pub mod profiles;
pub mod router;
pub mod session;

pub use profiles::ConfigSource;
pub use session::{load_config, load_config_with, open, ClientArgs, Endpoints, SessionError};
