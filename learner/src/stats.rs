//! What one learning phase did, for logs, the caller and the report.

use hri_common::reward::correct_predictions;
use hri_common::{Action, Events, NUM_ACTIONS, NUM_EVENTS};
use serde::{Deserialize, Serialize};

/// Statistics of one episode's learning phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// 1-based number of the episode.
    pub episode: u64,
    pub minibatches: u64,
    pub transitions: u64,
    /// Mean BCE of Pnet's steps (before each step); `None` when Pnet is not trained (direct reward).
    pub pnet_loss: Option<f32>,
    /// Share of transitions whose three events the updated Pnet predicted all right.
    pub pnet_accuracy_all: Option<f32>,
    /// Per event: handshake, eye contact, smile.
    pub pnet_accuracy_per_event: Option<[f32; NUM_EVENTS]>,
    /// The majority guess on the same transitions: the share whose three
    /// events are the most common triple, what always guessing it scores
    /// (the bar `pnet_accuracy_all` has to pass to have learned anything).
    #[serde(default)]
    pub pnet_majority_all: Option<f32>,
    /// How often each action was the greedy one (argmax of Q(s, .) before
    /// the step) on the replayed states, W..HS, the gray stream then the depth.
    #[serde(default)]
    pub greedy_action_counts: [[u64; NUM_ACTIONS]; 2],
    /// Mean |B - Q(s, a)| before each step (unclipped), gray then depth.
    pub mean_abs_td_error: [f32; 2],
    /// Mean of max_a Q(s, a), gray then depth.
    pub mean_max_q: [f32; 2],
    pub mean_reward: f32,
    /// How often each reward value occurred, sorted by value.
    pub reward_histogram: Vec<RewardCount>,
    /// Which actions the replayed transitions had, W..HS.
    pub action_counts: [u64; NUM_ACTIONS],
    pub seconds: f64,
    /// The backend that ran the phase (`candle-cpu`, `tch-cpu-channels-last`, ...);
    /// a model resumed on another backend has several. `None` in histories
    /// written before this field existed.
    #[serde(default)]
    pub backend: Option<String>,
    /// Where Pnet's outputs of this episode were replayed from
    /// ([`crate::pnet_tape`]), as the caller names the recorder; `None` when
    /// the model trained its own Pnet (or none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pnet_tape: Option<String>,
}

