//! The replay service's memory: steps from every robot's outbox,
//! de-duplicated, linked to their successors, FIFO-evicted at a capacity,
//! with the acknowledgement state of each outbox.
//!
//! A stream is one robot's outbox (site, robot, outbox id). Within a stream a
//! step is identified by its sequence number and by (episode, step); a step
//! seen before under either is a duplicate: counted, not stored again, and
//! acknowledged again (the actor resends what it has not seen acknowledged).

use crate::replay_memory::{InMemoryReplay, ReplayMemory, StepKey, Transition};
use crate::Result;
use hri_common::fleet::{AckMessage, Frames, ReplayStats, RobotCounts, RobotId, StepMessage, TransitionMessage};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeSet, HashMap};

/// What became of a step offered to the store.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accepted {
    /// Stored now (it must reach the log before it is acknowledged).
    New,
    /// Stored before.
    Duplicate,
}

#[derive(Debug, Clone)]
struct Stream {
    robot: RobotId,
    outbox: u64,
    /// Every seq below this has been stored.
    next_expected: u64,
    /// Stored seqs above `next_expected` (arrived out of order).
    ahead: BTreeSet<u64>,
    stored: u64,
    duplicates: u64,
}

pub struct ReplayStore {
    memory: InMemoryReplay,
    streams: Vec<Stream>,
    by_outbox: HashMap<(RobotId, u64), u32>,
    refused: u64,
}

impl ReplayStore {
    pub fn new(capacity: usize) -> ReplayStore {
        ReplayStore {
            memory: InMemoryReplay::new(capacity),
            streams: Vec::new(),
            by_outbox: HashMap::new(),
            refused: 0,
        }
    }

    fn stream_of(&mut self, robot: &RobotId, outbox: u64) -> u32 {
        if let Some(&s) = self.by_outbox.get(&(robot.clone(), outbox)) {
            return s;
        }
        let id = self.streams.len() as u32;
        self.streams.push(Stream {
            robot: robot.clone(),
            outbox,
            next_expected: 0,
            ahead: BTreeSet::new(),
            stored: 0,
            duplicates: 0,
        });
        self.by_outbox.insert((robot.clone(), outbox), id);
        id
    }

    /// Offers a (validated) step; its frames move into memory, uncopied.
    pub fn accept(&mut self, m: StepMessage) -> Result<Accepted> {
        let id = self.stream_of(&m.robot, m.outbox);
        let key = StepKey { stream: id, episode: m.episode, index: m.step };
        let stream = &mut self.streams[id as usize];
        let seen = m.seq < stream.next_expected || stream.ahead.contains(&m.seq);
        if seen || self.memory.contains(key) {
            stream.duplicates += 1;
            if !seen {
                mark_received(stream, m.seq);
            }
            return Ok(Accepted::Duplicate);
        }
        let seq = m.seq;
        self.memory.insert_from(id, m.into_step())?;
        let stream = &mut self.streams[id as usize];
        stream.stored += 1;
        mark_received(stream, seq);
        Ok(Accepted::New)
    }

    /// Steps in memory now (cheap: no scan for sampleable ones).
    pub fn in_memory(&self) -> u64 {
        self.memory.len() as u64
    }

    /// Every outbox the store has steps from.
    pub fn outboxes(&self) -> impl Iterator<Item = (RobotId, u64)> + '_ {
        self.streams.iter().map(|s| (s.robot.clone(), s.outbox))
    }

    /// A message was refused before it reached the store.
    pub fn note_refused(&mut self) {
        self.refused += 1;
    }

    /// The acknowledgement for a robot's outbox (nothing stored: 0).
    pub fn ack(&self, robot: &RobotId, outbox: u64) -> AckMessage {
        let next_expected =
            self.by_outbox.get(&(robot.clone(), outbox)).map_or(0, |&s| self.streams[s as usize].next_expected);
        AckMessage { outbox, next_expected }
    }

    pub fn stats(&self, shard: &str) -> ReplayStats {
        ReplayStats {
            shard: shard.to_string(),
            capacity: self.memory.capacity() as u64,
            in_memory: self.memory.len() as u64,
            sampleable: self.memory.sampleable() as u64,
            evicted: self.memory.evicted(),
            refused: self.refused,
            robots: self
                .streams
                .iter()
                .map(|s| RobotCounts {
                    robot: s.robot.clone(),
                    outbox: s.outbox,
                    stored: s.stored,
                    duplicates: s.duplicates,
                    next_expected: s.next_expected,
                })
                .collect(),
        }
    }

    /// A minibuffer of up to `count` linked transitions, drawn with `seed`.
    pub fn sample(&self, count: usize, seed: u64) -> Result<Vec<Transition>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.memory.sample_minibuffer(count, &mut rng)
    }

    /// The robot a transition came from.
    pub fn robot_of(&self, t: &Transition) -> RobotId {
        self.streams[t.key.stream as usize].robot.clone()
    }

    /// A transition as it travels.
    pub fn to_message(&self, t: &Transition) -> TransitionMessage {
        transition_message(t, self.robot_of(t))
    }
}

