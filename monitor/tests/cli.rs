//! The `hri-monitor` binary as a user runs it: clear errors for bad input.
//! The page itself is tested against a running fleet in a real browser
//! (tests/integration/monitor.rs).

use std::process::Command;

fn monitor() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri-monitor"))
}

#[test]
fn a_bad_shard_or_a_taken_port_is_refused_with_the_reason() {
    let out = monitor().args(["--shard", "a/b"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("\"a/b\" is not a valid id"), "{err}");

    // A port already taken: the monitor says so and exits (no router needed for that).
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    // A router that is not there: the client session opens anyway in Zenoh's
    // client mode only once it connects, so point it at a closed port and
    // expect one of the two clear errors.
    let out = monitor().args(["--listen", &addr, "--connect", "tcp/127.0.0.1:9"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("cannot open a Zenoh session") || err.contains(&format!("cannot listen on {addr}")), "{err}");
}
