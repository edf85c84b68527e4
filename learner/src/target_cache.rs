//! `max_a Q(s(t+1), a; θ̂)` of every transition drawn in one learning phase,
//! computed once per transition and in large batches.
//!
//! Why this is exact: the target nets θ̂ change only at a sync, which
//! Algorithm 1 makes between episodes (line 23), never inside a learning
//! phase. So within a phase a transition's target value is a constant of its
//! key, however often it is drawn (each of the paper's 10 minibuffers of 2,000
//! draws from the same memory: on the report's 13,938 steps a transition is
//! drawn about 1.4 times an episode), and however its minibatch is composed.
//! The plain loop evaluates the target net on every minibatch's 25 next
//! states; this computes each key's value once, when its minibuffer is drawn,
//! [`TARGET_BATCH`] next states at a time. The values equal the plain loop's
//! up to the f32 rounding of a batch of another size in the fully connected
//! layers (a unit test below holds them to 1e-6), and terminal transitions,
//! whose target ignores s(t+1), cost no forward pass at all.
//!
//! A cache lives for one learning phase: the trainer makes a new one per
//! episode, so a sync can never leave a stale value behind.

use crate::backend::LearnerBackend;
use crate::error::Result;
use crate::replay_memory::{StepKey, Transition};
use hri_common::model::Stream;
use hri_common::State;
use std::collections::{HashMap, HashSet};

/// Next states per target-net forward pass when a minibuffer's values are
/// computed: the minibatch's size. Measured at 198x198 with the training-step
/// bench and this constant changed (2026-12-24), batches of 100 were slower on both backends (tch 3.20 against 1.50
/// ms per transition for the target nets, candle 5.73 against 4.14): a
/// batch's layer outputs then no longer stay in the caches.
pub const TARGET_BATCH: usize = 25;

/// Target values by transition key, gray then depth, for one learning phase.
#[derive(Debug, Default)]
pub struct TargetCache {
    values: HashMap<StepKey, [f32; 2]>,
    /// Next states the target nets were evaluated on (per stream).
    evaluated: u64,
}

impl TargetCache {
    pub fn new() -> TargetCache {
        TargetCache::default()
    }

    /// Computes the values of the non-terminal transitions of `buffer` that
    /// are not known yet, both streams; returns how many it computed.
    pub fn fill<B: LearnerBackend + ?Sized>(&mut self, backend: &B, buffer: &[&Transition]) -> Result<usize> {
        let mut seen = HashSet::new();
        let missing: Vec<&Transition> = buffer
            .iter()
            .copied()
            .filter(|t| !t.terminal && !self.values.contains_key(&t.key) && seen.insert(t.key))
            .collect();
        for chunk in missing.chunks(TARGET_BATCH) {
            let next: Vec<&State> = chunk.iter().map(|t| t.target_input()).collect::<Result<_>>()?;
            let gray = backend.target_max_q(Stream::Gray, &next)?;
            let depth = backend.target_max_q(Stream::Depth, &next)?;
            for ((t, g), d) in chunk.iter().zip(gray).zip(depth) {
                self.values.insert(t.key, [g, d]);
            }
        }
        self.evaluated += missing.len() as u64;
        Ok(missing.len())
    }

    /// The values of `stream` for a minibatch: 0 for a terminal transition
    /// (its Bellman target is the reward alone). A non-terminal transition
    /// must have been [`TargetCache::fill`]ed.
    pub fn next_max(&self, stream: Stream, batch: &[&Transition]) -> Vec<f32> {
        let s = match stream {
            Stream::Gray => 0,
            Stream::Depth => 1,
        };
        batch
            .iter()
            .map(|t| if t.terminal { 0.0 } else { self.values.get(&t.key).expect("filled before its minibatch")[s] })
            .collect()
    }

    /// Next states the target nets were evaluated on so far (each stream).
    pub fn evaluated(&self) -> u64 {
        self.evaluated
    }

    /// Forgets every value (the count of evaluations stays): the plain loop,
    /// which evaluates each minibatch's next states afresh.
    pub fn forget(&mut self) {
        self.values.clear();
    }
}

/// Checks, on any backend, that the cached values are the plain loop's (the
/// target net evaluated on each minibatch's own next states) to 1e-6; the
/// candle test is below, the libtorch one beside its backend.
#[cfg(test)]
pub(crate) fn check_cached_targets_equal_the_plain_loop<B: LearnerBackend>(backend: &B, size: usize) {
    use crate::replay_memory::{InMemoryReplay, ReplayMemory};
    use hri_common::{Action, Events, Step};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    // 140 steps in two episodes, so the minibuffers hold terminals, and a
    // memory small enough that the second minibuffer repeats most of the first.
    let steps: Vec<Step> = (0..140u32)
        .map(|i| {
            let mut state = State::blank(size);
            rng.fill(state.gray.as_mut_slice());
            rng.fill(state.depth.as_mut_slice());
            let (episode, index) = (i / 70, i % 70);
            let action = Action::from_index(rng.random_range(0..4)).unwrap();
            let events = Events::default();
            Step { episode, index, state, action, events, terminal: index == 69, label: None }
        })
        .collect();
    let memory = InMemoryReplay::from_steps(steps).unwrap();
    let mut cache = TargetCache::new();
    let mut drawn = 0;
    let mut computed = 0;
    for _ in 0..2 {
        let buffer = memory.sample_minibuffer(120, &mut rng).unwrap();
        computed += cache.fill(backend, &buffer.iter().collect::<Vec<_>>()).unwrap();
        drawn += buffer.len();
        let plan = crate::trainer::minibatch_plan(buffer.len(), 25, &mut rand_chacha::ChaCha8Rng::seed_from_u64(2));
        for chunk in plan {
            let batch: Vec<&Transition> = chunk.iter().map(|&i| &buffer[i]).collect();
            let next: Vec<&State> = batch.iter().map(|t| t.target_input().unwrap()).collect();
            for stream in Stream::BOTH {
                let plain = backend.target_max_q(stream, &next).unwrap();
                let cached = cache.next_max(stream, &batch);
                for ((t, p), c) in batch.iter().zip(&plain).zip(&cached) {
                    if t.terminal {
                        assert_eq!(*c, 0.0);
                        continue;
                    }
                    let tolerance = 1e-6 * p.abs().max(1.0);
                    assert!((p - c).abs() <= tolerance, "{:?} {stream:?}: plain {p} cached {c}", t.key);
                }
            }
        }
    }
    // The saving is real: the repeats of the second minibuffer and the terminals were not evaluated again.
    assert!(computed < drawn - 40, "computed {computed} of {drawn} drawn");
    assert_eq!(cache.evaluated(), computed as u64);
}

#[cfg(test)]
mod tests {
    #[test]
    fn cached_target_values_equal_the_plain_loops_per_minibatch() {
        let backend = crate::backend::candle::CandleBackend::new(100, 3).unwrap();
        super::check_cached_targets_equal_the_plain_loop(&backend, 100);
    }
}
