//! Integration tests: one binary, one module per theme (ripgrep's layout).

mod learning;
mod resume;
