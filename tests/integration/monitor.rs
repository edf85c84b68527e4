//! The fleet's page, seen in a real browser. A router, the replay
//! service, a learner, two simulated robots and `hri-monitor` run as
//! processes; Debian's headless Chromium (driven by chromedriver) opens the
//! page and the test reads what a person would see there: every robot
//! listed, its weights version moving when the learner publishes, a stopped
//! robot turning down, no frame without `--frames`. Then `/metrics`, parsed
//! by a Prometheus text-format parser, holds the fleet's own counts.

use hri_launcher::processes::{free_port, start, wait_for_port, Binaries, Proc};
use hri_launcher::{
    actor_summary, client, replay_stats, start_monitor, start_monitor_named, ActorEnv, ActorSpec, Cmdlines,
};
use hri_tests::web::{get, Browser, LAPTOP_WINDOW};
use hri_tests::{small_learner, TEST_FRAME_SIZE};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../broker-config/local")
}

/// The robots' rows as the page shows them: robot -> (up, version).
const ROWS: &str = "return [...document.querySelectorAll('#robots tbody tr')].map(r => \
     [r.dataset.robot, r.dataset.up === 'true', Number(r.dataset.version), r.innerText]);";

fn rows(v: &Value) -> BTreeMap<String, (bool, u64)> {
    v.as_array()
        .into_iter()
        .flatten()
        .map(|r| {
            (r[0].as_str().unwrap_or("").to_string(), (r[1].as_bool().unwrap_or(false), r[2].as_u64().unwrap_or(0)))
        })
        .collect()
}

const SITES: [&str; 2] = ["cafeteria", "reception"];

fn robot(site: &str) -> String {
    format!("{site}/pepper-1")
}

/// The value of one sample of `name` whose labels include `labels`.
fn metric(scrape: &prometheus_parse::Scrape, name: &str, labels: &[(&str, &str)]) -> f64 {
    let s = scrape
        .samples
        .iter()
        .find(|s| s.metric == name && labels.iter().all(|(k, v)| s.labels.get(k) == Some(*v)))
        .unwrap_or_else(|| panic!("/metrics has no {name} {labels:?}"));
    match s.value {
        prometheus_parse::Value::Counter(v) | prometheus_parse::Value::Gauge(v) => v,
        ref other => panic!("{name} is {other:?}"),
    }
}

