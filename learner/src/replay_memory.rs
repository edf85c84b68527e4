//! Replay memory M: where transitions wait to be replayed.
//!
//! The learning phase only needs [`ReplayMemory::sample_minibuffer`]; the
//! in-memory [`InMemoryReplay`] serves offline training and tests, and the
//! replay service will implement the same trait over the network.
//!
//! A stored step holds s(t), a(t), e(t+1) and the terminal flag; its next
//! state is the state of the step that follows it in the same episode. A step
//! whose successor is not (yet) stored is not sampled unless it is terminal.

use crate::error::{LearnerError, Result};
use hri_common::{Action, Events, State, Step};
use rand::seq::index::sample;
use rand::RngCore;
use std::collections::{HashMap, VecDeque};
use std::sync::Arc;

/// Identifies a step: its stream (one robot of the fleet; 0 for a dataset),
/// its episode, and its index in the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct StepKey {
    pub stream: u32,
    pub episode: u32,
    pub index: u32,
}

/// One replayable transition (s, a, e, terminal, s').
#[derive(Debug, Clone)]
pub struct Transition {
    pub key: StepKey,
    pub state: Arc<State>,
    pub action: Action,
    pub events: Events,
    pub terminal: bool,
    /// s(t+1); `None` only for terminal transitions, whose target ignores it.
    pub next_state: Option<Arc<State>>,
}

impl Transition {
    /// The state a backend evaluates the target net on: s(t+1), or for a
    /// terminal transition (whose target ignores it) its own state, so that
    /// every row of a minibatch has a state of the right size.
    pub fn target_input(&self) -> Result<&State> {
        match (&self.next_state, self.terminal) {
            (Some(next), _) => Ok(next.as_ref()),
            (None, true) => Ok(self.state.as_ref()),
            (None, false) => {
                Err(LearnerError::Replay(format!("transition {:?} is not terminal but has no next state", self.key)))
            }
        }
    }
}

/// Anything the learning phase can sample minibuffers from.
pub trait ReplayMemory {
    /// Transitions that can be sampled now.
    fn sampleable(&self) -> usize;

    /// Up to `n` distinct transitions, uniformly without replacement.
    fn sample_minibuffer(&self, n: usize, rng: &mut dyn RngCore) -> Result<Vec<Transition>>;
}

struct Stored {
    key: StepKey,
    state: Arc<State>,
    action: Action,
    events: Events,
    terminal: bool,
}

/// Replay memory in this process, with a capacity and FIFO eviction.
pub struct InMemoryReplay {
    capacity: usize,
    steps: VecDeque<Stored>,
    /// Sequence number of `steps[0]`; `by_key` maps to sequence numbers.
    first_seq: u64,
    by_key: HashMap<StepKey, u64>,
    evicted: u64,
}

impl InMemoryReplay {
    pub fn new(capacity: usize) -> InMemoryReplay {
        InMemoryReplay {
            capacity: capacity.max(1),
            steps: VecDeque::new(),
            first_seq: 0,
            by_key: HashMap::new(),
            evicted: 0,
        }
    }

    /// A memory holding all of `steps` (capacity = their number).
    pub fn from_steps(steps: impl IntoIterator<Item = Step>) -> Result<InMemoryReplay> {
        let steps: Vec<Step> = steps.into_iter().collect();
        let mut m = InMemoryReplay::new(steps.len());
        for s in steps {
            m.insert(s)?;
        }
        Ok(m)
    }

    /// Stores a step of stream 0 (a dataset); see [`InMemoryReplay::insert_from`].
    pub fn insert(&mut self, step: Step) -> Result<()> {
        self.insert_from(0, step)
    }