impl EpisodeStats {
    /// An episode that replayed nothing: where tests and tools that write a
    /// history by hand start from.
    pub fn blank(episode: u64) -> EpisodeStats {
        StatsAccumulator::default().finish(episode, 0.0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardCount {
    pub reward: f32,
    pub count: u64,
}

/// Sums accumulated over an episode's minibatches.
#[derive(Debug, Default)]
pub(crate) struct StatsAccumulator {
    minibatches: u64,
    transitions: u64,
    pnet_loss_sum: f64,
    pnet_steps: u64,
    pnet_all_right: u64,
    pnet_event_right: [u64; NUM_EVENTS],
    pnet_predictions: u64,
    /// The transitions Pnet was scored on, by their event triple (bit j: event j).
    event_triples: [u64; 1 << NUM_EVENTS],
    greedy: [[u64; NUM_ACTIONS]; 2],
    td_sum: [f64; 2],
    max_q_sum: [f64; 2],
    q_count: [u64; 2],
    reward_sum: f64,
    rewards: Vec<RewardCount>,
    actions: [u64; NUM_ACTIONS],
}

impl StatsAccumulator {
    pub fn minibatch(&mut self, actions: &[Action], rewards: &[f32]) {
        self.minibatches += 1;
        self.transitions += actions.len() as u64;
        for a in actions {
            self.actions[a.index()] += 1;
        }
        for &r in rewards {
            self.reward_sum += r as f64;
            match self.rewards.iter_mut().find(|c| c.reward == r) {
                Some(c) => c.count += 1,
                None => self.rewards.push(RewardCount { reward: r, count: 1 }),
            }
        }
    }

    pub fn pnet(&mut self, loss: f32, predicted: &[[f32; NUM_EVENTS]], actual: &[Events]) {
        self.pnet_loss_sum += loss as f64;
        self.pnet_steps += 1;
        for (p, e) in predicted.iter().zip(actual) {
            self.pnet_predictions += 1;
            let triple: usize = e.to_bools().iter().enumerate().map(|(j, &on)| (on as usize) << j).sum();
            self.event_triples[triple] += 1;
            if correct_predictions(*p, *e) == NUM_EVENTS {
                self.pnet_all_right += 1;
            }
            for (j, (pj, ej)) in p.iter().zip(e.to_bools()).enumerate() {
                if (*pj >= 0.5) == ej {
                    self.pnet_event_right[j] += 1;
                }
            }
        }
    }

    pub fn qnet(&mut self, stream: usize, q: &[[f32; NUM_ACTIONS]], actions: &[Action], targets: &[f32]) {
        for ((qs, a), b) in q.iter().zip(actions).zip(targets) {
            self.td_sum[stream] += (b - qs[a.index()]).abs() as f64;
            self.max_q_sum[stream] += qs.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
            // The first of equal maxima, as the actor's argmax takes it.
            let greedy = (1..NUM_ACTIONS).fold(0, |best, i| if qs[i] > qs[best] { i } else { best });
            self.greedy[stream][greedy] += 1;
            self.q_count[stream] += 1;
        }
    }

    pub fn finish(mut self, episode: u64, seconds: f64) -> EpisodeStats {
        let mean = |s: f64, n: u64| if n == 0 { 0.0 } else { (s / n as f64) as f32 };
        self.rewards.sort_by(|a, b| a.reward.total_cmp(&b.reward));
        let pnet_trained = self.pnet_steps > 0;
        EpisodeStats {
            episode,
            minibatches: self.minibatches,
            transitions: self.transitions,
            pnet_loss: pnet_trained.then(|| mean(self.pnet_loss_sum, self.pnet_steps)),
            pnet_accuracy_all: pnet_trained.then(|| mean(self.pnet_all_right as f64, self.pnet_predictions)),
            pnet_accuracy_per_event: pnet_trained
                .then(|| self.pnet_event_right.map(|c| mean(c as f64, self.pnet_predictions))),
            pnet_majority_all: pnet_trained
                .then(|| mean(self.event_triples.iter().copied().max().unwrap_or(0) as f64, self.pnet_predictions)),
            greedy_action_counts: self.greedy,
            mean_abs_td_error: [0, 1].map(|s| mean(self.td_sum[s], self.q_count[s])),
            mean_max_q: [0, 1].map(|s| mean(self.max_q_sum[s], self.q_count[s])),
            mean_reward: mean(self.reward_sum, self.transitions),
            reward_histogram: self.rewards,
            action_counts: self.actions,
            seconds,
            backend: None,
            pnet_tape: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_majority_guess_and_the_greedy_actions_are_counted_on_the_same_transitions() {
        let none = Events::default();
        let hs = Events { handshake: true, ..none };
        let mut acc = StatsAccumulator::default();
        // Pnet right on the three quiet steps, wrong on the handshake: 0.75,
        // exactly what always guessing "nothing happens" scores.
        acc.pnet(0.5, &[[0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]], &[none, none, hs, none]);
        acc.qnet(0, &[[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 2.0], [0.5, 0.5, 0.0, 0.0]], &[Action::Wait; 3], &[0.0; 3]);
        acc.qnet(1, &[[3.0, 1.0, 0.0, 0.0]], &[Action::Wait], &[0.0]);
        let stats = acc.finish(1, 0.0);
        assert_eq!((stats.pnet_accuracy_all, stats.pnet_majority_all), (Some(0.75), Some(0.75)));
        // Equal maxima go to the first action, as the actor's argmax does.
        assert_eq!(stats.greedy_action_counts, [[1, 1, 0, 1], [1, 0, 0, 0]]);
        // Without a trained Pnet there is no majority to compare with.
        assert_eq!(StatsAccumulator::default().finish(1, 0.0).pnet_majority_all, None);
    }
}
