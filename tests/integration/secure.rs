//! The secure profile for real: a router process on
//! broker-config/secure with a test CA, certificates and passwords made by
//! its make-certs.sh, client sessions that log in as each role, and the
//! receiving side checked (Zenoh drops a denied put silently: the sender's
//! put returns Ok). Also the robots' own checks, which hold behind a router
//! without access control: signed weights and the replay's content chain.

use hri_actor::robot::protocol::{Command, CommandKind, FrameBundle, PROTOCOL_VERSION};
use hri_broker::session::{CREDENTIALS_ENV, SECRETS_ENV};
use hri_broker::{load_config_with, Endpoints};
use hri_common::fleet::keys::{sample_key, ALL_STATUS, ALL_STEPS, LEARNER_EPISODE, QNET, QNET_LATEST};
use hri_common::fleet::{RobotId, StepMessage, WeightsMessage, WeightsSigner};
use hri_launcher::processes::{free_port, wait_for_port, Binaries, Proc};
use hri_launcher::{
    actor_summary, make_secrets, replay_stats, run_fleet, ActorEnv, ActorSpec, Cmdlines, FleetOptions, SigningKeys,
};
use hri_learner::cli::TrainLiveArgs;
use hri_tests::{small_fleet, small_learner, TEST_FRAME_SIZE};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

fn secure_configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/secure")
}

fn local_configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/local")
}

fn robot(site: &str) -> RobotId {
    RobotId::new(site, "pepper-1").unwrap()
}

/// A secure router on a free port with fresh secrets for two robots.
struct SecureRouter {
    dir: tempfile::TempDir,
    endpoint: String,
    _router: Proc,
}

impl SecureRouter {
    fn start() -> SecureRouter {
        let dir = tempfile::tempdir().unwrap();
        let secrets = dir.path().join("secrets");
        make_secrets(&secure_configs(), &secrets, &[robot("cafeteria"), robot("reception")]).unwrap();
        let port = free_port();
        let mut cmd = Cmdlines::new(secure_configs(), format!("tls/127.0.0.1:{port}"));
        cmd.secrets = Some(secrets);
        let router =
            cmd.start(&Binaries::for_tests(), "hri-router", "router", &cmd.router(), None, &dir.path().join("logs"));
        let router = router.unwrap();
        assert!(wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)), "{}", router.log_tail(10));
        SecureRouter { endpoint: cmd.endpoint.clone(), dir, _router: router }
    }

    fn secrets(&self) -> PathBuf {
        self.dir.path().join("secrets")
    }

    /// A session with `config` (a file of the secure profile) logged in with `credentials`.
    fn session_with(&self, config: &str, credentials: Option<&Path>) -> zenoh::Result<zenoh::Session> {
        let endpoints = Endpoints { listen: vec![], connect: vec![self.endpoint.clone()] };
        let config = load_config_with(&secure_configs().join(config), &endpoints, Some(&self.secrets()), credentials)?;
        zenoh::open(config).wait()
    }

    /// A session logged in as `user` with its own credentials.
    fn login(&self, config: &str, user: &str) -> zenoh::Session {
        self.session_with(config, Some(&self.secrets().join("credentials").join(user))).unwrap()
    }
}

/// Counts what a subscriber on `key` receives.
fn counter(session: &zenoh::Session, key: &str) -> (Arc<AtomicUsize>, zenoh::pubsub::Subscriber<()>) {
    let n = Arc::new(AtomicUsize::new(0));
    let seen = n.clone();
    let sub = session
        .declare_subscriber(key)
        .callback(move |_| {
            seen.fetch_add(1, Ordering::SeqCst);
        })
        .wait()
        .unwrap();
    (n, sub)
}

fn put(session: &zenoh::Session, key: &str, times: usize) {
    for i in 0..times {
        // The call succeeds whether or not the router lets it through.
        session.put(key, vec![i as u8; 16]).wait().unwrap();
    }
}

