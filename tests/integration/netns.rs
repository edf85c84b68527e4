//! Faults with real networks: a robot in a network
//! namespace of its own, joined to the router's host by a veth pair, as a
//! site is joined to the centre by its link. The link goes down for 60 s,
//! then carries 5% random packet loss (nftables in the namespace; `netem` is
//! not available on this project's machines, `docs/design.md` §11.4). The robot must keep its step
//! rate throughout, and after recovery the replay service must hold every
//! step it took, once, content compared.
//!
//! Namespaces need root (CI runs as root). Where the machine forbids them
//! (no root, or a kernel or sandbox that refuses them) the test skips,
//! saying why, and the test command's summary counts it: that is the one skip
//! the suite allows. A missing `ip` or `nft` is something to install, and
//! fails (`scripts/test-all.sh` installs both where it runs as root).

use hri_common::fleet::{RobotCounts, UPLINK_WINDOW};
use hri_launcher::processes::{free_port, start, start_wrapped, wait_for_port, Binaries};
use hri_launcher::{actor_summary, client, replay_stats, ActorEnv, ActorSpec, Cmdlines};
use hri_tests::TEST_FRAME_SIZE;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const OUTAGE: Duration = Duration::from_secs(60);
const LOSS_PERCENT: u32 = 5;
const LOSS_FOR: Duration = Duration::from_secs(20);
const RATE: f64 = 20.0;

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/local")
}

/// Runs a command; its stderr when it fails.
fn sh(args: &[&str]) -> Result<(), String> {
    let out = Command::new(args[0]).args(&args[1..]).output().map_err(|e| format!("{}: {e}", args.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!("{}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim()))
    }
}

/// Whether a failure to make the network says this machine does not allow
/// it (no CAP_NET_ADMIN, a sandbox without namespaces), rather than that it
/// went wrong (root and `ip` are checked before).
fn not_allowed(reason: &str) -> bool {
    ["Operation not permitted", "Permission denied"].iter().any(|m| reason.contains(m))
}

/// Whether this process runs as root (uid 0), read from /proc.
fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status").ok().is_some_and(|s| {
        s.lines().find_map(|l| l.strip_prefix("Uid:")).and_then(|u| u.split_whitespace().next()) == Some("0")
    })
}

/// A site's network: a namespace and a veth pair to the host, removed on drop.
struct SiteNetwork {
    ns: String,
    host_if: String,
    site_if: String,
    host_ip: String,
}

impl SiteNetwork {
    fn create() -> Result<SiteNetwork, String> {
        let id = std::process::id() % 100_000;
        let net = SiteNetwork {
            ns: format!("hri-site-{id}"),
            host_if: format!("hrih{id}"),
            site_if: format!("hris{id}"),
            host_ip: format!("10.213.{}.1", id % 250),
        };
        // A namespace of this name left by a killed run goes first.
        let _ = sh(&["ip", "netns", "del", &net.ns]);
        sh(&["ip", "netns", "add", &net.ns])?;
        // From here on, dropping `net` removes what was made.
        let site_ip = format!("{}2/30", &net.host_ip[..net.host_ip.len() - 1]);
        sh(&["ip", "link", "add", &net.host_if, "type", "veth", "peer", "name", &net.site_if, "netns", &net.ns])?;
        sh(&["ip", "addr", "add", &format!("{}/30", net.host_ip), "dev", &net.host_if])?;
        sh(&["ip", "link", "set", &net.host_if, "up"])?;
        net.exec(&["ip", "addr", "add", &site_ip, "dev", &net.site_if])?;
        net.exec(&["ip", "link", "set", &net.site_if, "up"])?;
        net.exec(&["ip", "link", "set", "lo", "up"])?;
        Ok(net)
    }

    fn exec(&self, args: &[&str]) -> Result<(), String> {
        let mut all = vec!["ip", "netns", "exec", &self.ns];
        all.extend_from_slice(args);
        sh(&all)
    }

    fn wrapper(&self) -> Vec<String> {
        ["ip", "netns", "exec", &self.ns].iter().map(|s| s.to_string()).collect()
    }

    /// The site's side of the link, down or up (the host's side stays up).
    fn link(&self, up: bool) {
        self.exec(&["ip", "link", "set", &self.site_if, if up { "up" } else { "down" }]).unwrap();
    }