#[test]
fn the_page_shows_every_robot_its_new_weights_and_a_stopped_robot_down_and_metrics_hold_the_counts() {
    let bins = Binaries::for_tests();
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    let port = free_port();
    let cmd = Cmdlines::new(configs(), format!("tcp/127.0.0.1:{port}"));
    let _router = start(&bins, "hri-router", "router", &cmd.router(), &logs).unwrap();
    assert!(wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)));
    let _replay =
        start(&bins, "hri-replay", "replay", &cmd.replay(&dir.path().join("replay"), TEST_FRAME_SIZE), &logs).unwrap();
    let (_monitor, url) = start_monitor(&bins, &cmd, "127.0.0.1:0".parse().unwrap(), &logs).unwrap();
    println!("the monitor serves {url}");
    let mut actors: BTreeMap<&str, Proc> = SITES
        .iter()
        .enumerate()
        .map(|(i, site)| {
            let spec = ActorSpec {
                site: site.to_string(),
                robot: "pepper-1".into(),
                env: ActorEnv::Sim { scene: site.to_string() },
                frame_size: TEST_FRAME_SIZE,
                steps: 0,
                steps_per_second: 20.0,
                outbox: dir.path().join(format!("outbox-{site}")),
                seed: 3 + i as u64,
            };
            (*site, start(&bins, "hri-actor", &format!("actor-{site}"), &cmd.actor(&spec), &logs).unwrap())
        })
        .collect();

    let browser = Browser::start(&logs);
    browser.open(&url);
    // Every robot of the fleet is listed, and up, before any weights.
    let first = browser.wait_for("both robots up", Duration::from_secs(60), ROWS, |v| {
        let r = rows(v);
        SITES.iter().all(|s| r.get(&robot(s)).is_some_and(|(up, _)| *up))
    });
    println!("robots on the page: {first}");
    let before = rows(&first);

    // The learner publishes; the page shows each robot acting with newer weights.
    let _learner =
        start(&bins, "hri-learner", "learner", &cmd.learner(&small_learner(dir.path().join("learner"), 2)), &logs)
            .unwrap();
    let newer = browser.wait_for("every robot on weights v2", Duration::from_secs(240), ROWS, |v| {
        let r = rows(v);
        SITES.iter().all(|s| r.get(&robot(s)).is_some_and(|(up, version)| *up && *version >= 2))
    });
    println!("after the learner published: {newer}");
    for s in SITES {
        assert!(rows(&newer)[&robot(s)].1 > before[&robot(s)].1, "{s}: the version on the page did not change");
    }
    let charts = browser.eval("return document.getElementById('learner-summary').innerText");
    let summary = charts.as_str().unwrap_or("");
    assert!(summary.contains("newest weights v2") && summary.contains("the majority guess 0."), "{charts}");
    // The accuracy chart draws the majority guess beside Pnet's (dashed).
    let dashed = browser.eval("return document.querySelectorAll('#chart-accuracy polyline[stroke-dasharray]').length");
    assert_eq!(dashed, 1, "the accuracy chart has no majority-guess line");
    // Everything fits a laptop's window: nothing runs past its width.
    let widths = browser.eval("return [document.documentElement.scrollWidth, window.innerWidth]");
    let (page, window) = (widths[0].as_u64().unwrap(), widths[1].as_u64().unwrap());
    assert!(page <= window, "the page is {page} px wide in a {window} px window ({LAPTOP_WINDOW:?})");
    // Each robot's share bars name the actions and the events, as a person
    // pointing at them reads (the tooltips).
    let tips =
        browser.eval("return [...document.querySelectorAll('#robots tbody tr:first-child [title]')].map(e => e.title)");
    let tips: Vec<&str> = tips.as_array().unwrap().iter().filter_map(|t| t.as_str()).collect();
    assert!(tips.iter().any(|t| t.starts_with("W ") && t.contains(", LTH ") && t.contains(", HS ")), "{tips:?}");
    for event in ["handshake ", "eye contact ", "smile "] {
        assert!(tips.iter().any(|t| t.starts_with(event)), "no share named {event:?} in {tips:?}");
    }
    // Its two phases done, the learner stops: the page says it finished,
    // not that it is down.
    let state = "return document.getElementById('learner-state').textContent";
    browser.wait_for("the learner finished", Duration::from_secs(60), state, |v| v.as_str() == Some("finished"));

    // Without --frames there is no frame on the page, and none behind it.
    let images = browser.eval("return document.querySelectorAll('img').length");
    assert_eq!(images, 0, "a frame is on the page without --frames");
    let frame = get(&format!("{url}frames/cafeteria/pepper-1")).unwrap();
    assert_eq!(frame.status, 404, "{}", frame.text());
    // With --frames (a second monitor of the same fleet), they are there.
    let args = cmd.monitor("127.0.0.1:0".parse().unwrap(), true);
    let (_framed, framed_url) = start_monitor_named(&bins, &cmd, "monitor-frames", &args, &logs).unwrap();
    browser.open(&framed_url);
    let script = "return [...document.querySelectorAll('#frames img')].map(i => i.alt)";
    let shown = browser.wait_for("the robots' frames", Duration::from_secs(30), script, |v| {
        v.as_array().is_some_and(|a| a.len() == SITES.len())
    });
    println!("with --frames the page shows {shown}");
    let png = get(&format!("{framed_url}frames/cafeteria/pepper-1")).unwrap();
    assert_eq!((png.status, &png.body[1..4]), (200, &b"PNG"[..]), "{}", png.text());
    browser.open(&url);
    browser.wait_for("the page again", Duration::from_secs(30), ROWS, |v| rows(v).len() == SITES.len());
    let shot = browser.screenshot(&dir.path().join("monitor.png"));
    if let Some(keep) = std::env::var_os("HRI_MONITOR_SCREENSHOT") {
        std::fs::copy(&shot, &keep).unwrap();
        println!("screenshot kept at {}", Path::new(&keep).display());
    }

    // A stopped robot turns down within a few seconds; the other stays up.
    let mut summaries = BTreeMap::new();
    let stopped = actors.get_mut("reception").unwrap();
    stopped.terminate(Duration::from_secs(60));
    let exited = Instant::now();
    summaries.insert("reception", actor_summary(stopped).unwrap());
    // The token goes with the process; the stale status (4 s) is the fallback.
    let after = browser.wait_for("reception down", Duration::from_secs(15), ROWS, |v| {
        rows(v).get(&robot("reception")).is_some_and(|(up, _)| !*up)
    });
    let seen = exited.elapsed().as_secs_f64();
    println!(
        "{seen:.1} s after reception's actor exited ({}): {after}",
        if seen < 4.0 { "its token went" } else { "its status went stale" }
    );
    assert!(rows(&after)[&robot("cafeteria")].0, "cafeteria went down with reception");

    // /metrics, once every robot has stopped: the fleet's own counts.
    let cafeteria = actors.get_mut("cafeteria").unwrap();
    cafeteria.terminate(Duration::from_secs(60));
    summaries.insert("cafeteria", actor_summary(cafeteria).unwrap());
    let session = client(&configs(), &cmd.endpoint).unwrap();
    let stats = replay_stats(&session, "main").unwrap();
    // The monitor asks for stats every second: three seconds on, it has these.
    std::thread::sleep(Duration::from_secs(3));
    let text = get(&format!("{url}metrics")).unwrap().text();
    let scrape = prometheus_parse::Scrape::parse(text.lines().map(|l| Ok(l.to_string()))).unwrap();
    for (site, summary) in &summaries {
        let labels = [("site", *site), ("robot", "pepper-1")];
        let stored = stats.robots.iter().find(|r| r.robot.site == *site).map_or(0, |r| r.stored);
        let (steps, in_replay) = (
            metric(&scrape, "hri_robot_steps_total", &labels),
            metric(&scrape, "hri_replay_stored_steps_total", &labels),
        );
        println!("{site}: summary {} steps, replay {stored}; /metrics {steps} and {in_replay}", summary.steps);
        assert_eq!(steps, summary.steps as f64, "{site}: steps in /metrics and the actor's summary");
        assert_eq!(in_replay, stored as f64, "{site}: stored steps in /metrics and the replay's stats");
        assert_eq!(stored, summary.steps as u64, "{site}: the replay service lost steps");
        assert_eq!(metric(&scrape, "hri_robot_up", &labels), 0.0, "{site} is stopped");
        assert_eq!(metric(&scrape, "hri_robot_weights_version", &labels), summary.final_version as f64);
    }
    assert_eq!(metric(&scrape, "hri_replay_in_memory_steps", &[("shard", "main")]), stats.in_memory as f64);
    assert!(metric(&scrape, "hri_learner_episodes_total", &[]) >= 2.0);
}