#[test]
fn the_secure_router_refuses_strangers_and_confines_each_role() {
    let router = SecureRouter::start();

    // Logins: no credentials, a wrong password, plain TCP to the TLS port.
    let no_login = router.session_with("actor.json5", None);
    println!("no credentials: {:?}", no_login.as_ref().err());
    assert!(no_login.is_err(), "a client without credentials got a session");
    let wrong = router.dir.path().join("wrong");
    std::fs::write(&wrong, "actor-cafeteria-pepper-1:not-the-password\n").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&wrong, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    let wrong_password = router.session_with("actor.json5", Some(&wrong));
    println!("wrong password: {:?}", wrong_password.as_ref().err());
    assert!(wrong_password.is_err(), "a wrong password got a session");
    let tcp = format!("tcp/{}", router.endpoint.strip_prefix("tls/").unwrap());
    let plain = load_config_with(
        &local_configs().join("actor.json5"),
        &Endpoints { listen: vec![], connect: vec![tcp] },
        None,
        Some(&router.secrets().join("credentials/actor-cafeteria-pepper-1")),
    )
    .unwrap();
    let plain = zenoh::open(plain).wait();
    println!("plain TCP: {:?}", plain.as_ref().err());
    assert!(plain.is_err(), "plain TCP to the TLS port got a session");

    // The roles, each logged in with its own password.
    let replay = router.login("replay.json5", "replay");
    let learner = router.login("learner.json5", "learner");
    let cafeteria = router.login("actor.json5", "actor-cafeteria-pepper-1");
    // A second session of the same robot reads: a session's own puts reach
    // its own subscribers without the router.
    let cafeteria_reader = router.login("actor.json5", "actor-cafeteria-pepper-1");
    let reception = router.login("actor.json5", "actor-reception-pepper-1");
    let (replay_steps, _s1) = counter(&replay, ALL_STEPS);
    let (cafeteria_reads_reception, _s2) = counter(&cafeteria_reader, &robot("reception").step_key());
    let (reception_weights, _s3) = counter(&reception, QNET);
    std::thread::sleep(Duration::from_secs(1));

    // Each robot's own steps reach the replay service (the control) ...
    put(&reception, &robot("reception").step_key(), 5);
    put(&cafeteria, &robot("cafeteria").step_key(), 5);
    // ... one robot's steps put on the other's key do not ...
    put(&cafeteria, &robot("reception").step_key(), 7);
    // ... and only the learner's weights reach a robot.
    put(&cafeteria, QNET, 3);
    put(&learner, QNET, 2);
    std::thread::sleep(Duration::from_secs(2));
    let got = (
        replay_steps.load(Ordering::SeqCst),
        cafeteria_reads_reception.load(Ordering::SeqCst),
        reception_weights.load(Ordering::SeqCst),
    );
    println!("replay got {} steps, cafeteria read {} of reception's, reception got {} weights", got.0, got.1, got.2);
    assert_eq!(got.0, 10, "the replay service gets each robot's own steps, and none put on another robot's key");
    assert_eq!(got.1, 0, "an actor read another site's steps (5 were put there by its robot, 7 by the other)");
    assert_eq!(got.2, 2, "weights from an actor reached a robot, or the learner's did not");
}

/// The monitor reads what its page shows (here: a robot's status)
/// and cannot put a step, weights, an acknowledgement, a status or an
/// episode report: each is counted where it would arrive.
#[test]
fn the_monitor_role_reads_status_and_cannot_put_anything() {
    let router = SecureRouter::start();
    let monitor = router.login("monitor.json5", "monitor");
    let watcher = router.login("monitor.json5", "monitor");
    let replay = router.login("replay.json5", "replay");
    let cafeteria = router.login("actor.json5", "actor-cafeteria-pepper-1");
    let reception = router.login("actor.json5", "actor-reception-pepper-1");
    let learner = router.login("learner.json5", "learner");
    let (statuses, _s1) = counter(&watcher, ALL_STATUS);
    let (reports, _s2) = counter(&watcher, LEARNER_EPISODE);
    let (steps, _s3) = counter(&replay, ALL_STEPS);
    let (weights, _s4) = counter(&reception, QNET);
    let (acks, _s5) = counter(&cafeteria, &robot("cafeteria").ack_key());
    std::thread::sleep(Duration::from_secs(1));

    // The control: a robot's own status reaches the monitor.
    put(&cafeteria, &robot("cafeteria").status_key(), 3);
    // The monitor's puts, on every key the fleet reads.
    put(&monitor, &robot("reception").step_key(), 4);
    put(&monitor, QNET, 4);
    put(&monitor, &robot("cafeteria").ack_key(), 4);
    put(&monitor, &robot("reception").status_key(), 4);
    put(&monitor, LEARNER_EPISODE, 4);
    // The controls, after the monitor's puts: each key's own sender gets one
    // through, so a zero above is the router's refusal, not a subscription
    // that had not reached it yet.
    put(&reception, &robot("reception").step_key(), 1);
    put(&learner, QNET, 1);
    put(&replay, &robot("cafeteria").ack_key(), 1);
    put(&learner, LEARNER_EPISODE, 1);
    std::thread::sleep(Duration::from_secs(2));
    let got = [&statuses, &steps, &weights, &acks, &reports].map(|n| n.load(Ordering::SeqCst));
    println!("status {}, steps {}, weights {}, acks {}, reports {}", got[0], got[1], got[2], got[3], got[4]);
    assert_eq!(got[0], 3, "the monitor reads the robots' status, and only the robot's own got through");
    assert_eq!(&got[1..], &[1, 1, 1, 1], "the monitor's credentials put a step, weights, an ack or a report");
}

/// A session at `endpoint` with `config` (a file of the secure profile), logged in as `user`.
fn session_at(secrets: &Path, endpoint: &str, config: &str, user: &str) -> zenoh::Session {
    let endpoints = Endpoints { listen: vec![], connect: vec![endpoint.to_string()] };
    let credentials = secrets.join("credentials").join(user);
    let config =
        load_config_with(&secure_configs().join(config), &endpoints, Some(secrets), Some(&credentials)).unwrap();
    zenoh::open(config).wait().unwrap()
}

