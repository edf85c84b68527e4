//! What the monitor knows of the fleet, and the snapshot of it that the page,
//! `/api/fleet` and `/metrics` all read, so that the three always agree.
//!
//! A robot is *up* while its liveliness token is declared and its last
//! status is under [`STALE_AFTER`] old: a robot that exits takes its token
//! with it, and one that hangs or loses its link stops putting status. A
//! robot that has put no status yet (just started, or of a build before
//! the status) is down until its first.

use crate::frames::LatestFrame;
use hri_messages::fleet::keys::alive_key;
use hri_messages::fleet::{EpisodeReport, ReplayStats, RobotId, RobotStatus};
use hri_messages::{Action, Events, NUM_ACTIONS, NUM_EVENTS};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// A status older than this says the robot is down.
pub const STALE_AFTER: Duration = Duration::from_secs(4);

/// Episode reports kept for the charts (the paper's schedule has 14).
pub const EPISODES_KEPT: usize = 1000;

/// The view as the Zenoh callbacks and the web handlers share it.
pub type SharedView = Arc<Mutex<FleetView>>;

/// Locks the view. A panic elsewhere while it was held leaves it as it was
/// (every change to it is one assignment), so the monitor goes on serving.
pub fn lock(view: &SharedView) -> MutexGuard<'_, FleetView> {
    view.lock().unwrap_or_else(PoisonError::into_inner)
}

#[derive(Debug, Default)]
pub struct FleetView {
    /// The replay shard watched: its service's and learner's tokens say whether they are up.
    shard: String,
    statuses: BTreeMap<RobotId, (RobotStatus, Instant)>,
    alive: BTreeSet<String>,
    episodes: VecDeque<EpisodeReport>,
    /// Episode reports seen since the monitor started (not only those kept).
    episodes_seen: u64,
    replay: Option<ReplayStats>,
    /// Messages on the keys the monitor reads that it could not read.
    refused: u64,
    /// The robots' latest frames, only with `--frames` (None: off).
    frames: Option<BTreeMap<RobotId, LatestFrame>>,
}

