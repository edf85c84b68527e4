//! The fleet over Zenoh, for real: a router, the replay service, the learner
//! and the actors as separate processes on 127.0.0.1 (docs/design.md §3-7), started
//! from the workspace's binaries (`cargo build --workspace --bins`; `cargo
//! test --workspace` builds them).

use hri_common::fleet::ActorSummary;
use hri_launcher::processes::{free_port, start, wait_for_port, Binaries, Proc};
use hri_launcher::{
    actor_summary, client, replay_stats, run_fleet, ActorEnv, ActorSpec, BesideSpec, Cmdlines, FleetOptions,
};
use hri_learner::cli::TrainLiveArgs;
use hri_tests::foreign::ForeignSent;
use hri_tests::{small_fleet, small_learner, TEST_FRAME_SIZE};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/local")
}

#[test]
fn the_fleet_trains_shares_weights_and_stores_every_step_once() {
    let dir = tempfile::tempdir().unwrap();
    let options = FleetOptions {
        replay_fed_steps: 60,
        // As the main job runs it: with its monitor.
        monitor: Some("127.0.0.1:0".parse().unwrap()),
        ..small_fleet(dir.path(), configs(), &["cafeteria", "reception", "common-room"], false)
    };
    let report = run_fleet(&Binaries::for_tests(), &options).unwrap();
    println!("{}", report.render());
    assert!(report.monitor_url.as_deref().is_some_and(|u| u.starts_with("http://127.0.0.1:")));
    assert_eq!(report.actors.len(), 4);
    assert!(report.newest_version() >= 2, "{:?}", report.episodes);
    for a in &report.actors {
        assert_eq!(
            a.final_version,
            report.newest_version(),
            "{}/{} did not end on the newest weights",
            a.site,
            a.robot
        );
        // Counted per robot, not sampled: what it took is what the replay service holds.
        assert_eq!(report.stored(&a.site, &a.robot), a.steps as u64, "{}/{}", a.site, a.robot);
        assert_eq!((a.outbox_depth, a.acknowledged), (0, a.steps as u64));
        assert!(a.steps > 50);
    }
    assert!(report.every_step_stored_once());
    // Nothing refused where nothing bad was sent: the counts the foreign
    // process's test compares are not noise.
    assert_eq!(report.replay.refused, 0);
    assert_eq!((report.replay.refused_requests, report.refused_reports), (0, 0));
    assert!(report.actors.iter().all(|a| a.refused == 0), "{:?}", report.actors);
}