/// A site router on the secure profile: the cafeteria's
/// robot connects to its site's router (TLS, mutual TLS, its password, that
/// router's access control), which connects to the central router with
/// mutual TLS as `site-router-cafeteria`. Every step reaches the replay
/// service at the centre and is acknowledged back down; what the robot puts
/// on another site's key, and anything another site's robot sends through
/// the cafeteria's router, reaches no one.
#[test]
fn a_site_router_on_the_secure_profile_carries_its_own_site_only() {
    let central = SecureRouter::start();
    let secrets = central.secrets();
    let bins = Binaries::for_tests();
    let logs = central.dir.path().join("logs");
    let site_port = free_port();
    let mut site = Cmdlines::new(secure_configs(), format!("tls/127.0.0.1:{site_port}"));
    site.secrets = Some(secrets.clone());
    let args: Vec<String> = vec![
        "--config".into(),
        secure_configs().join("site-router.json5").display().to_string(),
        "--listen".into(),
        site.endpoint.clone(),
        "--connect".into(),
        central.endpoint.clone(),
    ];
    let site_router =
        site.start(&bins, "hri-router", "site-router", &args, Some("site-router-cafeteria"), &logs).unwrap();
    assert!(wait_for_port(&format!("127.0.0.1:{site_port}"), Duration::from_secs(20)), "{}", site_router.log_tail(10));
    let mut centre = Cmdlines::new(secure_configs(), central.endpoint.clone());
    centre.secrets = Some(secrets.clone());
    let replay_dir = central.dir.path().join("replay");
    let _replay = centre
        .start(&bins, "hri-replay", "replay", &centre.replay(&replay_dir, TEST_FRAME_SIZE), Some("replay"), &logs)
        .unwrap();
    let watcher = central.login("replay.json5", "replay");
    let (forged, _, _sub) = tagged_counter(&watcher, &robot("reception").step_key());
    std::thread::sleep(Duration::from_secs(2));

    let spec = ActorSpec {
        site: "cafeteria".into(),
        robot: "pepper-1".into(),
        env: ActorEnv::Sim { scene: "cafeteria".into() },
        frame_size: TEST_FRAME_SIZE,
        steps: 60,
        steps_per_second: 20.0,
        outbox: central.dir.path().join("outbox"),
        seed: 1,
    };
    let mut actor =
        site.start(&bins, "hri-actor", "actor", &site.actor(&spec), Some("actor-cafeteria-pepper-1"), &logs).unwrap();
    // The cafeteria's robot puts on the reception's key; the reception's robot,
    // logged in at the cafeteria's router, puts on its own.
    let cafeteria = session_at(&secrets, &site.endpoint, "actor.json5", "actor-cafeteria-pepper-1");
    let reception = session_at(&secrets, &site.endpoint, "actor.json5", "actor-reception-pepper-1");
    for s in [&cafeteria, &reception] {
        for _ in 0..5 {
            s.put(robot("reception").step_key(), vec![FORGED; 16]).wait().unwrap();
        }
    }
    let status = actor.wait_timeout(Duration::from_secs(180)).unwrap();
    assert!(status.success(), "{}", actor.log_tail(20));
    let summary = actor_summary(&actor).unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let monitor = central.login("monitor.json5", "monitor");
    let stats = replay_stats(&monitor, "main").expect("the replay service answers");
    let stored: u64 = stats.robots.iter().filter(|r| r.robot == robot("cafeteria")).map(|r| r.stored).sum();
    println!(
        "through the site router: {} steps taken, {} acknowledged, {stored} stored at the centre; forged on another site's key: {} arrived",
        summary.steps,
        summary.acknowledged,
        forged.load(Ordering::SeqCst)
    );
    assert_eq!((stored, summary.acknowledged, summary.outbox_depth), (60, 60, 0));
    assert_eq!(
        summary.digest.as_deref(),
        stats.robots.iter().find(|r| r.robot == robot("cafeteria")).map(|r| r.digest.as_str())
    );
    assert_eq!(forged.load(Ordering::SeqCst), 0, "another site's key was reached through the cafeteria's router");

    // A cafeteria router gone wrong (its access control off) still cannot
    // speak for another site: the central router lets site-router-cafeteria
    // put the cafeteria's steps only.
    let open_config = central.dir.path().join("site-router-open.json5");
    let text = std::fs::read_to_string(secure_configs().join("site-router.json5")).unwrap();
    std::fs::write(&open_config, text.replacen("enabled: true", "enabled: false", 1)).unwrap();
    let open_port = free_port();
    let open_endpoint = format!("tls/127.0.0.1:{open_port}");
    let mut args = args.clone();
    args[1] = open_config.display().to_string();
    args[3] = open_endpoint.clone();
    let open_router =
        site.start(&bins, "hri-router", "site-router-open", &args, Some("site-router-cafeteria"), &logs).unwrap();
    assert!(wait_for_port(&format!("127.0.0.1:{open_port}"), Duration::from_secs(20)), "{}", open_router.log_tail(10));
    let (own, _, _sub2) = tagged_counter(&watcher, &robot("cafeteria").step_key());
    let behind_open = session_at(&secrets, &open_endpoint, "actor.json5", "actor-cafeteria-pepper-1");
    std::thread::sleep(Duration::from_secs(2));
    for _ in 0..5 {
        behind_open.put(robot("reception").step_key(), vec![FORGED; 16]).wait().unwrap();
        behind_open.put(robot("cafeteria").step_key(), vec![FORGED; 16]).wait().unwrap();
    }
    std::thread::sleep(Duration::from_secs(2));
    println!(
        "behind a site router without access control: {} of 5 on its own site's key arrived, {} of 5 on another site's",
        own.load(Ordering::SeqCst),
        forged.load(Ordering::SeqCst)
    );
    assert_eq!(own.load(Ordering::SeqCst), 5, "the control: the open site router forwards its site's steps");
    assert_eq!(
        forged.load(Ordering::SeqCst),
        0,
        "the central router took another site's steps from the cafeteria's router"
    );
}