/// One robot, as the page shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotRow {
    pub site: String,
    pub robot: String,
    pub up: bool,
    /// Its liveliness token is declared.
    pub alive: bool,
    /// Seconds since its last status (None: never seen one).
    pub status_age_s: Option<f32>,
    pub steps: u64,
    pub steps_per_second: f32,
    pub outbox_depth: u64,
    pub version: u64,
    pub epsilon: f32,
    /// Steps the shares below count.
    pub window: u32,
    /// Share of each action (W, LTH, H, HS) over the window.
    pub action_shares: [f32; 4],
    /// Share of steps followed by each event (handshake, eye contact, smile).
    pub event_shares: [f32; 3],
    /// Steps the replay service stored from it (all its outboxes), if it answered.
    pub stored: Option<u64>,
    /// Steps it received again and dropped as duplicates (all its outboxes).
    pub duplicates: Option<u64>,
    /// A frame of it can be shown (`--frames` and one received).
    pub has_frame: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearnerRow {
    pub up: bool,
    /// Gone after the newest report said it was its last phase: the run is
    /// over, the learner did not die.
    pub finished: bool,
    /// The newest [`EPISODES_KEPT`] reports, oldest first.
    pub episodes: Vec<EpisodeReport>,
    /// Reports seen since the monitor started.
    pub episodes_seen: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayRow {
    pub up: bool,
    pub stats: Option<ReplayStats>,
}

/// Everything the page shows, at one moment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Snapshot {
    pub robots: Vec<RobotRow>,
    pub learner: LearnerRow,
    pub replay: ReplayRow,
    /// Frames are shown (`--frames`).
    pub frames: bool,
    pub refused: u64,
    /// [`STALE_AFTER`], for the page's legend.
    pub stale_after_s: f32,
    /// The names the page gives the shares, in their order.
    pub action_names: [&'static str; NUM_ACTIONS],
    pub event_names: [&'static str; NUM_EVENTS],
}

fn share(n: u32, of: u32) -> f32 {
    if of == 0 {
        0.0
    } else {
        n as f32 / of as f32
    }
}

impl FleetView {
    /// A view of the fleet around replay shard `shard`, keeping frames only if `frames`.
    pub fn new(shard: &str, frames: bool) -> FleetView {
        FleetView { shard: shard.to_string(), frames: frames.then(BTreeMap::new), ..FleetView::default() }
    }

    pub fn status(&mut self, status: RobotStatus, at: Instant) {
        self.statuses.insert(status.robot.clone(), (status, at));
    }

    pub fn alive(&mut self, key: &str, declared: bool) {
        if declared {
            self.alive.insert(key.to_string());
        } else {
            self.alive.remove(key);
        }
    }

    pub fn episode(&mut self, report: EpisodeReport) {
        self.episodes_seen += 1;
        self.episodes.push_back(report);
        if self.episodes.len() > EPISODES_KEPT {
            self.episodes.pop_front();
        }
    }

    pub fn replay(&mut self, stats: ReplayStats) {
        self.replay = Some(stats);
    }

    pub fn refused(&mut self) {
        self.refused += 1;
    }

    pub fn frames_enabled(&self) -> bool {
        self.frames.is_some()
    }

    /// Keeps a robot's newest frame; ignored when frames are off.
    pub fn frame(&mut self, robot: RobotId, frame: LatestFrame) {
        if let Some(frames) = &mut self.frames {
            frames.insert(robot, frame);
        }
    }

    /// A robot's newest frame, only when frames are on.
    pub fn latest_frame(&self, robot: &RobotId) -> Option<&LatestFrame> {
        self.frames.as_ref()?.get(robot)
    }

    /// The replay service or the learner of the watched shard (both declare
    /// their token under the shard's name).
    fn role_up(&self, role: &str) -> bool {
        self.alive.contains(&alive_key(role, &self.shard))
    }

    pub fn snapshot(&self, now: Instant) -> Snapshot {
        // Every robot seen: by its status, or in the replay service's counts.
        let mut ids: BTreeSet<RobotId> = self.statuses.keys().cloned().collect();
        if let Some(stats) = &self.replay {
            ids.extend(stats.robots.iter().map(|r| r.robot.clone()));
        }
        let robots = ids
            .into_iter()
            .map(|id| {
                let alive = self.alive.contains(&id.alive_key());
                let status = self.statuses.get(&id);
                let age = status.map(|(_, at)| now.saturating_duration_since(*at));
                // Every outbox of the robot (a restart with a new outbox is a second stream).
                let streams =
                    self.replay.as_ref().map(|s| s.robots.iter().filter(|r| r.robot == id).collect::<Vec<_>>());
                let streams = streams.filter(|s| !s.is_empty());
                let stored = streams.as_ref().map(|s| s.iter().map(|r| r.stored).sum());
                let duplicates = streams.as_ref().map(|s| s.iter().map(|r| r.duplicates).sum());
                let mut row = RobotRow {
                    site: id.site.clone(),
                    robot: id.robot.clone(),
                    up: alive && age.is_some_and(|a| a < STALE_AFTER),
                    alive,
                    status_age_s: age.map(|a| a.as_secs_f32()),
                    steps: 0,
                    steps_per_second: 0.0,
                    outbox_depth: 0,
                    version: 0,
                    epsilon: 0.0,
                    window: 0,
                    action_shares: [0.0; 4],
                    event_shares: [0.0; 3],
                    stored,
                    duplicates,
                    has_frame: self.latest_frame(&id).is_some(),
                };
                if let Some((s, _)) = status {
                    row.steps = s.steps;
                    row.steps_per_second = if row.up { s.steps_per_second } else { 0.0 };
                    row.outbox_depth = s.outbox_depth;
                    row.version = s.version;
                    row.epsilon = s.epsilon;
                    row.window = s.window;
                    row.action_shares = s.actions.map(|n| share(n, s.window));
                    row.event_shares = s.events.map(|n| share(n, s.window));
                }
                row
            })
            .collect();
        Snapshot {
            robots,
            learner: LearnerRow {
                up: self.role_up("learner"),
                finished: !self.role_up("learner") && self.episodes.back().is_some_and(|e| e.last),
                episodes: self.episodes.iter().cloned().collect(),
                episodes_seen: self.episodes_seen,
            },
            replay: ReplayRow { up: self.role_up("replay"), stats: self.replay.clone() },
            frames: self.frames.is_some(),
            refused: self.refused,
            stale_after_s: STALE_AFTER.as_secs_f32(),
            action_names: Action::ALL.map(Action::short_name),
            event_names: Events::NAMES,
        }
    }
}

/// A status of `site`/pepper-1 for the tests of this crate.
#[cfg(test)]
pub(crate) fn test_status(site: &str, steps: u64) -> RobotStatus {
    RobotStatus {
        robot: RobotId::new(site, "pepper-1").unwrap(),
        steps,
        steps_per_second: 10.0,
        outbox_depth: 1,
        version: 3,
        epsilon: 0.5,
        window: 4,
        actions: [1, 1, 0, 2],
        events: [1, 2, 0],
        sent_ms: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_messages::fleet::RobotCounts;

    #[test]
    fn a_robot_is_up_while_alive_and_fresh_and_down_after() {
        let t0 = Instant::now();
        let mut view = FleetView::new("main", false);
        view.status(test_status("cafeteria", 40), t0);
        view.alive("hri/v1/alive/actor/cafeteria-pepper-1", true);
        let row = &view.snapshot(t0 + Duration::from_secs(1)).robots[0];
        assert!(row.up && row.alive);
        assert_eq!(
            (row.steps, row.version, row.action_shares, row.event_shares),
            (40, 3, [0.25, 0.25, 0.0, 0.5], [0.25, 0.5, 0.0])
        );
        // A status gone stale: down though the token is still there (a hung robot).
        let stale = &view.snapshot(t0 + STALE_AFTER + Duration::from_millis(1)).robots[0];
        assert!(!stale.up && stale.alive && stale.steps_per_second == 0.0);
        // The token gone: down at once, its last counts kept.
        view.alive("hri/v1/alive/actor/cafeteria-pepper-1", false);
        let gone = &view.snapshot(t0).robots[0];
        assert!(!gone.up && gone.steps == 40);
    }

    #[test]
    fn robots_known_only_to_the_replay_service_are_listed_with_what_it_stored() {
        let mut view = FleetView::new("main", false);
        let counts = |site: &str, outbox: u64, stored: u64| RobotCounts {
            robot: RobotId::new(site, "pepper-1").unwrap(),
            outbox,
            stored,
            duplicates: 0,
            next_expected: stored,
            digest: String::new(),
        };
        view.replay(ReplayStats {
            shard: "main".into(),
            capacity: 100,
            in_memory: 30,
            sampleable: 29,
            evicted: 0,
            refused: 0,
            beyond_window: 0,
            refused_requests: 0,
            // Two outboxes of one robot (a restart with a new outbox) count together.
            robots: vec![counts("lab", 1, 10), counts("lab", 2, 5), counts("reception", 1, 15)],
        });
        view.alive("hri/v1/alive/replay/main", true);
        // Another shard's learner is not this shard's.
        view.alive("hri/v1/alive/learner/other", true);
        // A token but no status yet (just started, or a build before the status): down.
        view.alive("hri/v1/alive/actor/lab-pepper-1", true);
        let snap = view.snapshot(Instant::now());
        let stored: Vec<(String, Option<u64>, bool)> =
            snap.robots.iter().map(|r| (r.site.clone(), r.stored, r.up)).collect();
        assert_eq!(stored, [("lab".into(), Some(15), false), ("reception".into(), Some(15), false)]);
        assert!(snap.replay.up && !snap.learner.up && !snap.frames);
        assert!(snap.robots[0].alive && snap.robots[0].duplicates == Some(0));
    }

    #[test]
    fn a_learner_gone_after_its_last_phase_has_finished_one_gone_before_is_down() {
        let report = |version, last| EpisodeReport {
            version,
            transitions: 10,
            pnet_loss: None,
            pnet_accuracy: None,
            pnet_majority: None,
            mean_reward: 0.0,
            greedy_shares: [[0.25; 4]; 2],
            mean_abs_td_error: [0.0; 2],
            mean_max_q: [0.0; 2],
            seconds: 1.0,
            replay_steps: 0,
            last,
        };
        let mut view = FleetView::new("main", false);
        view.alive("hri/v1/alive/learner/main", true);
        view.episode(report(1, false));
        let learner = |v: &FleetView| {
            let l = v.snapshot(Instant::now()).learner;
            (l.up, l.finished)
        };
        assert_eq!(learner(&view), (true, false));
        // Gone before its last phase: down.
        view.alive("hri/v1/alive/learner/main", false);
        assert_eq!(learner(&view), (false, false));
        // Back, its last phase reported, then gone: finished.
        view.alive("hri/v1/alive/learner/main", true);
        view.episode(report(2, true));
        assert_eq!(learner(&view), (true, false));
        view.alive("hri/v1/alive/learner/main", false);
        assert_eq!(learner(&view), (false, true));
    }
}