/// The foreign process: while the fleet trains, a
/// process that is not part of it puts garbage, truncated messages, another
/// schema, another kind, wrong frame sizes, oversized payloads, NaN weights
/// (signed with the learner's key, as if it had leaked), forged
/// acknowledgements and bad sample requests on every key the fleet listens
/// on. Every receiver refuses and counts exactly what was put, no process
/// exits, and the fleet's own checks still pass.
#[test]
fn the_fleet_passes_beside_a_foreign_process_putting_garbage_on_every_key() {
    let dir = tempfile::tempdir().unwrap();
    let sites = ["cafeteria", "reception", "common-room"];
    let mut options = small_fleet(dir.path(), configs(), &sites, false);
    let mut args = vec!["--zenoh".to_string(), configs().join("actor.json5").display().to_string()];
    args.extend(["--connect".into(), format!("tcp/127.0.0.1:{}", options.port)]);
    args.extend(["--frame-size".into(), TEST_FRAME_SIZE.to_string()]);
    for site in sites {
        args.extend(["--robot".into(), format!("{site}/pepper-1")]);
    }
    // The learner's key, as if leaked (the main job writes its pair there).
    let key = options.out.join("keys").join("weights-signing.key");
    args.extend(["--signing-key".into(), key.display().to_string()]);
    options.beside = Some(BesideSpec { bin: "hri-foreign".into(), args, timeout: Duration::from_secs(240) });
    let report = run_fleet(&Binaries::for_tests(), &options).unwrap();
    let stdout = report.beside_stdout.clone().unwrap_or_default();
    let sent = ForeignSent::find_in(&stdout).expect("hri-foreign printed what it sent").unwrap();
    println!("{}", report.render());
    println!("the foreign process sent: {sent:?}");
    let robots = sites.len() as u64;
    assert_eq!(sent.robots, robots);
    assert!(sent.signed_with_learner_key);
    assert_eq!((sent.steps_per_robot, sent.acks_per_robot, sent.weights, sent.reports), (8, 6, 8, 5));
    // The fleet's own checks, as in the test without the foreign process.
    assert!(report.newest_version() >= 2, "{:?}", report.episodes);
    assert!(report.every_step_stored_once(), "{}", report.render());
    for a in &report.actors {
        assert_eq!(a.final_version, report.newest_version(), "{}/{} is not on the learner's weights", a.site, a.robot);
        assert!(
            !a.versions.contains(&500) && !a.versions.contains(&501),
            "{}/{} took foreign weights",
            a.site,
            a.robot
        );
        // Every bad weights message and acknowledgement, and nothing else.
        assert_eq!(a.refused, sent.weights + sent.acks_per_robot, "{}/{}", a.site, a.robot);
    }
    // The replay service refused every bad step, made no stream for the
    // foreign outbox, and answered every bad sample request with an error.
    assert_eq!(report.replay.refused, robots * sent.steps_per_robot);
    assert_eq!(report.replay.beyond_window, robots * sent.beyond_window_per_robot);
    assert_eq!(report.replay.robots.len(), sites.len(), "{:?}", report.replay.robots);
    assert_eq!(report.replay.refused_requests, sent.sample_requests);
    assert_eq!(sent.sample_requests_answered_with_an_error, sent.sample_requests);
    assert_eq!(report.refused_reports, sent.reports);
}

/// A router, a replay service and the command lines for more, on a free port.
struct Bench {
    bins: Binaries,
    dir: tempfile::TempDir,
    port: u16,
    cmd: Cmdlines,
}

impl Bench {
    fn new() -> Bench {
        let port = free_port();
        let cmd = Cmdlines::new(configs(), format!("tcp/127.0.0.1:{port}"));
        Bench { bins: Binaries::for_tests(), dir: tempfile::tempdir().unwrap(), port, cmd }
    }

    fn logs(&self) -> PathBuf {
        self.dir.path().join("logs")
    }

    fn router(&self, name: &str) -> Proc {
        let p = start(&self.bins, "hri-router", name, &self.cmd.router(), &self.logs()).unwrap();
        assert!(wait_for_port(&format!("127.0.0.1:{}", self.port), Duration::from_secs(20)));
        p
    }

    fn replay(&self, name: &str) -> Proc {
        start(
            &self.bins,
            "hri-replay",
            name,
            &self.cmd.replay(&self.dir.path().join("replay"), TEST_FRAME_SIZE),
            &self.logs(),
        )
        .unwrap()
    }

    /// A simulated robot at `site` taking `steps` steps at `rate`.
    fn actor(&self, site: &str, steps: usize, rate: f64) -> Proc {
        let spec = ActorSpec {
            site: site.into(),
            robot: "r1".into(),
            env: ActorEnv::Sim { scene: site.into() },
            frame_size: TEST_FRAME_SIZE,
            steps,
            steps_per_second: rate,
            outbox: self.dir.path().join(format!("outbox-{site}")),
            seed: 1,
        };
        start(&self.bins, "hri-actor", &format!("actor-{site}"), &self.cmd.actor(&spec), &self.logs()).unwrap()
    }

    /// A learner that trains until `episodes` are done, in `out`.
    fn learner(&self, name: &str, episodes: u64, resume: bool) -> Proc {
        self.learner_with(name, episodes, resume, |_| {})
    }

