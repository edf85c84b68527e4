//! Helpers shared by the integration tests in `tests/integration/`, and
//! what the test tool `hri-foreign` reports.

pub mod foreign;
pub mod web;

use hri_common::model::greedy::{greedy_action, GreedyMode};
use hri_common::model::input::{frames_tensor, one_hot};
use hri_common::model::{DualQnet, Pnet, Stream};
use hri_common::reward::correct_predictions;
use hri_common::Modality;
use hri_common::{Action, State, Step, NUM_EVENTS};
use hri_learner::TrainConfig;
use hri_sim::env::toy::ToyEnvironment;
use hri_sim::policy::RandomPolicy;
use hri_sim::record::collect;
use hri_sim::ToyScene;
use rand::SeedableRng;

/// The message `hri-outbox-writer` stores under `seq`: different for every
/// seq and long enough that a torn write shows.
pub fn outbox_test_step(seq: u64) -> Vec<u8> {
    format!("step {seq:06};").repeat(64).into_bytes()
}

/// The smallest frame size the paper's network takes: keeps training tests fast.
pub const TEST_FRAME_SIZE: usize = 100;

/// Toy-scene steps under a random policy, with whether a person was in view.
pub fn toy_steps(n: usize, episode_len: usize, seed: u64) -> (Vec<Step>, Vec<bool>) {
    let mut env = ToyEnvironment::new(ToyScene::new(TEST_FRAME_SIZE, seed), episode_len);
    let (steps, _) = collect(&mut env, &mut RandomPolicy::new(seed), n).unwrap();
    let persons = env.persons_in_view()[..steps.len()].to_vec();
    (steps, persons)
}

/// Writes `n` toy steps (episodes of `episode_len`) as a dataset folder at `dir`.
pub fn write_toy_dataset(dir: &std::path::Path, n: usize, episode_len: usize, seed: u64) {
    let mut w = hri_common::dataset::DatasetWriter::create(dir, TEST_FRAME_SIZE, "toy steps for a test").unwrap();
    for s in toy_steps(n, episode_len, seed).0 {
        w.write_step(&s).unwrap();
    }
    w.finish().unwrap();
}

/// A small configuration for tests: the paper's algorithm at a small scale.
pub fn small_config(seed: u64) -> TrainConfig {
    TrainConfig {
        frame_size: TEST_FRAME_SIZE,
        replays_per_episode: 1,
        minibuffer_size: 50,
        minibatch_size: 10,
        seed,
        ..TrainConfig::default()
    }
}

/// Pnet's accuracy (all three events right) on `steps`, and the accuracy of
/// always predicting the most frequent event triple of `steps`.
pub fn pnet_accuracy_and_majority_baseline(pnet: &Pnet, steps: &[Step]) -> (f64, f64) {
    let mut right = 0usize;
    let mut counts = std::collections::HashMap::<[bool; NUM_EVENTS], usize>::new();
    for chunk in steps.chunks(25) {
        let states: Vec<&State> = chunk.iter().map(|s| &s.state).collect();
        let actions: Vec<Action> = chunk.iter().map(|s| s.action).collect();
        let gray = frames_tensor(&states, Modality::Gray).unwrap();
        let p = pnet.probabilities(&gray, &one_hot(&actions).unwrap()).unwrap().to_vec2::<f32>().unwrap();
        for (row, step) in p.iter().zip(chunk) {
            if correct_predictions([row[0], row[1], row[2]], step.events) == NUM_EVENTS {
                right += 1;
            }
            *counts.entry(step.events.to_bools()).or_default() += 1;
        }
    }
    let majority = counts.values().copied().max().unwrap_or(0);
    (right as f64 / steps.len() as f64, majority as f64 / steps.len() as f64)
}

/// The fused greedy action of `qnet` for each state.
pub fn greedy_actions(qnet: &DualQnet, states: &[&State]) -> Vec<Action> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut out = Vec::new();
    for chunk in states.chunks(25) {
        let g = qnet.q_values(Stream::Gray, &frames_tensor(chunk, Modality::Gray).unwrap()).unwrap();
        let d = qnet.q_values(Stream::Depth, &frames_tensor(chunk, Modality::Depth).unwrap()).unwrap();
        for (qg, qd) in g.to_vec2::<f32>().unwrap().iter().zip(d.to_vec2::<f32>().unwrap()) {
            let arr = |v: &[f32]| [v[0], v[1], v[2], v[3]];
            out.push(greedy_action(GreedyMode::Fused, arr(qg), arr(&qd), &mut rng));
        }
    }
    out
}

