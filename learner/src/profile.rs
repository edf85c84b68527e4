//! Where one learning phase's time went, part by part.
//!
//! The trainer times each call it makes into the replay memory and the
//! backend with a wall clock. On the CPU backends every call returns when its
//! work is done, so the parts add up to the phase; on CUDA a call may return
//! before its kernels finish, and the time shows up in the next call that
//! reads a result back.

use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Seconds spent in each part of one learning phase.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeProfile {
    /// Drawing the minibuffers from replay memory M.
    pub sample_s: f64,
    /// The target nets' forward passes, `max_a Q(s(t+1), a; θ̂)` ([`crate::target_cache`]).
    pub targets_s: f64,
    /// Copying each minibatch's states, actions and events into backend tensors.
    pub upload_s: f64,
    /// Pnet's SGD step: forward, backward and the weight update.
    pub pnet_step_s: f64,
    /// Pnet's forward pass after its step, which gives the rewards (Algorithm 1 line 20).
    pub pnet_predict_s: f64,
    /// Both Qnet streams' steps: forward, backward and RMSprop, gray then depth.
    pub qnet_step_s: [f64; 2],
    /// Everything else: rewards, Bellman targets, statistics, the Pnet tape.
    pub rest_s: f64,
    /// The whole phase.
    pub total_s: f64,
    /// Next states the target nets were evaluated on (each stream), against
    /// the transitions replayed: the plain loop evaluates one per transition.
    pub target_states: u64,
    pub transitions: u64,
}

impl EpisodeProfile {
    /// Runs `f`, adding its wall time to the part `part` picks.
    pub(crate) fn time<T>(&mut self, part: fn(&mut EpisodeProfile) -> &mut f64, f: impl FnOnce() -> T) -> T {
        let started = Instant::now();
        let r = f();
        *part(self) += started.elapsed().as_secs_f64();
        r
    }

    /// Closes the profile: `rest_s` is the phase's time that no part took.
    pub(crate) fn finish(&mut self, total_s: f64) {
        self.total_s = total_s;
        let parts = self.sample_s
            + self.targets_s
            + self.upload_s
            + self.pnet_step_s
            + self.pnet_predict_s
            + self.qnet_step_s.iter().sum::<f64>();
        self.rest_s = (total_s - parts).max(0.0);
    }

    /// `(name, seconds)` of every part, in the order of a minibatch's work.
    pub fn parts(&self) -> [(&'static str, f64); 8] {
        [
            ("sampling minibuffers", self.sample_s),
            ("target nets, forward", self.targets_s),
            ("minibatch upload", self.upload_s),
            ("Pnet step (forward, backward, SGD)", self.pnet_step_s),
            ("Pnet forward for the rewards", self.pnet_predict_s),
            ("Qnet gray step (forward, backward, RMSprop)", self.qnet_step_s[0]),
            ("Qnet depth step (forward, backward, RMSprop)", self.qnet_step_s[1]),
            ("rewards, Bellman targets, statistics", self.rest_s),
        ]
    }

    /// The profile as a table: each part's seconds, share of the phase and milliseconds per transition.
    pub fn table(&self) -> String {
        let per = |s: f64| if self.transitions == 0 { 0.0 } else { s * 1000.0 / self.transitions as f64 };
        let share = |s: f64| if self.total_s > 0.0 { 100.0 * s / self.total_s } else { 0.0 };
        let mut out = format!("{:<46} {:>9} {:>7} {:>14}\n", "part", "seconds", "share", "ms/transition");
        for (name, s) in self.parts() {
            out += &format!("{name:<46} {s:>9.2} {:>6.1}% {:>14.3}\n", share(s), per(s));
        }
        out += &format!("{:<46} {:>9.2} {:>6.1}% {:>14.3}\n", "whole phase", self.total_s, 100.0, per(self.total_s));
        out += &format!(
            "target-net evaluations: {} next states for {} transitions replayed ({:.2} per transition)\n",
            self.target_states,
            self.transitions,
            if self.transitions == 0 { 0.0 } else { self.target_states as f64 / self.transitions as f64 }
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rest_is_what_no_part_took_and_the_table_lists_every_part() {
        let mut p = EpisodeProfile {
            sample_s: 1.0,
            targets_s: 2.0,
            qnet_step_s: [3.0, 1.0],
            transitions: 1000,
            ..Default::default()
        };
        p.time(|p| &mut p.upload_s, || ());
        p.finish(10.0);
        assert!((p.rest_s - (10.0 - 7.0 - p.upload_s)).abs() < 1e-12);
        let table = p.table();
        for (name, _) in p.parts() {
            assert!(table.contains(name), "{name} missing from\n{table}");
        }
        // 3 s of gray step over 1,000 transitions: 3 ms each, 30% of the phase.
        assert!(
            table.lines().any(|l| l.starts_with("Qnet gray") && l.contains("30.0%") && l.ends_with("3.000")),
            "{table}"
        );
    }
}
