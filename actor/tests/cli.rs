//! The `hri-actor record` command as a user runs it.

use hri_common::dataset::DatasetReader;
use hri_common::model::weights::save_weights;
use hri_common::model::{NetKind, NetParams, TrunkDims, WeightsMeta};
use std::process::Command;

fn actor() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri-actor"))
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "failed: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

#[test]
fn records_the_toy_scene_with_random_and_qnet_policies_and_plays_back() {
    let dir = tempfile::tempdir().unwrap();
    let toy = dir.path().join("toy");
    let text =
        run_ok(actor().args(["record", "--env", "toy", "--steps", "12", "--episode-len", "5", "--out"]).arg(&toy));
    assert!(text.contains("wrote 12 steps in 3 episodes"), "{text}");
    assert_eq!(DatasetReader::open(&toy).unwrap().len(), 12);

    // A Qnet weights file, as a checkpoint holds it.
    let weights = dir.path().join("qnet.safetensors");
    let params = NetParams::new(NetKind::Qnet, TrunkDims::new(100).unwrap(), 4).unwrap();
    save_weights(&weights, WeightsMeta { net: NetKind::Qnet, version: 7, frame_size: 100 }, &params.export().unwrap())
        .unwrap();
    let greedy = dir.path().join("greedy");
    let text = run_ok(actor().args(["record", "--steps", "6", "--qnet"]).arg(&weights).arg("--out").arg(&greedy));
    assert!(text.contains("policy qnet v7 (epsilon 0)"), "{text}");

    // Playback re-records the recorded actions, whatever the policy chose.
    let replayed = dir.path().join("replayed");
    let text = run_ok(
        actor().args(["record", "--env", "playback", "--steps", "100", "--from"]).arg(&toy).arg("--out").arg(&replayed),
    );
    assert!(text.contains("the recording ended before 100 steps"), "{text}");
    let a = DatasetReader::open(&toy).unwrap().read_all().unwrap();
    let b = DatasetReader::open(&replayed).unwrap().read_all().unwrap();
    assert_eq!(a, b);
}

#[test]
fn mismatched_frame_sizes_and_bad_arguments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let weights = dir.path().join("qnet.safetensors");
    let params = NetParams::new(NetKind::Qnet, TrunkDims::new(120).unwrap(), 4).unwrap();
    save_weights(&weights, WeightsMeta { net: NetKind::Qnet, version: 1, frame_size: 120 }, &params.export().unwrap())
        .unwrap();
    let out = actor()
        .args(["record", "--steps", "2", "--qnet"])
        .arg(&weights)
        .arg("--out")
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("takes 120x120 frames"));

    let out = actor().args(["record", "--env", "playback", "--out"]).arg(dir.path().join("y")).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --from"));
    let out = actor().args(["record", "--frame-size", "64", "--out"]).arg(dir.path().join("z")).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("smallest size that works is 100"));
}
