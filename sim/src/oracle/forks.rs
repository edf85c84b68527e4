//! Forking a hidden world: from one state, run the next step many times per
//! action, each time with a fresh random stream, and count what followed.
//! The counts are all the oracle needs: every figure it prints is a
//! function of them.

use super::lone::LoneCase;
use super::refusals::HandshakeCase;
use crate::place::evaluator::Busy;
use crate::place::hidden::step_world;
use crate::place::world::World;
use crate::toy_scene::toy_response;
use hri_common::{Action, Events, NUM_ACTIONS, NUM_EVENTS};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The 2^3 joint outcomes of the three events, coded handshake = 1,
/// eye contact = 2, smile = 4.
pub const OUTCOMES: usize = 1 << NUM_EVENTS;

/// An outcome's code (see [`OUTCOMES`]).
pub fn outcome_code(e: Events) -> usize {
    e.to_bools().iter().enumerate().map(|(j, &b)| (b as usize) << j).sum()
}

/// The events of an outcome code.
pub fn outcome_events(code: usize) -> Events {
    Events::from_array(std::array::from_fn(|j| code >> j & 1 == 1))
}

/// A world that can say what one step of `action` would bring from its
/// current hidden state, drawing from the random stream `fork`, without
/// changing itself.
pub trait ForkableWorld {
    fn outcome(&self, action: Action, fork: u64) -> Events;
}

impl ForkableWorld for World {
    fn outcome(&self, action: Action, fork: u64) -> Events {
        let mut copy = self.fork(fork);
        let mut frames = Vec::with_capacity(hri_common::FRAMES_PER_STATE);
        step_world(&mut copy, action, &mut frames)
    }
}

/// The toy scene's hidden state: whether a person is in view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ToyWorld {
    pub person: bool,
}

impl ForkableWorld for ToyWorld {
    fn outcome(&self, action: Action, fork: u64) -> Events {
        toy_response(self.person, action, &mut ChaCha8Rng::seed_from_u64(fork))
    }
}

/// How often each joint outcome followed one action in one state, in two
/// halves of the forks: one half estimates the probabilities (what a perfect
/// predictor would say), the other scores them, and then the other way round.
/// Scoring on the forks that made the estimate would overrate every ceiling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActionForks {
    pub halves: [[u32; OUTCOMES]; 2],
}

impl ActionForks {
    pub fn forks(&self, half: usize) -> u32 {
        self.halves[half].iter().sum()
    }

    /// Both halves together.
    pub fn counts(&self) -> [u32; OUTCOMES] {
        std::array::from_fn(|c| self.halves[0][c] + self.halves[1][c])
    }

    /// Each event's probability estimated from `half`'s forks.
    pub fn event_probabilities_in(&self, half: usize) -> [f32; NUM_EVENTS] {
        event_probabilities(&self.halves[half])
    }

    /// Each event's probability from all forks.
    pub fn event_probabilities(&self) -> [f32; NUM_EVENTS] {
        event_probabilities(&self.counts())
    }
}

/// Each event's share of the outcomes counted in `counts`.
pub fn event_probabilities(counts: &[u32; OUTCOMES]) -> [f32; NUM_EVENTS] {
    let total: u32 = counts.iter().sum();
    std::array::from_fn(|j| {
        let with: u32 = (0..OUTCOMES).filter(|c| c >> j & 1 == 1).map(|c| counts[c]).sum();
        with as f32 / total.max(1) as f32
    })
}

/// One state of a run and what each action would have brought from it.
#[derive(Debug, Clone, PartialEq)]
pub struct StateForks {
    /// The evaluator's label of the state, where the world has one.
    pub label: Option<Action>,
    /// What the run itself did there, and what followed.
    pub taken: Action,
    pub events: Events,
    /// Indexed by action, W..HS.
    pub by_action: [ActionForks; NUM_ACTIONS],
    /// In an HS-labelled state of the simulated place, the case of the person
    /// HS would be offered to ([`super::refusals`]).
    pub hs_case: Option<HandshakeCase>,
    /// In a W-labelled state of the simulated place, what keeps the people
    /// in view busy ([`super::waits`]).
    pub w_case: Option<Vec<Busy>>,
    /// In a state of the simulated place in which one person alone counts
    /// and stands beyond the near zone, their case ([`super::lone`]).
    pub lone_case: Option<LoneCase>,
}

impl StateForks {
    /// Forks `world` `forks` times per action (even-numbered forks in one
    /// half, odd in the other). Fork k of every action draws from the same
    /// stream, so that actions are compared on the same luck.
    pub fn measure(
        world: &impl ForkableWorld,
        label: Option<Action>,
        taken: Action,
        events: Events,
        forks: usize,
        state_seed: u64,
    ) -> StateForks {
        let mut by_action = [ActionForks::default(); NUM_ACTIONS];
        for a in Action::ALL {
            for k in 0..forks {
                let fork = state_seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (k as u64).wrapping_add(1);
                let code = outcome_code(world.outcome(a, fork));
                by_action[a.index()].halves[k % 2][code] += 1;
            }
        }
        StateForks { label, taken, events, by_action, hs_case: None, w_case: None, lone_case: None }
    }

    pub fn of(&self, a: Action) -> &ActionForks {
        &self.by_action[a.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcome_codes_round_trip() {
        for c in 0..OUTCOMES {
            assert_eq!(outcome_code(outcome_events(c)), c);
        }
        assert_eq!(outcome_code(Events { handshake: true, eye_contact: false, smile: true }), 5);
    }

    #[test]
    fn forks_of_a_world_leave_it_unchanged_and_repeat_for_a_seed() {
        let config = crate::place::SceneConfig::preset("reception").unwrap();
        let mut world = World::new(config, 3);
        world.reset();
        let people = world.people.clone();
        let a = StateForks::measure(&world, None, Action::Wait, Events::default(), 16, 9);
        assert_eq!(world.people, people);
        assert_eq!(a, StateForks::measure(&world, None, Action::Wait, Events::default(), 16, 9));
        assert!(a.by_action.iter().all(|f| f.forks(0) == 8 && f.forks(1) == 8));
    }
}