/// The tag byte the Python attacker puts in every message it sends
/// (tests/python/attack_secure_router.py, FORGED).
const FORGED: u8 = 0xBB;

/// Counts what a subscriber on `key` receives that carries the attacker's tag, and all of it.
fn tagged_counter(
    session: &zenoh::Session,
    key: &str,
) -> (Arc<AtomicUsize>, Arc<AtomicUsize>, zenoh::pubsub::Subscriber<()>) {
    let (forged, all) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let (f, a) = (forged.clone(), all.clone());
    let sub = session
        .declare_subscriber(key)
        .callback(move |sample| {
            a.fetch_add(1, Ordering::SeqCst);
            if sample.payload().to_bytes().first() == Some(&FORGED) {
                f.fetch_add(1, Ordering::SeqCst);
            }
        })
        .wait()
        .unwrap();
    (forged, all, sub)
}

/// A child process killed when the test ends, panicking or not.
struct KillOnDrop(std::process::Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// How many replies a query on `key` gets in `timeout`.
fn replies(session: &zenoh::Session, key: &str, timeout: Duration) -> usize {
    let got = session.get(key).timeout(timeout).wait().unwrap();
    std::iter::from_fn(|| got.recv().ok()).filter(|r| r.result().is_ok()).count()
}

/// A queryable on `key` answering every query, counting them.
fn answering(session: &zenoh::Session, key: &str) -> (Arc<AtomicUsize>, zenoh::query::Queryable<()>) {
    let n = Arc::new(AtomicUsize::new(0));
    let seen = n.clone();
    let reply_key = key.to_string();
    let q = session
        .declare_queryable(key)
        .callback(move |q| {
            seen.fetch_add(1, Ordering::SeqCst);
            let _ = q.reply(reply_key.as_str(), b"HRIF".to_vec()).wait();
        })
        .wait()
        .unwrap();
    (n, q)
}

/// The robot protocol on the secure profile: a robot's driver logs in as its own
/// user (`robot-SITE-ROBOT`, docs/robot-protocol.md, "Security"); its actor
/// reaches it on the robot's own `io/act`, another robot can neither ask it
/// nor answer in its place, and the driver can do nothing else.
#[test]
fn a_robots_driver_answers_its_own_actor_only_on_the_secure_profile() {
    let router = SecureRouter::start();
    let (cafeteria, reception) = (robot("cafeteria"), robot("reception"));
    let driver = router.login("actor.json5", "robot-cafeteria-pepper-1");
    let actor = router.login("actor.json5", "actor-cafeteria-pepper-1");
    let replay = router.login("replay.json5", "replay");
    let other = router.login("actor.json5", "actor-reception-pepper-1");
    // Another robot's impostor driver on the cafeteria's key, in a session
    // of its own (a session answers its own queries without the router).
    let impostor = router.login("actor.json5", "actor-reception-pepper-1");
    let (asked, _q) = answering(&driver, &cafeteria.io_act_key());
    let (impostor_asked, _q2) = answering(&impostor, &cafeteria.io_act_key());
    std::thread::sleep(Duration::from_millis(500));
    let t = Duration::from_secs(2);
    let own = replies(&actor, &cafeteria.io_act_key(), t);
    let from_other = replies(&other, &cafeteria.io_act_key(), t);
    let reception_key = replies(&actor, &reception.io_act_key(), t);
    println!(
        "the actor got {own} reply on its robot's key; the other robot got {from_other}; the impostor was asked {} times, the driver {}",
        impostor_asked.load(Ordering::SeqCst),
        asked.load(Ordering::SeqCst)
    );
    assert_eq!(own, 1);
    assert_eq!(asked.load(Ordering::SeqCst), 1, "only the actor's query reached the driver");
    assert_eq!((from_other, reception_key), (0, 0));
    assert_eq!(impostor_asked.load(Ordering::SeqCst), 0);
    // The driver's user may answer and nothing else: not put its robot's
    // steps, not read the weights (the actor's puts and reads show both arrive).
    let learner = router.login("learner.json5", "learner");
    let (steps, _s) = counter(&replay, &cafeteria.step_key());
    let (weights_at_driver, _w1) = counter(&driver, QNET);
    let (weights_at_actor, _w2) = counter(&actor, QNET);
    std::thread::sleep(Duration::from_millis(500));
    put(&driver, &cafeteria.step_key(), 5);
    put(&actor, &cafeteria.step_key(), 3);
    put(&learner, QNET, 4);
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(steps.load(Ordering::SeqCst), 3, "only the actor's steps");
    assert_eq!((weights_at_actor.load(Ordering::SeqCst), weights_at_driver.load(Ordering::SeqCst)), (4, 0));
}

/// The Python driver (robot/python) on the secure profile: it logs in as
/// its robot's driver over TLS with the actor's config file and its own credentials, as
/// docs/guide.md's "Connect a Pepper" says, and answers a real command with a
/// frame bundle that passes the actor's checks; the other robot's query
/// gets nothing.
#[test]
fn the_python_driver_logs_in_as_its_robot_and_answers_on_the_secure_profile() {
    let python = hri_tests::needs::robot_python();
    let router = SecureRouter::start();
    let user = "robot-cafeteria-pepper-1";
    let out = router.dir.path().join("driver.out");
    let child = std::process::Command::new(&python)
        .args(["-m", "hri_robot.cli", "fake", "--scikit-image", "--site", "cafeteria", "--robot", "pepper-1"])
        .args(["--zenoh", &secure_configs().join("actor.json5").display().to_string()])
        .args(["--connect", &router.endpoint])
        .env(SECRETS_ENV, router.secrets())
        .env(CREDENTIALS_ENV, router.secrets().join("credentials").join(user))
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(out.with_extension("log")).unwrap())
        .spawn()
        .unwrap();
    let mut driver = KillOnDrop(child);
    let up = std::time::Instant::now();
    while !std::fs::read_to_string(&out).unwrap_or_default().contains("HRI-ROBOT-UP") {
        let log = || std::fs::read_to_string(out.with_extension("log")).unwrap_or_default();
        assert!(driver.0.try_wait().unwrap().is_none(), "the driver exited: {}", log());
        assert!(up.elapsed() < Duration::from_secs(60), "the driver did not come up: {}", log());
        std::thread::sleep(Duration::from_millis(100));
    }
    let cafeteria = robot("cafeteria");
    let command = Command {
        v: PROTOCOL_VERSION,
        run_id: 1,
        step_id: 7,
        attempt: 1,
        command: CommandKind::Observe,
        action: None,
        frames: 8,
        episode: 0,
        index: 0,
        policy_version: 0,
        greedy: false,
        retry: None,
    };
    let ask = |session: &zenoh::Session| {
        let got = session
            .get(cafeteria.io_act_key())
            .payload(command.to_json())
            .timeout(Duration::from_secs(10))
            .wait()
            .unwrap();
        std::iter::from_fn(|| got.recv().ok())
            .filter_map(|r| r.result().ok().map(|s| s.payload().to_bytes().to_vec()))
            .collect::<Vec<_>>()
    };
    let other = ask(&router.login("actor.json5", "actor-reception-pepper-1"));
    let own = ask(&router.login("actor.json5", "actor-cafeteria-pepper-1"));
    assert_eq!(other.len(), 0, "another robot reached the driver");
    assert_eq!(own.len(), 1);
    let bundle = FrameBundle::parse(&own[0], &command).expect("a bundle the actor takes");
    println!("the driver answered over TLS: gray {:?}, depth {:?}", bundle.header.gray, bundle.header.depth);
    assert_eq!((bundle.header.gray.width, bundle.header.gray.height), (320, 240));
}

