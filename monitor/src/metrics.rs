//! `/metrics`: the page's figures in the Prometheus text format (0.0.4), for
//! the Prometheus and Grafana an operator already runs. Names follow
//! Prometheus conventions: `hri_` first, the unit in the name, counters end
//! in `_total` (the encoder adds it), robots labelled by `site` and `robot`.
//!
//! Each scrape encodes a fresh registry from one [`Snapshot`], the one the
//! page shows, so a scrape never mixes two moments.

use crate::view::{LearnerRow, RobotRow, Snapshot};
use hri_messages::{Action, Events};
use prometheus_client::encoding::prometheus_text;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::registry::Registry;
use std::sync::atomic::AtomicU64;

pub use prometheus_text::CONTENT_TYPE;

type Labels = Vec<(&'static str, String)>;
type Floats = Family<Labels, Gauge<f64, AtomicU64>>;
type Counts = Family<Labels, Counter<u64>>;

const STREAMS: [&str; 2] = ["grayscale", "depth"];

/// Registers families as they are filled.
struct Families<'a>(&'a mut Registry);

impl Families<'_> {
    fn gauges(&mut self, name: &str, help: &str, fill: impl FnOnce(&Floats)) {
        let family = Floats::default();
        fill(&family);
        self.0.register(name, help, family);
    }

    fn counters(&mut self, name: &str, help: &str, fill: impl FnOnce(&Counts)) {
        let family = Counts::default();
        fill(&family);
        self.0.register(name, help, family);
    }

    /// A gauge family of one sample.
    fn gauge(&mut self, name: &str, help: &str, labels: Labels, value: f64) {
        self.gauges(name, help, |g| set(g, labels, value));
    }

    /// A counter family of one sample.
    fn counter(&mut self, name: &str, help: &str, labels: Labels, value: u64) {
        self.counters(name, help, |c| count(c, labels, value));
    }

    /// A gauge family with one sample per robot.
    fn robot_gauges(&mut self, name: &str, help: &str, robots: &[RobotRow], value: impl Fn(&RobotRow) -> f64) {
        self.gauges(name, help, |g| robots.iter().for_each(|r| set(g, robot_labels(r), value(r))));
    }

    /// A counter family with one sample per robot.
    fn robot_counters(&mut self, name: &str, help: &str, robots: &[RobotRow], value: impl Fn(&RobotRow) -> u64) {
        self.counters(name, help, |c| robots.iter().for_each(|r| count(c, robot_labels(r), value(r))));
    }

    /// A gauge family of shares, per robot and per name: the label `key`
    /// holds the name, and `shares` gives each robot's (name, share) pairs.
    fn robot_shares<S: Iterator<Item = (String, f32)>>(
        &mut self,
        name: &str,
        help: &str,
        robots: &[RobotRow],
        key: &'static str,
        shares: impl Fn(&RobotRow) -> S,
    ) {
        self.gauges(name, help, |g| {
            for r in robots {
                for (named, share) in shares(r) {
                    let mut l = robot_labels(r);
                    l.push((key, named));
                    set(g, l, wide(share));
                }
            }
        });
    }

    /// A gauge family with one sample per Qnet stream.
    fn stream_gauges(&mut self, name: &str, help: &str, values: [f32; 2]) {
        self.gauges(name, help, |g| {
            STREAMS.iter().zip(values).for_each(|(s, v)| set(g, vec![("stream", s.to_string())], wide(v)))
        });
    }
}

fn set(family: &Floats, labels: Labels, value: f64) {
    family.get_or_create(&labels).set(value);
}