    /// Drops `percent` of the site's TCP packets, both ways, at random.
    fn loss(&self, percent: u32) -> Result<(), String> {
        // The counter says how many packets the rule dropped (`dropped`).
        let rule = format!("meta l4proto tcp numgen random mod 100 < {percent} counter drop");
        let script = format!(
            "table inet hri-loss {{\n chain out {{ type filter hook output priority 0; {rule}; }}\n chain in {{ type filter hook input priority 0; {rule}; }}\n}}\n"
        );
        let file = std::env::temp_dir().join(format!("{}.nft", self.ns));
        std::fs::write(&file, script).map_err(|e| e.to_string())?;
        let loaded = self.exec(&["nft", "-f", &file.display().to_string()]);
        let _ = std::fs::remove_file(&file);
        loaded
    }

    /// Packets the loss rule dropped so far, both ways.
    fn dropped(&self) -> u64 {
        let mut all = vec!["ip", "netns", "exec", &self.ns];
        all.extend_from_slice(&["nft", "list", "table", "inet", "hri-loss"]);
        let out = Command::new(all[0]).args(&all[1..]).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        // "... counter packets 12 bytes 3456 drop", once per chain.
        let words: Vec<&str> = text.split_whitespace().collect();
        words.windows(2).filter(|w| w[0] == "packets").map(|w| w[1].parse::<u64>().unwrap()).sum()
    }

    fn no_loss(&self) {
        self.exec(&["nft", "delete", "table", "inet", "hri-loss"]).unwrap();
    }
}

impl Drop for SiteNetwork {
    fn drop(&mut self) {
        // Deleting the namespace deletes its end of the pair, and with it the other.
        let _ = sh(&["ip", "netns", "del", &self.ns]);
        let _ = sh(&["ip", "link", "del", &self.host_if]);
    }
}

/// The robot's counts in the replay service (None before its first step).
fn counts(session: &zenoh::Session) -> Option<RobotCounts> {
    replay_stats(session, "main")?.robots.into_iter().find(|r| r.robot.site == "cafeteria")
}

/// How many steps the robot has taken: its outbox's newest step file + 1,
/// or, with nothing pending, what the replay service acknowledged.
fn taken(outbox: &Path, session: &zenoh::Session) -> u64 {
    let newest = std::fs::read_dir(outbox)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".step")?.parse::<u64>().ok())
        .max();
    newest.map(|s| s + 1).unwrap_or_else(|| counts(session).map_or(0, |c| c.next_expected))
}