    /// [`Bench::learner`] with its flags changed by `change`.
    fn learner_with(&self, name: &str, episodes: u64, resume: bool, change: impl FnOnce(&mut TrainLiveArgs)) -> Proc {
        let mut args = small_learner(self.dir.path().join("learner"), episodes);
        args.settings.resume = resume;
        change(&mut args);
        start(&self.bins, "hri-learner", name, &self.cmd.learner(&args), &self.logs()).unwrap()
    }

    /// Waits for an actor to finish and returns its summary.
    fn finish(&self, a: &mut Proc) -> ActorSummary {
        let status = a.wait_timeout(Duration::from_secs(180)).unwrap();
        assert!(status.success(), "{}: {}", a.name, a.log_tail(20));
        actor_summary(a).unwrap()
    }
}

#[test]
fn an_outage_of_the_router_loses_no_step_and_does_not_slow_the_robots() {
    let bench = Bench::new();
    let mut router = bench.router("router-1");
    let _replay = bench.replay("replay");
    const STEPS: usize = 240;
    const RATE: f64 = 20.0;
    let started = Instant::now();
    let mut actors: Vec<_> = ["cafeteria", "reception"].iter().map(|site| bench.actor(site, STEPS, RATE)).collect();
    // The router goes down 3 s in, for 4 s: about 80 of each robot's 240 steps
    // are taken while nothing reaches the replay service.
    std::thread::sleep(Duration::from_secs(3));
    router.terminate(Duration::from_secs(5));
    let down_at = started.elapsed();
    std::thread::sleep(Duration::from_secs(4));
    let _router = bench.router("router-2");
    println!("router down from {:.1} s to {:.1} s", down_at.as_secs_f64(), started.elapsed().as_secs_f64());

    let mut digests = std::collections::HashMap::new();
    for a in &mut actors {
        let line = bench.finish(a);
        println!(
            "{}/{}: {} steps at {:.1} steps/s, outbox {}, {} resends",
            line.site, line.robot, line.steps, line.steps_per_second, line.outbox_depth, line.resends
        );
        digests.insert(line.site.clone(), line.digest.clone());
        assert_eq!((line.steps, line.outbox_depth, line.acknowledged), (STEPS, 0, STEPS as u64));
        // The outage was real: the robot had to resend what the router dropped.
        assert!(line.resends > 0, "no resend: the outage did not bite");
        // Acting never waited for the network.
        assert!(line.steps_per_second > 0.9 * RATE, "{}", line.steps_per_second);
    }
    let session = client(&configs(), &bench.cmd.endpoint).unwrap();
    let stats = replay_stats(&session, "main").unwrap();
    for site in ["cafeteria", "reception"] {
        let r = stats.robots.iter().find(|r| r.robot.site == site).unwrap();
        println!("replay holds {} steps of {site} ({} duplicates dropped)", r.stored, r.duplicates);
        assert_eq!((r.stored, r.next_expected), (STEPS as u64, STEPS as u64), "{site}");
        // The same steps, not only as many: the content chain of what the
        // robot took equals the one of what the replay service stored.
        assert_eq!(digests[site].as_deref(), Some(r.digest.as_str()), "{site}: stored steps differ from those taken");
    }
    assert_eq!(stats.in_memory, 2 * STEPS as u64);
}