/// The Python foreign client: eclipse-zenoh from PyPI, not our
/// code, attacks the secure router (tests/python/attack_secure_router.py);
/// every attack is checked where it would arrive.
#[test]
fn a_foreign_python_client_fails_every_attack_on_the_secure_router() {
    let python = hri_tests::needs::zenoh_python();
    let router = SecureRouter::start();
    let replay = router.login("replay.json5", "replay");
    let learner = router.login("learner.json5", "learner");
    let monitor = router.login("monitor.json5", "monitor");
    let reception = router.login("actor.json5", "actor-reception-pepper-1");
    let (own_steps, _, _s1) = tagged_counter(&replay, &robot("cafeteria").step_key());
    let (other_steps, _, _s2) = tagged_counter(&replay, &robot("reception").step_key());
    let (other_acks, _, _s3) = tagged_counter(&reception, &robot("reception").ack_key());
    let (weights, _, _s4) = tagged_counter(&reception, QNET);
    let (reports, _, _s5) = tagged_counter(&monitor, LEARNER_EPISODE);
    // The replay service's and the learner's queryables, counting what reaches them.
    let sample_queries = Arc::new(AtomicUsize::new(0));
    let n = sample_queries.clone();
    let _q1 = replay
        .declare_queryable(sample_key("main"))
        .callback(move |q| {
            n.fetch_add(1, Ordering::SeqCst);
            let _ = q.reply(q.key_expr().clone(), vec![0xAA; 16]).wait();
        })
        .wait()
        .unwrap();
    let _q2 = learner
        .declare_queryable(QNET_LATEST)
        .callback(|q| {
            let _ = q.reply(QNET_LATEST, vec![0xAA; 16]).wait();
        })
        .wait()
        .unwrap();
    // The fleet's own traffic while the attacker listens: reception's steps
    // (it must not read them) and cafeteria's acks (it may: the control).
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let traffic = {
        let (stop, reception, replay) = (stop.clone(), reception.clone(), replay.clone());
        std::thread::spawn(move || {
            while !stop.load(Ordering::SeqCst) {
                reception.put(robot("reception").step_key(), vec![0xAA; 16]).wait().unwrap();
                replay.put(robot("cafeteria").ack_key(), vec![0xAA; 16]).wait().unwrap();
                std::thread::sleep(Duration::from_millis(100));
            }
        })
    };

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/attack_secure_router.py");
    let stdout = router.dir.path().join("python.out");
    let mut args: Vec<String> = vec![script.display().to_string()];
    for (flag, value) in [
        ("--configs", secure_configs().display().to_string()),
        ("--secrets", router.secrets().display().to_string()),
        ("--endpoint", router.endpoint.clone()),
        ("--user", "actor-cafeteria-pepper-1".to_string()),
        ("--credentials", router.secrets().join("credentials/actor-cafeteria-pepper-1").display().to_string()),
        ("--own-ack-key", robot("cafeteria").ack_key()),
        ("--own-step-key", robot("cafeteria").step_key()),
        ("--other-step-key", robot("reception").step_key()),
        ("--other-ack-key", robot("reception").ack_key()),
        ("--qnet-key", QNET.to_string()),
        ("--qnet-latest-key", QNET_LATEST.to_string()),
        ("--episode-key", LEARNER_EPISODE.to_string()),
        ("--sample-key", sample_key("main")),
    ] {
        args.extend([flag.to_string(), value]);
    }
    let child = std::process::Command::new(&python)
        .args(&args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(router.dir.path().join("python.log")).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    let mut attacker = KillOnDrop(child);
    let attacker = &mut attacker.0;
    // While its queryable is declared, a robot asks for the latest weights.
    let up = std::time::Instant::now();
    while !std::fs::read_to_string(&stdout).unwrap_or_default().contains("HRI-PYTHON-QUERYABLE-UP") {
        assert!(up.elapsed() < Duration::from_secs(90), "the attacker never got that far");
        assert!(attacker.try_wait().unwrap().is_none(), "the attacker exited early");
        std::thread::sleep(Duration::from_millis(100));
    }
    // Every reply, not one per key: a forged answer must not hide behind the learner's.
    let replies = reception
        .get(QNET_LATEST)
        .consolidation(zenoh::query::ConsolidationMode::None)
        .timeout(Duration::from_secs(3))
        .wait()
        .unwrap();
    let mut latest = Vec::new();
    while let Ok(r) = replies.recv() {
        if let Ok(sample) = r.result() {
            latest.push(sample.payload().to_bytes().first().copied());
        }
    }
    // Now it may undeclare its queryable and report.
    {
        use std::io::Write;
        let mut stdin = attacker.stdin.take().unwrap();
        stdin.write_all(b"done\n").unwrap();
    }
    let status = attacker.wait().unwrap();
    stop.store(true, Ordering::SeqCst);
    traffic.join().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let text = std::fs::read_to_string(&stdout).unwrap();
    let log = std::fs::read_to_string(router.dir.path().join("python.log")).unwrap_or_default();
    assert!(status.success(), "the attacker failed to run: {text}\n{log}");
    let line = text.lines().find_map(|l| l.strip_prefix("HRI-PYTHON-ATTACK ")).expect("the attacker's report");
    let report: serde_json::Value = serde_json::from_str(line).unwrap();
    println!("the Python attacker reports: {report}");
    let got = |c: &Arc<AtomicUsize>| c.load(Ordering::SeqCst);
    println!(
        "arrived: own steps {} (allowed), forged on another robot's step key {}, on its ack key {}, weights {}, episode reports {}; sample queries {}; latest-weights replies {:?}",
        got(&own_steps), got(&other_steps), got(&other_acks), got(&weights), got(&reports), got(&sample_queries), latest
    );
    for login in ["no_credentials", "wrong_password", "plain_tcp"] {
        assert!(report[login].as_str().unwrap().starts_with("refused"), "{login}: {}", report[login]);
    }
    assert_eq!(report["own_login"], "opened", "the control: a robot's own credentials open a session");
    assert!(report["read_own_acks"].as_u64().unwrap() > 0, "the control: it reads its own acks");
    assert_eq!(report["read_other_steps"], 0, "it read another site's steps");
    assert_eq!(got(&own_steps), 5, "the control: its puts on its own step key arrive");
    assert_eq!((got(&other_steps), got(&other_acks), got(&weights), got(&reports)), (0, 0, 0, 0));
    assert_eq!((report["sample_replies"].as_u64(), got(&sample_queries)), (Some(0), 0), "it got a minibuffer");
    assert_eq!(latest, vec![Some(0xAA)], "a robot asking for the latest weights got an answer from the attacker");
    assert_eq!(report["latest_queries_reached_it"], 0);
}

#[test]
fn the_fleet_runs_end_to_end_on_the_secure_profile() {
    let dir = tempfile::tempdir().unwrap();
    let options = small_fleet(dir.path(), secure_configs(), &["cafeteria", "reception"], true);
    let report = run_fleet(&Binaries::for_tests(), &options).unwrap();
    println!("{}", report.render());
    assert_eq!(report.actors.len(), 2);
    assert!(report.newest_version() >= 2, "{:?}", report.episodes);
    for a in &report.actors {
        assert_eq!(a.final_version, report.newest_version(), "{}/{}", a.site, a.robot);
        assert!(a.steps > 50);
    }
    assert!(report.every_step_stored_once());
    assert_eq!(report.replay.refused, 0);
}

/// The main job's settings: several minibuffers per learning phase. Before
/// vendor/zenoh-link-tls (eclipse-zenoh/zenoh#2557), over TLS the learner's
/// sample queries got no reply in every such run, and once the router died
/// on a 140 TB allocation; with 1 minibuffer per phase 3 of 7 runs failed.
#[test]
fn the_main_jobs_settings_complete_on_the_secure_profile() {
    let dir = tempfile::tempdir().unwrap();
    let options = FleetOptions {
        episodes: 3,
        replays: 3,
        // The main job's monitor too, logged in as its role.
        monitor: Some("127.0.0.1:0".parse().unwrap()),
        ..small_fleet(dir.path(), secure_configs(), &["cafeteria", "reception"], true)
    };
    let report = run_fleet(&Binaries::for_tests(), &options).unwrap();
    println!("{}", report.render());
    assert!(report.every_step_stored_once());
    assert!(report.monitor_url.is_some());
    // Every episode published, and every robot acted on the newest weights at the end.
    assert_eq!(report.newest_version(), 3, "{:?}", report.episodes);
    for a in &report.actors {
        assert_eq!(a.final_version, 3, "{}/{} did not end on the newest weights", a.site, a.robot);
    }
}

/// A local-profile router (no access control at all: the misconfigured
/// router the robots' own checks are for), a replay service and a learner
/// that signs its weights.
struct OpenFleet {
    bins: Binaries,
    dir: tempfile::TempDir,
    cmd: Cmdlines,
    _router: Proc,
    _replay: Proc,
}

impl OpenFleet {
    fn start() -> OpenFleet {
        let bins = Binaries::for_tests();
        let dir = tempfile::tempdir().unwrap();
        let port = free_port();
        let mut cmd = Cmdlines::new(local_configs(), format!("tcp/127.0.0.1:{port}"));
        cmd.signing = Some(SigningKeys::generate(&dir.path().join("keys")).unwrap());
        let logs = dir.path().join("logs");
        let router = cmd.start(&bins, "hri-router", "router", &cmd.router(), None, &logs).unwrap();
        assert!(wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)));
        let replay = cmd.start(
            &bins,
            "hri-replay",
            "replay",
            &cmd.replay(&dir.path().join("replay"), TEST_FRAME_SIZE),
            None,
            &logs,
        );
        OpenFleet { bins, cmd, _router: router, _replay: replay.unwrap(), dir }
    }

    fn actor(&self, site: &str, steps: usize) -> Proc {
        let spec = ActorSpec {
            site: site.into(),
            robot: "pepper-1".into(),
            env: ActorEnv::Sim { scene: site.into() },
            frame_size: TEST_FRAME_SIZE,
            steps,
            steps_per_second: 20.0,
            outbox: self.dir.path().join(format!("outbox-{site}")),
            seed: 1,
        };
        let name = format!("actor-{site}");
        self.cmd
            .start(&self.bins, "hri-actor", &name, &self.cmd.actor(&spec), None, &self.dir.path().join("logs"))
            .unwrap()
    }

    fn session(&self) -> zenoh::Session {
        hri_launcher::client(&local_configs(), &self.cmd.endpoint).unwrap()
    }
}

