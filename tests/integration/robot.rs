//! A robot joins the fleet through the robot protocol
//! (docs/robot-protocol.md). The fake robot of `robot/python` (the
//! package `hri-robot`, on eclipse-zenoh from PyPI, in the venv `.ci/run`
//! installs) serves a recorded dataset to `hri-actor run --env robot`,
//! whose steps go through a real router to the replay service and train
//! the learner, whose weights come back to the actor.

use hri_actor::cli::DetectorKind;
use hri_launcher::processes::{free_port, start, wait_for_port, Binaries, Proc};
use hri_launcher::{actor_summary, client, replay_stats, ActorEnv, ActorSpec, Cmdlines};
use hri_tests::{small_learner, write_toy_dataset, TEST_FRAME_SIZE};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/local")
}

/// A router and a replay service on a free port, and the robot venv's Python.
struct Bench {
    python: PathBuf,
    dir: tempfile::TempDir,
    port: u16,
    cmd: Cmdlines,
    bins: Binaries,
    logs: PathBuf,
    _processes: Vec<Proc>,
}

impl Bench {
    /// Fails, naming what to install, where there is no robot venv.
    fn start() -> Bench {
        let python = hri_tests::needs::robot_python();
        let dir = tempfile::tempdir().unwrap();
        let port = free_port();
        let cmd = Cmdlines::new(configs(), format!("tcp/127.0.0.1:{port}"));
        let (bins, logs) = (Binaries::for_tests(), dir.path().join("logs"));
        let router = start(&bins, "hri-router", "router", &cmd.router(), &logs).unwrap();
        assert!(wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)));
        let replay_args = cmd.replay(&dir.path().join("replay"), TEST_FRAME_SIZE);
        let replay = start(&bins, "hri-replay", "replay", &replay_args, &logs).unwrap();
        Bench { python, dir, port, cmd, bins, logs, _processes: vec![router, replay] }
    }
}

/// The actor of the fake robot `lab/fake-1`: `steps` steps as fast as it
/// answers, episodes of `episode_steps`, commands sent again after `timeout_s`.
fn robot_actor(dir: &Path, steps: usize, episode_steps: usize, timeout_s: f64) -> ActorSpec {
    ActorSpec {
        site: "lab".into(),
        robot: "fake-1".into(),
        env: ActorEnv::Robot { episode_steps, timeout_s },
        frame_size: TEST_FRAME_SIZE,
        steps,
        steps_per_second: 0.0,
        outbox: dir.join("outbox"),
        seed: 3,
    }
}

struct KillOnDrop(Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One line of the fake robot's served log (hri_robot/driver.py `_note`).
#[derive(Debug, serde::Deserialize)]
struct Served {
    step_id: u64,
    command: String,
    policy_version: u64,
    faulty: bool,
    fault: Option<String>,
    resent: bool,
    episode_over: bool,
    handshake: Option<bool>,
    boot_id: String,
    events: Option<std::collections::BTreeMap<String, bool>>,
}

fn served(path: &Path) -> Vec<Served> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("served log line {l:?}: {e}")))
        .collect()
}

fn start_fake_robot(python: &Path, dir: &Path, port: u16, name: &str, extra: &[&str]) -> (KillOnDrop, PathBuf) {
    let stdout = dir.join(format!("{name}.out"));
    let mut cmd = Command::new(python);
    cmd.args(["-m", "hri_robot.cli", "fake", "--site", "lab", "--robot", "fake-1"])
        .args(["--connect", &format!("tcp/127.0.0.1:{port}")])
        .args(["--served-log", &dir.join("served.jsonl").display().to_string()])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(dir.join(format!("{name}.log"))).unwrap());
    let child = KillOnDrop(cmd.spawn().expect("the robot venv's python runs"));
    (child, stdout)
}