/// A transition as it travels, from `robot`.
pub fn transition_message(t: &Transition, robot: RobotId) -> TransitionMessage {
    TransitionMessage {
        robot,
        episode: t.key.episode,
        step: t.key.index,
        state: Frames::from_state(&t.state),
        action: t.action.index() as u8,
        events: t.events.to_bools(),
        terminal: t.terminal,
        next_state: t.next_state.as_deref().map(Frames::from_state),
    }
}

fn mark_received(stream: &mut Stream, seq: u64) {
    stream.ahead.insert(seq);
    while stream.ahead.remove(&stream.next_expected) {
        stream.next_expected += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_common::fleet::ChoiceInfo;
    use hri_common::{Action, Events, State, Step};

    fn message(robot: &RobotId, outbox: u64, seq: u64, episode: u32, step: u32, terminal: bool) -> StepMessage {
        let mut state = State::blank(4);
        state.gray[0] = step as u8;
        let s = Step {
            episode,
            index: step,
            state,
            action: Action::Wait,
            events: Events::default(),
            terminal,
            label: None,
        };
        StepMessage::new(
            robot.clone(),
            outbox,
            seq,
            &s,
            ChoiceInfo { greedy: false, epsilon: 1.0, policy_version: 0 },
            0,
        )
    }

    #[test]
    fn duplicates_are_counted_and_acks_cover_only_contiguous_steps() {
        let r = RobotId::new("site", "r1").unwrap();
        let mut store = ReplayStore::new(100);
        assert_eq!(store.accept(message(&r, 7, 0, 0, 0, false)).unwrap(), Accepted::New);
        assert_eq!(store.accept(message(&r, 7, 2, 0, 2, true)).unwrap(), Accepted::New);
        assert_eq!(store.ack(&r, 7).next_expected, 1, "seq 1 is missing");
        assert_eq!(store.accept(message(&r, 7, 0, 0, 0, false)).unwrap(), Accepted::Duplicate);
        assert_eq!(store.accept(message(&r, 7, 1, 0, 1, false)).unwrap(), Accepted::New);
        assert_eq!(store.ack(&r, 7).next_expected, 3);
        assert_eq!(store.accept(message(&r, 7, 2, 0, 2, true)).unwrap(), Accepted::Duplicate);
        let stats = store.stats("main");
        assert_eq!(
            (stats.in_memory, stats.sampleable, stats.robots[0].stored, stats.robots[0].duplicates),
            (3, 3, 3, 2)
        );
        // A fresh outbox of the same robot is another stream: its episode 0 does not collide.
        assert_eq!(store.accept(message(&r, 8, 0, 0, 0, false)).unwrap(), Accepted::New);
        assert_eq!((store.ack(&r, 8).next_expected, store.ack(&r, 7).next_expected), (1, 3));
    }

    #[test]
    fn samples_link_successors_within_a_stream_and_name_the_robot() {
        let (a, b) = (RobotId::new("s1", "a").unwrap(), RobotId::new("s2", "b").unwrap());
        let mut store = ReplayStore::new(100);
        for (robot, outbox) in [(&a, 1), (&b, 2)] {
            for i in 0..3u32 {
                store.accept(message(robot, outbox, i as u64, 0, i, false)).unwrap();
            }
        }
        // Step 2 of each has no successor yet: 2 sampleable per robot.
        let picked = store.sample(100, 5).unwrap();
        assert_eq!(picked.len(), 4);
        for t in &picked {
            let m = store.to_message(t);
            assert_eq!(m.next_state.unwrap().gray[0] as u32, m.step + 1);
            assert!(m.robot == a || m.robot == b);
        }
        assert_eq!(
            store.sample(100, 5).unwrap().iter().map(|t| t.key).collect::<Vec<_>>(),
            picked.iter().map(|t| t.key).collect::<Vec<_>>()
        );
    }
}
