//! Why a handshake offered in an HS-labelled state is taken or refused: the
//! person the robot would hold its hand out to, and what of them decides it.
//! The evaluator labels a state HS for a person standing in front who looks
//! at the robot; this splits those states by that person's case, with the
//! handshake rate after HS in each, so that a reader sees which refusals the
//! frames cannot show (a greeted person who stays, a habituated one).

use super::ceilings::CONFIDENT;
use super::forks::StateForks;
use crate::place::world::World;
use hri_common::Action;
use serde::{Deserialize, Serialize};

/// The case of the person HS would be offered to, in a state's hidden world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum HandshakeCase {
    /// Nobody the robot senses.
    Nobody,
    /// The robot would turn to someone the last frame does not show.
    OutOfView,
    /// Out of reach of the hand (not standing in front of the robot).
    OutOfReach,
    /// Going away (decided before the state's last frame or, in a world that
    /// decided it after the frames, not shown by them).
    Leaving,
    /// Shook the robot's hand before (paper 6.4).
    Greeted,
    /// Offered the hand in the step just before (habituation, 6.4).
    Habituated,
    /// Within reach, not looking at the robot when the step begins.
    NotLooking,
    /// None of the above: a fresh person in front, looking.
    Fresh,
}

impl HandshakeCase {
    pub const ALL: [HandshakeCase; 8] = [
        HandshakeCase::Fresh,
        HandshakeCase::Greeted,
        HandshakeCase::Habituated,
        HandshakeCase::Leaving,
        HandshakeCase::NotLooking,
        HandshakeCase::OutOfReach,
        HandshakeCase::OutOfView,
        HandshakeCase::Nobody,
    ];

    pub fn name(self) -> &'static str {
        match self {
            HandshakeCase::Nobody => "nobody sensed",
            HandshakeCase::OutOfView => "out of view",
            HandshakeCase::OutOfReach => "out of reach",
            HandshakeCase::Leaving => "leaving",
            HandshakeCase::Greeted => "greeted before",
            HandshakeCase::Habituated => "offered just before",
            HandshakeCase::NotLooking => "not looking",
            HandshakeCase::Fresh => "fresh, looking",
        }
    }

    /// The case of the person HS would be offered to in `world` (between two steps).
    pub fn of(world: &World) -> HandshakeCase {
        let Some(c) = world.handshake_context() else { return HandshakeCase::Nobody };
        if !c.in_view {
            HandshakeCase::OutOfView
        } else if c.leaving {
            HandshakeCase::Leaving
        } else if !c.in_reach {
            HandshakeCase::OutOfReach
        } else if c.greeted {
            HandshakeCase::Greeted
        } else if c.repeats > 0 {
            HandshakeCase::Habituated
        } else if !c.looking {
            HandshakeCase::NotLooking
        } else {
            HandshakeCase::Fresh
        }
    }
}

/// One row of the split: the HS-labelled states of one case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseRow {
    pub case: HandshakeCase,
    pub states: usize,
    /// The mean handshake probability after HS in those states (the forks').
    pub handshake_rate: f64,
    /// Those states whose handshake after HS is certain either way (within
    /// [`CONFIDENT`] of 0 or 1): the outcome a perfect predictor knows.
    pub certain: usize,
}

/// The HS-labelled states of a run, split by case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandshakeSplit {
    pub labelled_hs: usize,
    pub rows: Vec<CaseRow>,
}

impl HandshakeSplit {
    pub fn of(states: &[StateForks]) -> HandshakeSplit {
        let hs: Vec<&StateForks> = states.iter().filter(|s| s.label == Some(Action::Handshake)).collect();
        let rows = HandshakeCase::ALL
            .iter()
            .filter_map(|&case| {
                let of_case: Vec<f64> = hs
                    .iter()
                    .filter(|s| s.hs_case == Some(case))
                    .map(|s| s.of(Action::Handshake).event_probabilities()[0] as f64)
                    .collect();
                (!of_case.is_empty()).then(|| CaseRow {
                    case,
                    states: of_case.len(),
                    handshake_rate: of_case.iter().sum::<f64>() / of_case.len() as f64,
                    certain: of_case.iter().filter(|&&p| p < CONFIDENT as f64 || p >= 1.0 - CONFIDENT as f64).count(),
                })
            })
            .collect();
        HandshakeSplit { labelled_hs: hs.len(), rows }
    }

    /// The mean handshake rate after HS over the HS-labelled states.
    pub fn handshake_rate(&self) -> f64 {
        let n: usize = self.rows.iter().map(|r| r.states).sum();
        self.rows.iter().map(|r| r.handshake_rate * r.states as f64).sum::<f64>() / n.max(1) as f64
    }
}
