//! The binaries run anywhere: the fleet's six binaries, copied out of the
//! target dir into a folder of their own (what `cargo install` gives, without
//! a release build), run the main job from an empty folder outside the
//! checkout. Nothing there but the binaries: the Zenoh configs and the
//! learner's settings come from inside them.

use hri_launcher::processes::{free_port, Binaries};
use std::process::Command;

const BINARIES: [&str; 7] =
    ["hri-fleet", "hri-router", "hri-replay", "hri-learner", "hri-actor", "hri-sim", "hri-monitor"];

#[test]
fn hri_fleet_copied_out_of_the_checkout_runs_the_main_job_from_an_empty_folder() {
    let built = Binaries::for_tests();
    let place = tempfile::tempdir().unwrap();
    let checkout = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().canonicalize().unwrap();
    assert!(!place.path().canonicalize().unwrap().starts_with(&checkout), "the temp folder is inside the checkout");
    let bin = place.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    for name in BINARIES {
        let from =
            built.path(name).unwrap_or_else(|e| panic!("{e}: cargo builds the workspace's binaries with the tests"));
        std::fs::copy(&from, bin.join(name)).unwrap();
    }
    let work = place.path().join("work");
    std::fs::create_dir(&work).unwrap();

    let out = Command::new(bin.join("hri-fleet"))
        .current_dir(&work)
        .env_remove("HRI_ZENOH_SECRETS")
        .env_remove("HRI_ZENOH_CREDENTIALS")
        .args(["--port", &free_port().to_string()])
        .args(["--episodes", "1", "--episode-steps", "40", "--minibuffer", "50", "--replays", "1"])
        .args(["--replay-fed-steps", "20", "--linger-s", "2", "--timeout-min", "5"])
        // Its monitor on a free port: tests run side by side.
        .args(["--monitor", "127.0.0.1:0"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = stderr.lines().rev().take(40).collect();
    assert!(
        out.status.success(),
        "hri-fleet failed:\n{stdout}\n{}",
        tail.into_iter().rev().collect::<Vec<_>>().join("\n")
    );
    assert!(stdout.contains("every step stored exactly once (content compared): yes"), "{stdout}");
    assert!(stdout.contains("4 of 4 robots ended on the newest weights (version 1)"), "{stdout}");
    assert!(stdout.contains("the fleet's page: http://127.0.0.1:"), "{stdout}");
    // The embedded defaults it ran with are written beside its run, for the reader.
    for file in ["router.json5", "actor.json5", "replay.json5", "learner.json5", "monitor.json5", "toy-fast.toml"] {
        assert!(work.join("runs/fleet/configs").join(file).is_file(), "{file} not written");
    }
    println!(
        "{}",
        stdout
            .lines()
            .filter(|l| l.contains("robots ended") || l.contains("exactly once"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}