/// Waits until the replay service has acknowledged `seq` steps; how long it took.
fn wait_stored(session: &zenoh::Session, seq: u64, timeout: Duration) -> Option<Duration> {
    let started = Instant::now();
    while started.elapsed() < timeout {
        if counts(session).is_some_and(|c| c.next_expected >= seq) {
            return Some(started.elapsed());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    None
}

#[test]
fn a_site_link_down_for_a_minute_then_lossy_loses_no_step_and_does_not_slow_the_robot() {
    const TEST: &str = "netns::a_site_link_down_for_a_minute_then_lossy_loses_no_step_and_does_not_slow_the_robot";
    if !is_root() {
        hri_tests::needs::skip_forbidden(TEST, "network namespaces need root, and this test does not run as root");
        return;
    }
    hri_tests::needs::command("ip", "iproute2");
    let net = match SiteNetwork::create() {
        Ok(net) => net,
        // Only a machine that does not allow it skips; any other failure fails.
        Err(reason) if not_allowed(&reason) => {
            hri_tests::needs::skip_forbidden(
                TEST,
                &format!("this machine does not allow a network namespace with a veth pair ({reason})"),
            );
            return;
        }
        Err(reason) => panic!("cannot make the site's network: {reason}"),
    };
    hri_tests::needs::command("nft", "nftables");
    let bins = Binaries::for_tests();
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    let port = free_port();
    let local = Cmdlines::new(configs(), format!("tcp/127.0.0.1:{port}"));
    let mut router_args = local.router();
    router_args.extend(["--listen".into(), format!("tcp/{}:{port}", net.host_ip)]);
    let _router = start(&bins, "hri-router", "router", &router_args, &logs).unwrap();
    assert!(wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)));
    let _replay =
        start(&bins, "hri-replay", "replay", &local.replay(&dir.path().join("replay"), TEST_FRAME_SIZE), &logs)
            .unwrap();
    let outbox = dir.path().join("outbox");
    let spec = ActorSpec {
        site: "cafeteria".into(),
        robot: "r1".into(),
        env: ActorEnv::Sim { scene: "cafeteria".into() },
        frame_size: TEST_FRAME_SIZE,
        steps: 0,
        steps_per_second: RATE,
        outbox: outbox.clone(),
        seed: 1,
    };
    // The robot, in its site's namespace, reaches the router over the veth pair.
    let site = Cmdlines::new(configs(), format!("tcp/{}:{port}", net.host_ip));
    let mut actor = start_wrapped(&bins, &net.wrapper(), "hri-actor", "actor", &site.actor(&spec), &[], &logs).unwrap();
    let session = client(&configs(), &format!("tcp/127.0.0.1:{port}")).unwrap();
    assert!(wait_stored(&session, 40, Duration::from_secs(90)).is_some(), "{}", actor.log_tail(20));

    // The link goes down for a minute.
    let (taken_down, stored_down) = (taken(&outbox, &session), counts(&session).unwrap().next_expected);
    net.link(false);
    let down_at = Instant::now();
    std::thread::sleep(OUTAGE);
    let (taken_up, stored_up) = (taken(&outbox, &session), counts(&session).unwrap().next_expected);
    net.link(true);
    let outage = down_at.elapsed();
    let drained = wait_stored(&session, taken_up, Duration::from_secs(180));
    let drain = drained.unwrap_or_else(|| panic!("not drained 180 s after the link came back: {}", actor.log_tail(20)));
    let during = taken_up - taken_down;
    let backlog = taken_up - stored_up;
    println!(
        "outage {:.1} s: {during} steps taken during it, {} stored during it; after the link came back, a backlog of {backlog} steps drained in {:.1} s ({:.0} steps/s)",
        outage.as_secs_f64(),
        stored_up - stored_down,
        drain.as_secs_f64(),
        backlog as f64 / drain.as_secs_f64()
    );
    assert!(during as f64 >= 0.9 * RATE * OUTAGE.as_secs_f64(), "the robot slowed down: {during} steps");
    assert!(stored_up - stored_down <= UPLINK_WINDOW, "steps got through a link that was down");

    // Then 5% random loss on the site's packets, both ways.
    {
        let (before, stored_before) = (taken(&outbox, &session), counts(&session).unwrap().next_expected);
        net.loss(LOSS_PERCENT).unwrap();
        std::thread::sleep(LOSS_FOR);
        let (taken_lossy, stored_lossy) = (taken(&outbox, &session), counts(&session).unwrap().next_expected);
        let dropped = net.dropped();
        net.no_loss();
        println!(
            "{LOSS_PERCENT}% loss for {} s: {dropped} packets dropped, {} steps taken, the replay service at {stored_lossy} of {taken_lossy} when it ended",
            LOSS_FOR.as_secs(),
            taken_lossy - before
        );
        // The rule bit, the robot kept its pace, and steps still got through.
        assert!(dropped > 0, "the loss rule dropped no packet");
        let during = taken_lossy - before;
        assert!(
            during as f64 >= 0.9 * RATE * LOSS_FOR.as_secs_f64(),
            "the robot slowed down under loss: {during} steps"
        );
        assert!(stored_lossy > stored_before, "no step reached the replay service under {LOSS_PERCENT}% loss");
    }

    std::thread::sleep(Duration::from_secs(2));
    actor.terminate(Duration::from_secs(180));
    let summary = actor_summary(&actor).unwrap();
    let c = counts(&session).unwrap();
    println!(
        "in the end: {} steps taken at {:.1} steps/s, {} stored, {} duplicates dropped (resends), {} resends, content {}",
        summary.steps,
        summary.steps_per_second,
        c.stored,
        c.duplicates,
        summary.resends,
        if summary.digest.as_deref() == Some(c.digest.as_str()) { "same" } else { "DIFFERS" }
    );
    assert_eq!((c.stored, c.next_expected), (summary.steps as u64, summary.next_seq), "not every step stored once");
    assert_eq!(summary.digest.as_deref(), Some(c.digest.as_str()), "the stored steps differ from those sent");
    assert_eq!(summary.outbox_depth, 0);
    assert!(summary.steps_per_second >= 0.95 * RATE, "{} steps/s", summary.steps_per_second);
    assert!(summary.resends > 0, "the outage never made the uplink resend");
}