/// An f32 as the f64 with the same shortest decimal (0.4, not 0.4000000059604645).
fn wide(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

fn count(family: &Counts, labels: Labels, value: u64) {
    family.get_or_create(&labels).inc_by(value);
}

/// The labels that name a robot.
fn robot_labels(r: &RobotRow) -> Labels {
    vec![("site", r.site.clone()), ("robot", r.robot.clone())]
}

/// The snapshot as Prometheus text.
pub fn render(snap: &Snapshot) -> String {
    let mut registry = Registry::default();
    let mut f = Families(&mut registry);
    robot_families(&mut f, &snap.robots);
    replay_families(&mut f, snap);
    learner_families(&mut f, &snap.learner);
    f.counter("hri_monitor_refused_messages", "Messages the monitor could not read", vec![], snap.refused);
    let mut text = String::new();
    prometheus_text::encode(&mut text, &registry).expect("writing to a String cannot fail");
    text
}

/// Each robot's figures, from its status.
fn robot_families(f: &mut Families, robots: &[RobotRow]) {
    f.robot_gauges(
        "hri_robot_up",
        "1 while the robot's liveliness token is declared and its status fresh",
        robots,
        |r| r.up as u8 as f64,
    );
    f.robot_counters("hri_robot_steps", "Steps the robot's actor took since it started (its status)", robots, |r| {
        r.steps
    });
    f.robot_gauges("hri_robot_steps_per_second", "The robot's pace over its last second", robots, |r| {
        wide(r.steps_per_second)
    });
    f.robot_gauges(
        "hri_robot_outbox_steps",
        "Steps in the robot's outbox not yet acknowledged by the replay service",
        robots,
        |r| r.outbox_depth as f64,
    );
    f.robot_gauges(
        "hri_robot_weights_version",
        "The Qnet weights version the robot acts with (0: none yet)",
        robots,
        |r| r.version as f64,
    );
    f.robot_gauges("hri_robot_epsilon_ratio", "The robot's epsilon (chance of a random action)", robots, |r| {
        wide(r.epsilon)
    });
    f.robot_shares(
        "hri_robot_action_ratio",
        "Share of each action over the robot's last steps",
        robots,
        "action",
        |r| Action::ALL.iter().map(|a| a.short_name().to_string()).zip(r.action_shares),
    );
    // A label value without spaces: eye_contact.
    f.robot_shares(
        "hri_robot_event_ratio",
        "Share of the robot's last steps followed by each event",
        robots,
        "event",
        |r| Events::NAMES.iter().map(|e| e.replace(' ', "_")).zip(r.event_shares),
    );
}

/// The replay service's figures: per robot and per shard while it answers
/// with its stats, and whether it is up.
fn replay_families(f: &mut Families, snap: &Snapshot) {
    let robots = &snap.robots;
    if let Some(stats) = &snap.replay.stats {
        f.robot_counters(
            "hri_replay_stored_steps",
            "Distinct steps the replay service stored from the robot",
            robots,
            |r| r.stored.unwrap_or(0),
        );
        f.robot_counters("hri_replay_duplicate_steps", "Steps received again and dropped as duplicates", robots, |r| {
            r.duplicates.unwrap_or(0)
        });
        let shard = || vec![("shard", stats.shard.clone())];
        f.gauge(
            "hri_replay_capacity_steps",
            "Steps the replay service keeps in memory at most",
            shard(),
            stats.capacity as f64,
        );
        f.gauge(
            "hri_replay_in_memory_steps",
            "Steps in the replay service's memory now",
            shard(),
            stats.in_memory as f64,
        );
        f.gauge(
            "hri_replay_sampleable_transitions",
            "Transitions that can be sampled now",
            shard(),
            stats.sampleable as f64,
        );
        f.counter("hri_replay_evicted_steps", "Steps evicted from memory (still in the log)", shard(), stats.evicted);
        f.counter(
            "hri_replay_refused_messages",
            "Messages the replay service refused, by any sender",
            shard(),
            stats.refused,
        );
        f.counter(
            "hri_replay_refused_sample_requests",
            "Sample requests the replay service refused",
            shard(),
            stats.refused_requests,
        );
    }
    f.gauge(
        "hri_replay_up",
        "1 while a replay service's liveliness token is declared",
        vec![],
        snap.replay.up as u8 as f64,
    );
}

/// The learner's figures: whether it is up, the phases it reported, and the newest phase's.
fn learner_families(f: &mut Families, learner: &LearnerRow) {
    f.gauge("hri_learner_up", "1 while a learner's liveliness token is declared", vec![], learner.up as u8 as f64);
    f.counter(
        "hri_learner_episodes",
        "Learning phases reported by the learner since the monitor started",
        vec![],
        learner.episodes_seen,
    );
    let Some(e) = learner.episodes.last() else { return };
    f.gauge(
        "hri_learner_weights_version",
        "The newest weights version the learner published",
        vec![],
        e.version as f64,
    );
    f.gauge(
        "hri_learner_transitions",
        "Transitions replayed in the newest learning phase",
        vec![],
        e.transitions as f64,
    );
    if let Some(acc) = e.pnet_accuracy {
        f.gauge(
            "hri_learner_pnet_accuracy_ratio",
            "Pnet accuracy (all three events right) in the newest phase",
            vec![],
            wide(acc),
        );
    }
    if let Some(loss) = e.pnet_loss {
        f.gauge("hri_learner_pnet_loss", "Pnet's summed binary cross-entropy in the newest phase", vec![], wide(loss));
    }
    f.gauge("hri_learner_mean_reward", "Mean reward of the newest phase's transitions", vec![], wide(e.mean_reward));
    f.stream_gauges(
        "hri_learner_td_error_abs_mean",
        "Mean |TD error| of the newest phase, per stream",
        e.mean_abs_td_error,
    );
    f.stream_gauges("hri_learner_max_q_mean", "Mean greedy max-Q of the newest phase, per stream", e.mean_max_q);
    f.gauge("hri_learner_episode_seconds", "How long the newest learning phase took", vec![], wide(e.seconds));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::FleetView;
    use hri_messages::fleet::{EpisodeReport, RobotStatus};
    use std::time::Instant;

    #[test]
    fn the_text_parses_and_holds_the_snapshots_counts() {
        let mut view = FleetView::new("main", false);
        view.status(
            RobotStatus {
                steps_per_second: 9.0,
                outbox_depth: 2,
                version: 5,
                epsilon: 0.1,
                window: 10,
                actions: [1, 2, 3, 4],
                events: [1, 0, 2],
                ..crate::view::test_status("common-room", 321)
            },
            Instant::now(),
        );
        view.alive("hri/v1/alive/actor/common-room-pepper-1", true);
        view.episode(EpisodeReport {
            version: 5,
            transitions: 60,
            pnet_loss: Some(1.5),
            pnet_accuracy: Some(0.75),
            pnet_majority: Some(0.6),
            mean_reward: 0.5,
            greedy_shares: [[0.25; 4]; 2],
            mean_abs_td_error: [0.1, 0.2],
            mean_max_q: [0.3, 0.4],
            seconds: 2.0,
            replay_steps: 400,
            last: false,
        });
        let text = render(&view.snapshot(Instant::now()));
        let lines = text.lines().map(|l| Ok(l.to_string()));
        let scrape = prometheus_parse::Scrape::parse(lines).unwrap();
        let value = |name: &str, label: Option<(&str, &str)>| {
            let s = scrape
                .samples
                .iter()
                .find(|s| s.metric == name && label.is_none_or(|(k, v)| s.labels.get(k) == Some(v)))
                .unwrap_or_else(|| panic!("no {name} {label:?} in\n{text}"));
            match s.value {
                prometheus_parse::Value::Counter(v) | prometheus_parse::Value::Gauge(v) => v,
                ref other => panic!("{name}: {other:?}"),
            }
        };
        assert_eq!(value("hri_robot_steps_total", Some(("site", "common-room"))), 321.0);
        assert_eq!(value("hri_robot_up", Some(("robot", "pepper-1"))), 1.0);
        assert_eq!(value("hri_robot_action_ratio", Some(("action", "HS"))), 0.4);
        assert_eq!(value("hri_learner_td_error_abs_mean", Some(("stream", "depth"))), 0.2);
        assert_eq!(value("hri_learner_weights_version", None), 5.0);
        assert!(text.contains("# TYPE hri_robot_steps_total counter"), "{text}");
    }
}