/// The fleet's experience as a dataset. Two robots' steps,
/// exported while the replay service runs, read back by the dataset reader:
/// every stored step, with the frames, action and events the log holds for
/// it, one episode per robot episode; then offline training runs on it.
#[test]
fn the_replay_log_exports_as_a_dataset_that_reads_back_and_trains() {
    use hri_common::dataset::DatasetReader;
    use hri_common::fleet::StepMessage;
    use hri_learner::replay_service::log::LogSnapshot;
    use std::collections::HashMap;

    let bench = Bench::new();
    let _router = bench.router("router");
    let _replay = bench.replay("replay");
    const STEPS: usize = 70;
    let mut actors: Vec<_> = ["cafeteria", "reception"].iter().map(|site| bench.actor(site, STEPS, 40.0)).collect();
    for a in &mut actors {
        let line = bench.finish(a);
        assert_eq!((line.steps, line.acknowledged), (STEPS, STEPS as u64), "{}", line.site);
    }
    let session = client(&configs(), &bench.cmd.endpoint).unwrap();
    let stats = replay_stats(&session, "main").unwrap();
    assert_eq!(stats.total_stored(), 2 * STEPS as u64);

    let log_dir = bench.dir.path().join("replay");
    let out = bench.dir.path().join("exported");
    let args: Vec<String> =
        ["export", "--dir", log_dir.to_str().unwrap(), "--out", out.to_str().unwrap()].map(String::from).into();
    let mut export = start(&bench.bins, "hri-replay", "export", &args, &bench.logs()).unwrap();
    let status = export.wait_timeout(Duration::from_secs(120)).unwrap();
    assert!(status.success(), "{}", export.log_tail(20));
    let printed = std::fs::read_to_string(&export.stdout).unwrap();
    assert!(printed.contains(&format!("{} steps in", 2 * STEPS)), "{printed}");

    // What the log holds, by robot and (episode, step).
    let mut logged: HashMap<(String, u32, u32), StepMessage> = HashMap::new();
    LogSnapshot::open(&log_dir)
        .unwrap()
        .scan(|_, bytes| {
            let m = StepMessage::from_bytes(bytes).unwrap();
            logged.insert((m.robot.site.clone(), m.episode, m.step), m);
        })
        .unwrap();
    assert_eq!(logged.len(), 2 * STEPS);
    let robot_episodes: std::collections::HashSet<(String, u32)> =
        logged.keys().map(|(site, episode, _)| (site.clone(), *episode)).collect();
    let reader = DatasetReader::open(&out).unwrap();
    assert_eq!((reader.len(), reader.manifest().frame_size), (2 * STEPS, TEST_FRAME_SIZE));
    assert_eq!(reader.manifest().episodes, robot_episodes.len(), "one dataset episode per robot episode");
    let sources = std::fs::read_to_string(out.join("sources.csv")).unwrap();
    // episode,site,robot,outbox,robot_episode,...: the dataset episode's robot.
    let site_of: HashMap<u32, (String, u32)> = sources
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), (f[1].to_string(), f[4].parse().unwrap()))
        })
        .collect();
    for step in reader.read_all().unwrap() {
        let (site, robot_episode) = &site_of[&step.episode];
        let want = logged.remove(&(site.clone(), *robot_episode, step.index)).expect("a logged step, exported once");
        let want = want.into_step();
        assert_eq!(
            (&step.state, step.action, step.events, step.terminal),
            (&want.state, want.action, want.events, want.terminal),
            "{site} step {}",
            step.index
        );
    }
    assert!(logged.is_empty(), "steps of the log not exported: {}", logged.len());

    let learner = bench.dir.path().join("offline");
    let args: Vec<String> = [
        "train-offline",
        "--dataset",
        out.to_str().unwrap(),
        "--out",
        learner.to_str().unwrap(),
        "--episodes",
        "1",
        "--minibuffer",
        "40",
        "--replays",
        "1",
    ]
    .map(String::from)
    .into();
    let mut train = start(&bench.bins, "hri-learner", "train-offline", &args, &bench.logs()).unwrap();
    let status = train.wait_timeout(Duration::from_secs(300)).unwrap();
    assert!(status.success(), "{}", train.log_tail(20));
    // It trained on the exported steps: one learning phase that replayed
    // them, with a finite Pnet loss, saved as the newest checkpoint.
    let ckpt = hri_learner::checkpoint::load_latest(&learner).unwrap().expect("a checkpoint of train-offline");
    assert_eq!(ckpt.progress.episodes_done, 1);
    let phase = &ckpt.history[0];
    assert!(phase.transitions >= 40 && phase.minibatches > 0, "{phase:?}");
    assert!(phase.pnet_loss.is_some_and(f32::is_finite), "{phase:?}");
}