    /// Stores a step of `stream` (one robot); a step already stored is
    /// refused. The oldest step is evicted when the memory is full.
    pub fn insert_from(&mut self, stream: u32, step: Step) -> Result<()> {
        let key = StepKey { stream, episode: step.episode, index: step.index };
        if self.by_key.contains_key(&key) {
            return Err(LearnerError::Replay(format!(
                "step {} of episode {} of stream {stream} is already stored",
                key.index, key.episode
            )));
        }
        if self.steps.len() == self.capacity {
            let old = self.steps.pop_front().expect("capacity >= 1");
            self.by_key.remove(&old.key);
            self.first_seq += 1;
            self.evicted += 1;
        }
        let seq = self.first_seq + self.steps.len() as u64;
        self.by_key.insert(key, seq);
        self.steps.push_back(Stored {
            key,
            state: Arc::new(step.state),
            action: step.action,
            events: step.events,
            terminal: step.terminal,
        });
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.steps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    pub fn evicted(&self) -> u64 {
        self.evicted
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Whether a step is in memory now.
    pub fn contains(&self, key: StepKey) -> bool {
        self.by_key.contains_key(&key)
    }

    fn successor(&self, key: StepKey) -> Option<&Stored> {
        let next = StepKey { index: key.index.checked_add(1)?, ..key };
        self.by_key.get(&next).map(|&seq| &self.steps[(seq - self.first_seq) as usize])
    }

    /// Positions of the steps that can be sampled: terminal, or with a stored successor.
    fn eligible(&self) -> Vec<usize> {
        (0..self.steps.len())
            .filter(|&i| self.steps[i].terminal || self.successor(self.steps[i].key).is_some())
            .collect()
    }

    fn transition(&self, i: usize) -> Transition {
        let s = &self.steps[i];
        Transition {
            key: s.key,
            state: s.state.clone(),
            action: s.action,
            events: s.events,
            terminal: s.terminal,
            next_state: if s.terminal { None } else { self.successor(s.key).map(|n| n.state.clone()) },
        }
    }
}

impl ReplayMemory for InMemoryReplay {
    fn sampleable(&self) -> usize {
        self.eligible().len()
    }

    fn sample_minibuffer(&self, n: usize, rng: &mut dyn RngCore) -> Result<Vec<Transition>> {
        let eligible = self.eligible();
        if eligible.is_empty() {
            return Err(LearnerError::Replay(
                "no transition can be sampled yet: the memory holds no step with a successor".into(),
            ));
        }
        let n = n.min(eligible.len());
        let mut picked = sample(rng, eligible.len(), n).into_vec();
        // Sorting makes the minibuffer independent of `sample`'s internal order;
        // the walk through it is shuffled by the caller.
        picked.sort_unstable();
        Ok(picked.into_iter().map(|i| self.transition(eligible[i])).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn step(episode: u32, index: u32, terminal: bool) -> Step {
        let mut state = State::blank(4);
        state.gray[0] = index as u8;
        Step { episode, index, state, action: Action::Wait, events: Events::default(), terminal, label: None }
    }

    #[test]
    fn links_each_step_to_its_successor_and_skips_unlinked_ones() {
        // Episode 0: steps 0, 1, 2 (terminal). Episode 1: steps 0, 1 (successor of 1 not yet arrived).
        let m = InMemoryReplay::from_steps([
            step(0, 0, false),
            step(0, 1, false),
            step(0, 2, true),
            step(1, 0, false),
            step(1, 1, false),
        ])
        .unwrap();
        assert_eq!(m.sampleable(), 4);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let all = m.sample_minibuffer(100, &mut rng).unwrap();
        assert_eq!(all.len(), 4);
        for t in &all {
            assert!(t.key != StepKey { stream: 0, episode: 1, index: 1 });
            match t.next_state.as_ref() {
                Some(next) => assert_eq!(next.gray[0] as u32, t.key.index + 1),
                None => assert!(t.terminal),
            }
        }
    }

    #[test]
    fn refuses_duplicates_and_evicts_oldest_first() {
        let mut m = InMemoryReplay::new(2);
        m.insert(step(0, 0, false)).unwrap();
        assert!(m.insert(step(0, 0, false)).is_err());
        m.insert(step(0, 1, false)).unwrap();
        m.insert(step(0, 2, true)).unwrap();
        assert_eq!((m.len(), m.evicted()), (2, 1));
        // step 0 is gone; 1 links to 2, 2 is terminal.
        assert_eq!(m.sampleable(), 2);
    }

    #[test]
    fn minibuffer_is_without_replacement() {
        let steps: Vec<Step> = (0..50).map(|i| step(0, i, i == 49)).collect();
        let m = InMemoryReplay::from_steps(steps).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let b = m.sample_minibuffer(30, &mut rng).unwrap();
        let mut keys: Vec<StepKey> = b.iter().map(|t| t.key).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), 30);
    }

    #[test]
    fn empty_memory_is_an_error_not_a_panic() {
        let m = InMemoryReplay::new(10);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        assert!(m.sample_minibuffer(5, &mut rng).is_err());
    }
}