/// The small fleet the multi-process tests run: one simulated robot per
/// site (the site's preset scene), 100x100 frames, 2 episodes of 100 steps,
/// one minibuffer of 100 per phase, 20 steps/s.
pub fn small_fleet(
    out: &std::path::Path,
    configs: std::path::PathBuf,
    sites: &[&str],
    secure: bool,
) -> hri_launcher::FleetOptions {
    hri_launcher::FleetOptions {
        out: out.to_path_buf(),
        configs,
        port: hri_launcher::processes::free_port(),
        frame_size: TEST_FRAME_SIZE,
        episodes: 2,
        episode_steps: 100,
        minibuffer: 100,
        replays: 1,
        learner_config: None,
        steps_per_second: 20.0,
        sites: sites.iter().map(|s| (s.to_string(), s.to_string())).collect(),
        replay_fed_steps: 0,
        linger: std::time::Duration::from_secs(3),
        timeout: std::time::Duration::from_secs(600),
        secure,
        beside: None,
        monitor: None,
    }
}

/// The small learner the multi-process tests run: `episodes` learning
/// phases, each after 60 new steps, one minibuffer of 60, 100x100 frames.
pub fn small_learner(out: std::path::PathBuf, episodes: u64) -> hri_learner::cli::TrainLiveArgs {
    let mut args = hri_launcher::learner_args(out, episodes, 60, TEST_FRAME_SIZE);
    args.settings.minibuffer = Some(60);
    args.settings.replays = Some(1);
    args
}

/// What a test needs from outside cargo, found or failed with what to install.
/// `scripts/test-all.sh` (the README's test command) installs all of it; a
/// test never passes by skipping over something missing. The one exception,
/// [`needs::skip_forbidden`], is a machine that forbids what a test must do
/// (network namespaces), and it is counted in the test command's summary.
pub mod needs {
    use std::path::PathBuf;

    /// The environment variable naming the file where skips are counted.
    pub const SKIP_LOG_ENV: &str = "HRI_SKIP_LOG";

    /// A venv's Python: `$var`, else the test command's cached venv
    /// `~/.cache/hri-fleet/{venv}`; a test without it fails, naming the fix.
    fn venv_python(var: &str, venv: &str, what: &str) -> PathBuf {
        if let Some(python) = std::env::var_os(var).map(PathBuf::from) {
            assert!(python.is_file(), "{var}={} is not a file: {what}", python.display());
            return python;
        }
        let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_default();
        let cached = home.join(".cache/hri-fleet").join(venv).join("bin/python");
        assert!(
            cached.is_file(),
            "this test needs {what}: {var} is not set and {} does not exist. Run `bash scripts/test-all.sh` \
             once (it installs it there), or set {var} to such a venv's python",
            cached.display()
        );
        cached
    }

    /// The Python of a venv with `hri-robot` (robot/python) installed.
    pub fn robot_python() -> PathBuf {
        venv_python(
            "HRI_ROBOT_PYTHON",
            "robot-venv",
            "a venv with robot/python installed (pip install './robot/python[test]')",
        )
    }

    /// The Python of a venv with eclipse-zenoh from PyPI (`scripts/setup-python-zenoh.sh`).
    pub fn zenoh_python() -> PathBuf {
        venv_python("HRI_ZENOH_PYTHON", "zenoh-venv", "a venv with eclipse-zenoh (bash scripts/setup-python-zenoh.sh)")
    }

    /// A command on PATH, else the test fails naming the Debian package to install.
    pub fn command(name: &str, debian_package: &str) {
        let found = std::process::Command::new("sh")
            .args(["-c", &format!("command -v {name}")])
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            found,
            "this test needs `{name}`: apt-get install {debian_package} (scripts/test-all.sh does, as root)"
        );
    }

    /// Records that `test` skipped because the machine forbids what it does:
    /// printed, and counted by the test command through `HRI_SKIP_LOG`.
    pub fn skip_forbidden(test: &str, reason: &str) {
        println!("SKIP {test}: {reason}");
        eprintln!("SKIP {test}: {reason}");
        if let Some(log) = std::env::var_os(SKIP_LOG_ENV) {
            use std::io::Write;
            let mut f = std::fs::OpenOptions::new().create(true).append(true).open(&log).expect("the skip log opens");
            writeln!(f, "{test}: {reason}").expect("the skip log takes a line");
        }
    }
}
