//! What the main job reports: the learner's phases, each robot's steps,
//! and the replay service's view of them.

use hri_messages::fleet::{ActorSummary, EpisodeReport, ReplayStats};

#[derive(Debug, Clone)]
pub struct FleetReport {
    pub episodes: Vec<EpisodeReport>,
    pub actors: Vec<ActorSummary>,
    pub replay: ReplayStats,
    /// Messages on the learner's episode key that the launcher could not read.
    pub refused_reports: u64,
    /// What the process beside the fleet printed on stdout.
    pub beside_stdout: Option<String>,
    /// The monitor's page, while the fleet ran.
    pub monitor_url: Option<String>,
    pub seconds: f64,
}

impl FleetReport {
    /// The newest weights version the learner published.
    pub fn newest_version(&self) -> u64 {
        self.episodes.iter().map(|e| e.version).max().unwrap_or(0)
    }

    /// Steps the replay service stored from a robot (all its outboxes).
    pub fn stored(&self, site: &str, robot: &str) -> u64 {
        self.replay.robots.iter().filter(|r| r.robot.site == site && r.robot.robot == robot).map(|r| r.stored).sum()
    }

    /// The replay service holds exactly what this robot's outbox sent: the
    /// same position and the same content chain (a digest of every step's
    /// bytes, in order), not only the same count.
    pub fn content_matches(&self, a: &ActorSummary) -> bool {
        self.replay.robots.iter().any(|r| {
            r.robot.site == a.site
                && r.robot.robot == a.robot
                && r.outbox == a.outbox
                && r.next_expected == a.next_seq
                && a.digest.as_deref() == Some(r.digest.as_str())
        })
    }

    /// Every robot's steps are all in the replay service, once, byte for byte.
    pub fn every_step_stored_once(&self) -> bool {
        self.actors
            .iter()
            .all(|a| self.stored(&a.site, &a.robot) == a.steps as u64 && a.outbox_depth == 0 && self.content_matches(a))
            && self.replay.in_memory + self.replay.evicted == self.replay.total_stored()
    }

    /// The report as the main job prints it: what was learned, what each
    /// robot did, and whether every step arrived.
    pub fn render(&self) -> String {
        format!(
            "fleet ran {:.0} s\n\n{}\n{}{}",
            self.seconds,
            self.render_episodes(),
            self.render_robots(),
            self.render_totals()
        )
    }

    /// Per learning phase: Pnet's accuracy beside the majority guess, the reward, the greedy actions.
    fn render_episodes(&self) -> String {
        let mut s = String::new();
        s.push_str(
            "episode  version  transitions  pnet acc  majority  reward  greedy W/LTH/H/HS (gray)  seconds  steps in replay\n",
        );
        for e in &self.episodes {
            let greedy: Vec<String> = e.greedy_shares[0].iter().map(|g| format!("{:.0}%", 100.0 * g)).collect();
            s.push_str(&format!(
                "{:>7}  {:>7}  {:>11}  {:>8}  {:>8}  {:>6.3}  {:>24}  {:>7.1}  {:>15}\n",
                e.version,
                e.version,
                e.transitions,
                three_places(e.pnet_accuracy),
                three_places(e.pnet_majority),
                e.mean_reward,
                greedy.join(" "),
                e.seconds,
                e.replay_steps
            ));
        }
        s.push_str(
            "(pnet acc: all three events right on the replayed transitions; majority: always guessing the most common \
             triple on the same ones)\n",
        );
        if !self.episodes.is_empty() && self.episodes.iter().all(|e| (e.mean_reward + 0.1).abs() < 5e-4) {
            s.push_str(
                "(reward -0.100 everywhere: at one decimal a probability counts as right only below 0.05 or from 0.95, \
                 and a young Pnet's are in between, so every step scores g(0) = -0.1)\n",
            );
        }
        s
    }

    /// Per robot: its steps, what the replay service stored of them, the versions it acted with.
    fn render_robots(&self) -> String {
        let mut s = String::new();
        s.push_str(
            "robot                     steps  stored in replay  content  steps/s  versions acted with  final version\n",
        );
        for a in &self.actors {
            let versions: Vec<String> = a.versions.iter().map(u64::to_string).collect();
            s.push_str(&format!(
                "{:<24}  {:>5}  {:>16}  {:>7}  {:>7.1}  {:>19}  {:>13}\n",
                format!("{}/{}", a.site, a.robot),
                a.steps,
                self.stored(&a.site, &a.robot),
                if self.content_matches(a) { "same" } else { "DIFFERS" },
                a.steps_per_second,
                if versions.is_empty() { "-".into() } else { versions.join(",") },
                a.final_version
            ));
        }
        s
    }

    /// The replay service's counts, what was refused, and the two checks.
    fn render_totals(&self) -> String {
        let mut s = String::new();
        let newest = self.newest_version();
        let on_newest = self.actors.iter().filter(|a| a.final_version == newest).count();
        s.push_str(&format!(
            "\nreplay: {} steps stored, {} duplicates dropped, {} refused ({} beyond a robot's window)\n",
            self.replay.total_stored(),
            self.replay.robots.iter().map(|r| r.duplicates).sum::<u64>(),
            self.replay.refused,
            self.replay.beyond_window
        ));
        s.push_str(&format!(
            "refused elsewhere: {} sample requests (replay), {} weights and acknowledgements (robots), {} episode reports (launcher)\n",
            self.replay.refused_requests,
            self.actors.iter().map(|a| a.refused).sum::<u64>(),
            self.refused_reports
        ));
        s.push_str(&format!(
            "{on_newest} of {} robots ended on the newest weights (version {newest})\n",
            self.actors.len()
        ));
        s.push_str(&format!(
            "every step stored exactly once (content compared): {}\n",
            if self.every_step_stored_once() { "yes" } else { "NO" }
        ));
        s
    }
}

/// A ratio to three places, or `-` where there is none (a phase without Pnet).
pub(crate) fn three_places(x: Option<f32>) -> String {
    x.map_or("-".to_string(), |a| format!("{a:.3}"))
}
