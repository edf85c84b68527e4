//! The fleet over Zenoh, for real: a router, the replay service, the learner
//! and the actors as separate processes on 127.0.0.1 (DESIGN 3-7), started
//! from the workspace's binaries (`cargo build --workspace --bins`; `cargo
//! test --workspace` builds them).

use hri_broker::fleet::{actor_summary, client, replay_stats, run_fleet, ActorEnv, ActorSpec, Cmdlines, FleetOptions};
use hri_broker::processes::{free_port, start, wait_for_port, Binaries, Proc};
use hri_common::fleet::ActorSummary;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/local")
}

#[test]
fn the_fleet_trains_shares_weights_and_stores_every_step_once() {
    let dir = tempfile::tempdir().unwrap();
    let options = FleetOptions {
        out: dir.path().to_path_buf(),
        configs: configs(),
        port: free_port(),
        frame_size: 100,
        episodes: 2,
        episode_steps: 100,
        minibuffer: 100,
        replays: 1,
        learner_config: None,
        steps_per_second: 20.0,
        sites: [("cafeteria", "cafeteria"), ("reception", "reception"), ("common-room", "common-room")]
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
        replay_fed_steps: 60,
        linger: Duration::from_secs(3),
        timeout: Duration::from_secs(600),
    };
    let report = run_fleet(&Binaries::for_tests(), &options).unwrap();
    println!("{}", report.render());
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
    assert_eq!(report.replay.refused, 0);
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
        let cmd = Cmdlines { configs: configs(), endpoint: format!("tcp/127.0.0.1:{port}") };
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
        start(&self.bins, "hri-replay", name, &self.cmd.replay(&self.dir.path().join("replay")), &self.logs()).unwrap()
    }

    /// A simulated robot at `site` taking `steps` steps at `rate`.
    fn actor(&self, site: &str, steps: usize, rate: f64) -> Proc {
        let spec = ActorSpec {
            site: site.into(),
            robot: "r1".into(),
            env: ActorEnv::Sim { scene: site.into() },
            frame_size: 100,
            steps,
            steps_per_second: rate,
            outbox: self.dir.path().join(format!("outbox-{site}")),
            seed: 1,
        };
        start(&self.bins, "hri-actor", &format!("actor-{site}"), &self.cmd.actor(&spec), &self.logs()).unwrap()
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

    for a in &mut actors {
        let line = bench.finish(a);
        println!(
            "{}/{}: {} steps at {:.1} steps/s, outbox {}, {} resends",
            line.site, line.robot, line.steps, line.steps_per_second, line.outbox_depth, line.resends
        );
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
    }
    assert_eq!(stats.in_memory, 2 * STEPS as u64);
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
