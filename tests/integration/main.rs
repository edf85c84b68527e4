//! Integration tests: one binary, one module per theme (ripgrep's layout).

mod durable;
mod fleet;
mod installed;
mod learning;
mod monitor;
mod netns;
mod resume;
mod robot;
mod router;
mod secure;
mod versions;
