//! Integration tests: one binary, one module per theme (ripgrep's layout).

mod fleet;
mod learning;
mod netns;
mod resume;
mod robot;
mod secure;