#[test]
fn a_crash_of_the_replay_service_loses_no_acknowledged_step() {
    let bench = Bench::new();
    let _router = bench.router("router");
    let mut replay = bench.replay("replay-1");
    const STEPS: usize = 160;
    let mut actor = bench.actor("reception", STEPS, 20.0);
    // Killed (SIGKILL) mid-run: what it acknowledged is in its synced log.
    std::thread::sleep(Duration::from_secs(3));
    replay.kill();
    std::thread::sleep(Duration::from_secs(2));
    let _replay = bench.replay("replay-2");
    let line = bench.finish(&mut actor);
    assert_eq!((line.steps, line.outbox_depth, line.acknowledged), (STEPS, 0, STEPS as u64));
    let session = client(&configs(), &bench.cmd.endpoint).unwrap();
    let stats = replay_stats(&session, "main").unwrap();
    let rebuilt = std::fs::read_to_string(bench.logs().join("replay-2.log")).unwrap();
    assert!(rebuilt.contains("replay memory rebuilt from the log"), "{rebuilt}");
    println!(
        "after the crash: {} steps stored, {} in memory, {} duplicates",
        stats.total_stored(),
        stats.in_memory,
        stats.robots[0].duplicates
    );
    let expected = STEPS as u64;
    assert_eq!((stats.total_stored(), stats.in_memory, stats.robots[0].next_expected), (expected, expected, expected));
}

#[test]
fn a_restarted_learner_resumes_with_its_version_counter_and_robots_follow() {
    let bench = Bench::new();
    let _router = bench.router("router");
    let _replay = bench.replay("replay");
    let mut actor = bench.actor("reception", 0, 20.0);
    let mut first = bench.learner("learner-1", 1, false);
    assert!(first.wait_timeout(Duration::from_secs(300)).unwrap().success(), "{}", first.log_tail(20));
    // Started again: it republishes version 1 at once, then trains version 2.
    let mut second = bench.learner("learner-2", 2, true);
    assert!(second.wait_timeout(Duration::from_secs(300)).unwrap().success(), "{}", second.log_tail(20));
    let log = std::fs::read_to_string(bench.logs().join("learner-2.log")).unwrap();
    assert!(log.contains("resumed from checkpoint") && log.contains("published the resumed weights"), "{log}");
    let out = std::fs::read_to_string(bench.logs().join("learner-2.out")).unwrap();
    assert!(out.contains("resumed after episode 1"), "{out}");
    assert!(bench.dir.path().join("learner/checkpoints/episode-0002/qnet.safetensors").exists());
    std::thread::sleep(Duration::from_secs(2));
    actor.terminate(Duration::from_secs(60));
    let line = actor_summary(&actor).unwrap();
    // The republished version 1 is not taken twice: versions only go up.
    assert_eq!((line.versions.clone(), line.final_version), (vec![1, 2], 2), "{line:?}");
}

