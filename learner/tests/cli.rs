//! The `hri-learner` binary as a user runs it: train offline, resume, and clear
//! errors for broken input.

use hri_common::dataset::DatasetWriter;
use hri_sim::env::toy::ToyEnvironment;
use hri_sim::policy::RandomPolicy;
use hri_sim::record::record;
use hri_sim::ToyScene;
use std::path::Path;
use std::process::Command;

fn learner() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri-learner"))
}

fn write_toy_dataset(dir: &Path, steps: usize) {
    let mut w = DatasetWriter::create(dir, 100, "cli test").unwrap();
    let mut env = ToyEnvironment::new(ToyScene::new(100, 1), 10);
    record(&mut env, &mut RandomPolicy::new(1), steps, &mut w).unwrap();
    w.finish().unwrap();
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "failed: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

#[test]
fn trains_offline_then_resumes_to_more_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let (data, out) = (dir.path().join("toy"), dir.path().join("train"));
    write_toy_dataset(&data, 40);
    let args = |episodes: &str| {
        let mut c = learner();
        c.args(["train-offline", "--dataset"]).arg(&data).arg("--out").arg(&out);
        c.args(["--episodes", episodes, "--replays", "1", "--minibuffer", "25"]);
        c
    };
    let first = run_ok(&mut args("1"));
    assert!(first.contains("trained on 40 steps"), "{first}");
    assert!(out.join("checkpoints/episode-0001/qnet.safetensors").exists());
    assert!(out.join("checkpoints/episode-0001/pnet.safetensors").exists());

    let second = run_ok(args("2").arg("--resume"));
    assert!(second.contains("resumed after episode 1"), "{second}");
    assert!(out.join("checkpoints/episode-0002/trainer.json").exists());
    // The table lists both episodes: the resumed one and the new one.
    let rows: Vec<&str> = second.lines().filter(|l| l.trim_start().starts_with(['1', '2'])).collect();
    assert_eq!(rows.len(), 2, "{second}");
}

#[test]
fn a_broken_dataset_is_reported_with_file_and_row() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("toy");
    write_toy_dataset(&data, 12);
    let missing = data.join("frames/ep0001/depth_000000_3.png");
    std::fs::remove_file(&missing).unwrap();
    let out = learner()
        .args(["train-offline", "--dataset"])
        .arg(&data)
        .arg("--out")
        .arg(dir.path().join("train"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("depth_000000_3.png"), "{err}");
    // Step 0 of episode 1 is the 11th step: line 12 of steps.csv.
    assert!(err.contains("line 12"), "{err}");
}

#[test]
fn unknown_reward_and_bad_config_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("toy");
    write_toy_dataset(&data, 12);
    let out = learner()
        .args(["train-offline", "--dataset"])
        .arg(&data)
        .args(["--out", "x", "--reward", "generous"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown --reward \"generous\""));

    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "gama = 0.9\n").unwrap();
    let out = learner()
        .args(["train-offline", "--dataset"])
        .arg(&data)
        .args(["--out", "x", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("gama"));
}

#[test]
fn default_config_round_trips_through_a_file() {
    let text = run_ok(learner().arg("default-config"));
    assert!(text.contains("minibuffer_size = 2000"), "{text}");
    let cfg: hri_learner::TrainConfig = toml::from_str(&text).unwrap();
    assert_eq!(cfg, hri_learner::TrainConfig::default());
}

#[test]
fn shipped_configs_parse_and_keep_the_papers_schedule() {
    let cfg: hri_learner::TrainConfig = toml::from_str(include_str!("../configs/toy-fast.toml")).unwrap();
    cfg.validate().unwrap();
    let paper = hri_learner::TrainConfig::default();
    assert_eq!((cfg.pnet_lr, cfg.qnet_rmsprop.lr), (0.002, 0.001));
    assert_eq!(cfg.pnet_loss, hri_learner::PnetLoss::Sum);
    assert_eq!(cfg.qnet_rmsprop.decay, paper.qnet_rmsprop.decay);
    assert_eq!((cfg.minibuffer_size, cfg.minibatch_size, cfg.gamma), (2000, 25, 0.9));
}