/// The first line of `path` (a robot's stdout) holding `text`; fails when the robot exits first.
fn wait_for_text(robot: &mut KillOnDrop, path: &Path, text: &str, timeout: Duration) -> String {
    let started = Instant::now();
    loop {
        let s = std::fs::read_to_string(path).unwrap_or_default();
        if let Some(line) = s.lines().find(|l| l.contains(text)) {
            return line.to_string();
        }
        let stderr = || std::fs::read_to_string(path.with_extension("log")).unwrap_or_default();
        if let Some(status) = robot.0.try_wait().unwrap() {
            panic!("the fake robot exited ({status}) before {text:?}:\n{s}\n{}", stderr());
        }
        assert!(started.elapsed() < timeout, "no {text:?} in {} after {timeout:?}:\n{s}\n{}", path.display(), stderr());
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The whole chain: fake Python robot <-> `hri-actor --env robot` <->
/// router <-> replay service <-> learner. The fake robot sends a bad reply
/// every 23rd (each kind in turn: wrong size, truncated, a step id never
/// asked for, NaN depth, 7 frames), and hangs mid-step on its 120th
/// command, when it is killed with SIGKILL and started again. Every bad
/// reply is refused and counted, every step the robot served is stored
/// once, byte for byte, and the robot ends up acting on the learner's weights.
#[test]
fn a_fake_python_robot_trains_through_the_fleet_and_a_robot_killed_mid_step_loses_nothing() {
    let bench = Bench::start();
    let Bench { python, dir, port, cmd, bins, logs, .. } = &bench;
    let (d, port) = (dir.path(), *port);
    write_toy_dataset(&d.join("dataset"), 150, 30, 4);
    let learner = small_learner(d.join("learner"), 2);
    let _learner = start(bins, "hri-learner", "learner", &cmd.learner(&learner), logs).unwrap();

    let dataset = d.join("dataset").display().to_string();
    let (mut first, first_out) = start_fake_robot(
        python,
        d,
        port,
        "robot-1",
        &["--dataset", &dataset, "--faults-every", "23", "--stall-at", "120"],
    );
    wait_for_text(&mut first, &first_out, "HRI-ROBOT-UP", Duration::from_secs(60));
    const STEPS: usize = 400;
    let spec = ActorSpec { steps_per_second: 20.0, ..robot_actor(d, STEPS, 40, 5.0) };
    let mut actor = start(bins, "hri-actor", "actor", &cmd.actor(&spec), logs).unwrap();

    // Mid-step: the robot has the command and its frames, and never answers.
    // It is killed after the actor's 5 s timeout, so the actor meets both a
    // silent robot and a vanished one.
    let stalled = wait_for_text(&mut first, &first_out, "HRI-ROBOT-STALLED", Duration::from_secs(120));
    let stalled_id: u64 = stalled.rsplit('=').next().unwrap().trim().parse().unwrap();
    std::thread::sleep(Duration::from_secs(6));
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    let before_restart = served(&d.join("served.jsonl"));
    assert!(before_restart.iter().all(|s| s.step_id != stalled_id), "the stalled step was never sent");
    std::thread::sleep(Duration::from_secs(2));
    let (mut second, second_out) =
        start_fake_robot(python, d, port, "robot-2", &["--dataset", &dataset, "--faults-every", "23"]);
    wait_for_text(&mut second, &second_out, "HRI-ROBOT-UP", Duration::from_secs(60));

    let status = actor.wait_timeout(Duration::from_secs(240)).unwrap();
    assert!(status.success(), "actor: {}", actor.log_tail(30));
    let a = actor_summary(&actor).unwrap();
    let io = a.robot_io.expect("a robot actor reports its robot's replies");
    let log = served(&d.join("served.jsonl"));
    println!("actor: {a:?}");
    let boots: BTreeSet<&str> = log.iter().map(|s| s.boot_id.as_str()).collect();
    let faulty = log.iter().filter(|s| s.faulty).count() as u64;
    let acts: BTreeSet<u64> = log.iter().filter(|s| s.command == "act" && !s.faulty).map(|s| s.step_id).collect();
    let observes = log.iter().filter(|s| s.command == "observe" && !s.faulty && !s.resent).count();
    println!(
        "robot: {} replies from {} boots, {faulty} faulty; distinct steps acted {}; actor: {io:?}",
        log.len(),
        boots.len(),
        acts.len()
    );

    // The restarted robot was sent the step the first one died in, again.
    assert_eq!(boots.len(), 2);
    assert!(log.iter().any(|s| s.step_id == stalled_id && s.boot_id != before_restart[0].boot_id));
    assert!(io.unanswered >= 1, "{io:?}");
    // Every bad reply refused, nothing else; each one's command sent again and answered.
    let kinds: BTreeSet<&str> = log.iter().filter_map(|s| s.fault.as_deref()).collect();
    assert_eq!(
        kinds,
        BTreeSet::from(["nan_depth", "swapped_size", "truncated", "unknown_step", "wrong_count", "wrong_size"])
    );
    assert_eq!(io.refused, faulty);
    // A timeout is a silence, not an error of the driver's.
    assert_eq!(io.errors, 0, "{io:?}");
    assert_eq!(io.taken, acts.len() as u64 + observes as u64);
    assert_eq!(io.extra, 0);
    // What the robot served is what the actor recorded: one good reply per
    // step, and the events the robot reported are the events stored.
    let good: Vec<&Served> = log.iter().filter(|s| s.command == "act" && !s.faulty && !s.resent).collect();
    assert_eq!(good.len(), acts.len(), "one good reply per step");
    let count = |f: &dyn Fn(&Served) -> bool| good.iter().filter(|s| f(s)).count();
    let event = |s: &Served, e: &str| s.events.as_ref().is_some_and(|m| m[e]);
    let served_events =
        [count(&|s| s.handshake == Some(true)), count(&|s| event(s, "eye_contact")), count(&|s| event(s, "smile"))];
    assert_eq!(a.events, served_events);
    // The recording's episodes (30 steps) end the actor's (40) where the robot says so.
    let over = count(&|s| s.episode_over);
    // Each end the robot reported ended one of the actor's episodes.
    println!("the robot ended {over} episodes; the actor had {}", a.episodes);
    assert!(over >= STEPS / 30 - 2 && a.episodes >= over, "{over} episode ends, {} episodes", a.episodes);
    // Every step the robot served is stored once, byte for byte.
    assert_eq!(acts.len(), STEPS);
    assert_eq!(a.steps, STEPS);
    assert_eq!((a.outbox_depth, a.acknowledged), (0, STEPS as u64));
    let session = client(&configs(), &format!("tcp/127.0.0.1:{port}")).unwrap();
    let stats = replay_stats(&session, "main").expect("the replay service answers");
    let stream = stats.robots.iter().find(|r| r.outbox == a.outbox).expect("the robot's stream");
    assert_eq!((stream.stored, stream.next_expected), (STEPS as u64, a.next_seq));
    assert_eq!(Some(stream.digest.as_str()), a.digest.as_deref(), "content differs");
    assert_eq!(stats.refused, 0);
    // The robot acted on the learner's weights: its later commands were chosen by them.
    assert!(!a.versions.is_empty() && a.final_version >= 1, "{a:?}");
    assert!(log.iter().any(|s| s.command == "act" && s.policy_version == a.final_version));
}

/// The actor's own detector (`--detector opencv`: the paper's OpenCV
/// detector of robot/python, run by the actor on the frames it received)
/// on real photographs: the fake robot shows scikit-image's `camera()` (a
/// man looking away) and `astronaut()` (a smiling face looking at the
/// camera) on alternate steps, and sends no detections (`--detector none`:
/// an actor that took the driver's would refuse every reply). The actor
/// finds eye contact and smile on exactly the astronaut's steps.
#[test]
fn the_actors_own_detector_finds_eye_contact_and_smile_where_the_photographs_show_them() {
    let bench = Bench::start();
    let Bench { python, dir, port, cmd, bins, logs, .. } = &bench;
    let (d, port) = (dir.path(), *port);
    let (mut robot, robot_out) =
        start_fake_robot(python, d, port, "robot", &["--scikit-image", "--touch", "never", "--detector", "none"]);
    wait_for_text(&mut robot, &robot_out, "HRI-ROBOT-UP", Duration::from_secs(60));
    const STEPS: usize = 12;
    let spec = robot_actor(d, STEPS, 100, 30.0);
    let args = cmd.actor_with(&spec, |run| {
        run.robot_io.detector = DetectorKind::Opencv;
        run.robot_io.detector_python = python.clone();
    });
    let mut actor = start(bins, "hri-actor", "actor", &args, logs).unwrap();
    let status = actor.wait_timeout(Duration::from_secs(180)).unwrap();
    assert!(status.success(), "actor: {}", actor.log_tail(30));
    let a = actor_summary(&actor).unwrap();
    let log = served(&d.join("served.jsonl"));
    println!("the actor's detections (handshake, eye contact, smile): {:?}", a.events);
    // The driver sent none: the events are the actor's own.
    assert!(log.iter().all(|s| s.events.is_none()));
    // The photographs alternate, the first act showing camera(): the astronaut on every second step.
    assert_eq!(a.steps, STEPS);
    assert_eq!(a.events, [0, STEPS / 2, STEPS / 2]);
}

/// A driver that can never be right (here a fake robot whose every reply
/// is truncated) makes the robot act for nothing: after 10
/// refused replies in a row to one command the actor stops and says why,
/// rather than loop forever.
#[test]
fn an_actor_stops_with_the_reason_when_every_reply_of_its_driver_is_refused() {
    let bench = Bench::start();
    let Bench { python, dir, port, cmd, bins, logs, .. } = &bench;
    let (d, port) = (dir.path(), *port);
    let (mut robot, robot_out) = start_fake_robot(
        python,
        d,
        port,
        "robot",
        &["--scikit-image", "--faults-every", "1", "--fault-kinds", "truncated"],
    );
    wait_for_text(&mut robot, &robot_out, "HRI-ROBOT-UP", Duration::from_secs(60));
    let mut actor = start(bins, "hri-actor", "actor", &cmd.actor(&robot_actor(d, 5, 100, 10.0)), logs).unwrap();
    let status = actor.wait_timeout(Duration::from_secs(120)).unwrap();
    let stderr = std::fs::read_to_string(&actor.stderr).unwrap();
    let error = stderr.lines().find(|l| l.starts_with("error:")).unwrap_or_default().to_string();
    println!("{error}");
    assert!(!status.success(), "{}", actor.log_tail(30));
    assert!(error.contains("were refused 10 times in a row"), "{}", actor.log_tail(20));
    assert_eq!(served(&d.join("served.jsonl")).iter().filter(|s| s.faulty).count(), 10);
}
