//! `hri-router` as a user runs it: it listens where told, and refuses a
//! config that is not a router's or that would multicast.

use hri_broker::processes::{free_port, wait_for_port};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

fn router() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hri-router"));
    c.stdin(Stdio::null());
    c
}

fn config(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(file).display().to_string()
}

#[test]
fn listens_on_the_given_endpoint_and_stops_on_sigterm() {
    let port = free_port();
    let mut child = router()
        .args(["--config", &config("local/router.json5"), "--listen", &format!("tcp/127.0.0.1:{port}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let up = wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20));
    let _ = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status();
    let status = child.wait().unwrap();
    assert!(up, "the router did not listen on {port}");
    assert!(status.success(), "{status}");
}

#[test]
fn refuses_a_client_config_and_a_multicasting_one() {
    let out = router().args(["--config", &config("local/actor.json5")]).output().unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("a router config needs mode"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dir = tempfile::tempdir().unwrap();
    let loud = dir.path().join("loud.json5");
    std::fs::write(&loud, r#"{ mode: "router", listen: { endpoints: ["tcp/127.0.0.1:0"] } }"#).unwrap();
    let out = router().args(["--config", &loud.display().to_string()]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("multicast scouting is on"));
}
