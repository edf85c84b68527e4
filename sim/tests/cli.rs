//! The `hri-sim` commands as a user runs them.

use hri_common::dataset::DatasetReader;
use hri_common::model::weights::save_weights;
use hri_common::model::{NetKind, NetParams, TrunkDims, WeightsMeta};
use std::process::Command;

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri-sim"))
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
    let text = run_ok(
        sim()
            .args(["record", "--env", "toy", "--frame-size", "100", "--steps", "12", "--episode-steps", "5", "--out"])
            .arg(&toy),
    );
    assert!(text.contains("wrote 12 steps in 3 episodes"), "{text}");
    assert_eq!(DatasetReader::open(&toy).unwrap().len(), 12);

    // A Qnet weights file, as a checkpoint holds it.
    let weights = dir.path().join("qnet.safetensors");
    let params = NetParams::new(NetKind::Qnet, TrunkDims::new(100).unwrap(), 4).unwrap();
    save_weights(&weights, WeightsMeta { net: NetKind::Qnet, version: 7, frame_size: 100 }, &params.export().unwrap())
        .unwrap();
    let greedy = dir.path().join("greedy");
    let text = run_ok(
        sim()
            .args(["record", "--scene", "reception", "--frame-size", "100", "--steps", "6", "--qnet"])
            .arg(&weights)
            .arg("--out")
            .arg(&greedy),
    );
    assert!(text.contains("simulated reception (seed 1), policy qnet v7 (epsilon 0)"), "{text}");
    assert!(text.contains("evaluator labels: W "), "{text}");
    assert!(DatasetReader::open(&greedy).unwrap().read_all().unwrap().iter().all(|s| s.label.is_some()));

    // Playback re-records the recorded actions, whatever the policy chose.
    let replayed = dir.path().join("replayed");
    let text = run_ok(
        sim().args(["record", "--env", "playback", "--steps", "100", "--from"]).arg(&toy).arg("--out").arg(&replayed),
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
    let out = sim()
        .args(["record", "--steps", "2", "--qnet"])
        .arg(&weights)
        .arg("--out")
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("takes 120x120 frames"));

    let out = sim().args(["record", "--env", "playback", "--out"]).arg(dir.path().join("y")).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --from"));
    let out = sim().args(["record", "--frame-size", "64", "--out"]).arg(dir.path().join("z")).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("smallest size that works is 100"));
    // A robot acts in the fleet, not in a recording.
    let out = sim().args(["record", "--env", "robot", "--out"]).arg(dir.path().join("r")).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("hri-actor run --env robot"));
}

#[test]
fn a_contact_sheet_is_a_png_of_the_recorded_state() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("cafe");
    run_ok(sim().args(["record", "--frame-size", "100", "--steps", "3", "--out"]).arg(&data));
    let png = dir.path().join("sheet.png");
    let text = run_ok(sim().args(["contact-sheet", "--step", "2", "--dataset"]).arg(&data).arg("--out").arg(&png));
    assert!(text.contains("wrote"), "{text}");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let info = decoder.read_info().unwrap().info().clone();
    assert!(info.width > 8 * 100 && info.height > 2 * 100, "{}x{}", info.width, info.height);

    let out =
        sim().args(["contact-sheet", "--step", "9", "--dataset"]).arg(&data).arg("--out").arg(&png).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no step 9 in episode 0"));
}

#[test]
fn a_scene_file_is_checked_and_a_bad_one_refused_with_key_and_reason() {
    let dir = tempfile::tempdir().unwrap();
    let text = run_ok(sim().args(["scene", "common-room"]));
    assert!(text.contains("name = \"common-room\""));
    let mine = dir.path().join("atrium.toml");
    std::fs::write(
        &mine,
        text.replace("common-room", "atrium").replace("parties_per_minute = 1.5", "parties_per_minute = -2.0"),
    )
    .unwrap();
    let out = sim()
        .args(["record", "--steps", "2", "--frame-size", "100", "--scene"])
        .arg(&mine)
        .arg("--out")
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("`arrivals.parties_per_minute` must be in [0, 60], got -2"), "{err}");
    std::fs::write(&mine, text.replace("common-room", "atrium")).unwrap();
    let ok = run_ok(
        sim()
            .args(["record", "--steps", "2", "--frame-size", "100", "--scene"])
            .arg(&mine)
            .arg("--out")
            .arg(dir.path().join("y")),
    );
    assert!(ok.contains("simulated atrium"), "{ok}");
}