#[test]
fn forged_weights_reach_no_robot_even_behind_a_router_without_access_control() {
    let fleet = OpenFleet::start();
    let mut actors: Vec<Proc> = ["cafeteria", "reception"].iter().map(|s| fleet.actor(s, 0)).collect();
    let spec = small_learner(fleet.dir.path().join("learner"), 1);
    let logs = fleet.dir.path().join("logs");
    // The learner's own signed weights, as they travel: kept for the third forgery.
    let session = fleet.session();
    let signed: Arc<std::sync::Mutex<Option<(Vec<u8>, Vec<u8>)>>> = Arc::default();
    let keep = signed.clone();
    let weights_heard = session
        .declare_subscriber(QNET)
        .callback(move |sample| {
            if let Some(signature) = sample.attachment() {
                *keep.lock().unwrap() = Some((sample.payload().to_bytes().to_vec(), signature.to_bytes().to_vec()));
            }
        })
        .wait()
        .unwrap();
    let mut learner = fleet.cmd.start(&fleet.bins, "hri-learner", "learner-1", &fleet.cmd.learner(&spec), None, &logs);
    let first = learner.as_mut().unwrap().wait_timeout(Duration::from_secs(300)).unwrap();
    assert!(first.success(), "{}", learner.unwrap().log_tail(20));
    std::thread::sleep(Duration::from_secs(2));

    // Three forgeries: version 2^40 of real weights, unsigned; the same
    // signed by a key that is not the learner's; the learner's own signed
    // message with its version rewritten, under the learner's signature.
    // Taken before the forgeries: this session hears its own puts too.
    let (payload, signature) = signed.lock().unwrap().clone().expect("the learner published signed weights");
    drop(weights_heard);
    let real = fleet.dir.path().join("learner/checkpoints/episode-0001/qnet.safetensors");
    let forged = WeightsMessage {
        net: "qnet".into(),
        version: 1 << 40,
        frame_size: TEST_FRAME_SIZE as u32,
        fleet_steps: 0,
        safetensors: std::fs::read(&real).unwrap(),
    }
    .to_bytes();
    session.put(QNET, forged.clone()).wait().unwrap();
    let stranger = WeightsSigner::from_seed(&[9; 32]).unwrap();
    session.put(QNET, forged.clone()).attachment(stranger.sign(&forged)).wait().unwrap();
    let mut rewritten = WeightsMessage::from_bytes(&payload).unwrap();
    assert_eq!(rewritten.version, 1, "the learner's first weights");
    rewritten.version = 1 << 40;
    session.put(QNET, rewritten.to_bytes()).attachment(signature).wait().unwrap();
    std::thread::sleep(Duration::from_secs(2));

    // The learner goes on: version 2 must reach every robot.
    let mut spec = TrainLiveArgs { episodes: 2, ..spec };
    spec.settings.resume = true;
    let mut second =
        fleet.cmd.start(&fleet.bins, "hri-learner", "learner-2", &fleet.cmd.learner(&spec), None, &logs).unwrap();
    assert!(second.wait_timeout(Duration::from_secs(300)).unwrap().success(), "{}", second.log_tail(20));
    std::thread::sleep(Duration::from_secs(2));
    for a in &mut actors {
        a.terminate(Duration::from_secs(60));
        let line = actor_summary(a).unwrap();
        let log = std::fs::read_to_string(&a.stderr).unwrap();
        let refused = log.matches("weights refused").count();
        println!("{}: versions {:?}, {} weights messages refused", line.site, line.versions, refused);
        assert_eq!(line.final_version, 2, "{line:?}");
        assert!(line.versions.iter().all(|v| *v <= 2), "a forged version was taken: {line:?}");
        assert_eq!(refused, 3, "each forgery refused once, nothing else: {log}");
        for reason in ["without a signature", "signed by key", "does not verify"] {
            assert!(log.contains(reason), "no refusal for {reason:?}: {log}");
        }
    }
}

