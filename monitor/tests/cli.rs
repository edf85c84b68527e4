//! The `hri-monitor` binary as a user runs it: clear errors for bad input.
//! The page itself is tested against a running fleet in a real browser
//! (tests/integration/monitor.rs).

use std::process::Command;

fn monitor() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri-monitor"))
}

#[test]
fn a_bad_shard_or_no_router_is_refused_with_the_reason() {
    let out = monitor().args(["--shard", "a/b"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("\"a/b\" is not a valid id"), "{err}");

    // No router where it is told to connect (a closed port): a client session
    // cannot open, and the monitor says so and exits.
    let out = monitor().args(["--listen", "127.0.0.1:0", "--connect", "tcp/127.0.0.1:9"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("cannot open a Zenoh session"), "{err}");
}
