//! Integration tests: one binary, one module per theme (ripgrep's layout).

mod fleet;
mod learning;
mod resume;
mod secure;