#[test]
fn a_forged_step_under_a_robots_next_seqs_is_caught_by_the_content_check() {
    let fleet = OpenFleet::start();
    let session = fleet.session();
    // The forger listens to a robot's steps and, from its first one, puts
    // forged next steps (events rewritten) under that robot's next sequence
    // numbers before the robot sends them, and a few far ahead.
    let victim = robot("cafeteria");
    let forger = session.clone();
    let key = victim.step_key();
    let forged = Arc::new(AtomicUsize::new(0));
    let count = forged.clone();
    let tapped = key.clone();
    let _tap = session
        .declare_subscriber(&tapped)
        .callback(move |sample| {
            if count.load(Ordering::SeqCst) > 0 {
                return;
            }
            if let Ok(m) = StepMessage::from_bytes(&sample.payload().to_bytes()) {
                count.store(1, Ordering::SeqCst);
                // Off the callback, and blocking rather than dropping when the
                // queue is full: every forged put must reach the router for the
                // counts below (a burst of 29 default puts lost one, once).
                let (forger, key) = (forger.clone(), key.clone());
                std::thread::spawn(move || {
                    let put = |bytes: Vec<u8>| {
                        forger.put(&key, bytes).congestion_control(CongestionControl::Block).wait().unwrap()
                    };
                    for k in (1..=20u64).chain(1000..1004) {
                        let mut copy = m.clone();
                        copy.seq = m.seq + k;
                        copy.step = m.step + k as u32;
                        copy.events = [true, true, true];
                        put(copy.to_bytes());
                    }
                    // And copies of the step itself under the next seqs.
                    for k in 21..=25u64 {
                        let mut copy = m.clone();
                        copy.seq = m.seq + k;
                        put(copy.to_bytes());
                    }
                });
            }
        })
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let mut actor = fleet.actor("cafeteria", 120);
    let status = actor.wait_timeout(Duration::from_secs(180)).unwrap();
    assert!(status.success(), "{}", actor.log_tail(20));
    let line = actor_summary(&actor).unwrap();
    let stats = replay_stats(&session, "main").unwrap();
    let counts = stats.robots.iter().find(|r| r.robot == victim).unwrap();
    println!(
        "robot sent {} steps; replay: next expected {}, {} stored, {} duplicates, {} beyond the window; digests {} / {}",
        line.next_seq,
        counts.next_expected,
        counts.stored,
        counts.duplicates,
        stats.beyond_window,
        line.digest.as_deref().unwrap_or("-"),
        counts.digest
    );
    assert_eq!(forged.load(Ordering::SeqCst), 1, "the forger never saw a step");
    assert_eq!(stats.beyond_window, 4, "forged seqs beyond the uplink window were not refused");
    assert_eq!(stats.refused, 4 + 5, "copies of a stored step under new seqs were not refused");
    assert_eq!(counts.next_expected, line.next_seq, "the counts look complete");
    assert_ne!(line.digest.as_deref(), Some(counts.digest.as_str()), "the content check missed the forged steps");
}