#[test]
fn the_continuous_learner_keeps_within_its_samples_per_insert_and_publishes_every_k() {
    let bench = Bench::new();
    let _router = bench.router("router");
    let _replay = bench.replay("replay");
    let mut actor = bench.actor("cafeteria", 0, 20.0);
    // 4 phases of 60 transitions, at most 1 transition replayed per stored step,
    // weights every 2 phases.
    let mut learner = bench.learner_with("learner", 4, false, |a| {
        a.mode = "continuous".into();
        a.samples_per_insert = 1.0;
        a.publish_every = 2;
    });
    assert!(learner.wait_timeout(Duration::from_secs(300)).unwrap().success(), "{}", learner.log_tail(20));
    std::thread::sleep(Duration::from_secs(2));
    actor.terminate(Duration::from_secs(60));
    let line = actor_summary(&actor).unwrap();
    assert_eq!(line.versions, vec![2, 4], "{line:?}");
    // Each publication happened with at least as many steps stored as transitions replayed.
    let log = std::fs::read_to_string(bench.logs().join("learner.log")).unwrap();
    let published: Vec<(u64, u64)> = log
        .lines()
        .filter(|l| l.contains("published weights"))
        .map(|l| {
            let field = |name: &str| -> u64 {
                let at = l.find(&format!("{name}=")).unwrap() + name.len() + 1;
                l[at..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
            };
            (field("version"), field("fleet_steps"))
        })
        .collect();
    // Transitions replayed per phase, from the learner's history table.
    let out = std::fs::read_to_string(bench.logs().join("learner.out")).unwrap();
    let transitions: Vec<u64> = out
        .lines()
        .filter_map(|l| {
            let cols: Vec<&str> = l.split_whitespace().collect();
            (cols.len() == 8 && cols[0].parse::<u64>().is_ok()).then(|| cols[1].parse().unwrap())
        })
        .collect();
    println!("published (version, fleet steps): {published:?}; transitions per phase {transitions:?}");
    assert_eq!(published.iter().map(|p| p.0).collect::<Vec<_>>(), vec![2, 4]);
    assert_eq!(transitions.len(), 4);
    for (version, steps) in published {
        let replayed: u64 = transitions[..version as usize].iter().sum();
        assert!(replayed <= steps, "version {version}: {replayed} transitions replayed on {steps} steps");
    }
}

#[test]
fn a_site_router_bridged_to_the_central_router_carries_the_steps_up() {
    // broker-config/multi-site: the robots talk to their site's router, which
    // connects to the central router where the replay service is.
    let bins = Binaries::for_tests();
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    let multi = Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/multi-site");
    let (central, site) = (free_port(), free_port());
    let at = |p: u16| format!("tcp/127.0.0.1:{p}");
    let config = |f: &str| multi.join(f).display().to_string();
    let s = |v: &str| v.to_string();
    let _central = start(
        &bins,
        "hri-router",
        "central",
        &[s("--config"), config("central-router.json5"), s("--listen"), at(central)],
        &logs,
    )
    .unwrap();
    assert!(wait_for_port(&format!("127.0.0.1:{central}"), Duration::from_secs(20)));
    let site_args = [s("--config"), config("site-router.json5"), s("--listen"), at(site), s("--connect"), at(central)];
    let _site = start(&bins, "hri-router", "site", &site_args, &logs).unwrap();
    assert!(wait_for_port(&format!("127.0.0.1:{site}"), Duration::from_secs(20)));
    let central_cmd = Cmdlines {
        client_config: Some(multi.join("central-client.json5")),
        ..Cmdlines::new(multi.clone(), at(central))
    };
    let replay_args = central_cmd.replay(&dir.path().join("replay"), TEST_FRAME_SIZE);
    let _replay = start(&bins, "hri-replay", "replay", &replay_args, &logs).unwrap();
    let site_cmd =
        Cmdlines { client_config: Some(multi.join("site-actor.json5")), ..Cmdlines::new(multi.clone(), at(site)) };
    let spec = ActorSpec {
        site: "cafeteria".into(),
        robot: "r1".into(),
        env: ActorEnv::Sim { scene: "cafeteria".into() },
        frame_size: TEST_FRAME_SIZE,
        steps: 60,
        steps_per_second: 20.0,
        outbox: dir.path().join("outbox"),
        seed: 1,
    };
    let actor_args = site_cmd.actor(&spec);
    let mut actor = start(&bins, "hri-actor", "actor", &actor_args, &logs).unwrap();
    let status = actor.wait_timeout(Duration::from_secs(180)).unwrap();
    assert!(status.success(), "{}", actor.log_tail(20));
    let line = actor_summary(&actor).unwrap();
    assert_eq!((line.steps, line.acknowledged, line.outbox_depth), (60, 60, 0));
    let session = client(&configs(), &at(central)).unwrap();
    let stats = replay_stats(&session, "main").unwrap();
    assert_eq!(stats.total_stored(), 60);
}
