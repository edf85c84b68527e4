//! `hri-router` as a user runs it: it listens where told, stops cleanly on
//! SIGTERM, and refuses a config that is not a router's or that would multicast.

use hri_launcher::processes::{free_port, start, wait_for_port, Binaries};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

fn router() -> Command {
    let mut c = Command::new(Binaries::for_tests().path("hri-router").unwrap());
    c.stdin(Stdio::null());
    c
}

fn config(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config").join(file).display().to_string()
}

#[test]
fn listens_on_the_given_endpoint_and_stops_on_sigterm() {
    let port = free_port();
    let logs = tempfile::tempdir().unwrap();
    let args = ["--config", &config("local/router.json5"), "--listen", &format!("tcp/127.0.0.1:{port}")];
    let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    let mut p = start(&Binaries::for_tests(), "hri-router", "router", &args, logs.path()).unwrap();
    let up = wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20));
    let status = p.terminate(Duration::from_secs(20));
    assert!(up, "the router did not listen on {port}: {}", p.log_tail(10));
    let status = status.expect("it ran");
    assert!(status.success(), "SIGTERM is a clean stop, not a kill: {status}");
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
    let loud: PathBuf = dir.path().join("loud.json5");
    std::fs::write(&loud, r#"{ mode: "router", listen: { endpoints: ["tcp/127.0.0.1:0"] } }"#).unwrap();
    let out = router().args(["--config", &loud.display().to_string()]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("multicast scouting is on"));
}
