//! The environment an actor acts in, behind one trait: the toy scene, the
//! simulated public place ([`crate::place`]), recorded datasets played back as
//! if live, and a real robot over the robot protocol (`hri_actor::robot`,
//! docs/robot-protocol.md).
//!
//! The protocol is the paper's interaction step: the actor observes s(t),
//! chooses a(t), the environment executes it and reports the events e(t+1)
//! and whether the episode ended there. The next observation is the next
//! state s(t+1), which is also the state of the next step: it is never
//! produced twice.

pub mod playback;
pub mod toy;

use crate::policy::Choice;
use hri_common::fleet::RobotIoCounts;
use hri_common::{Action, Events, State};

/// What an environment shows the actor at step t.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    pub state: State,
    /// The human evaluator's label, where the environment knows it (test sets);
    /// never shown to the nets.
    pub label: Option<Action>,
}

/// What followed an action.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The action the robot executed: the chosen one, except in playback,
    /// where it is the recorded one.
    pub executed: Action,
    /// e(t+1).
    pub events: Events,
    /// True when the episode ends with this step (step t+1 is terminal).
    pub terminal: bool,
    /// s(t+1), unless the episode ended.
    pub next: Option<Observation>,
}

#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error(transparent)]
    Dataset(#[from] hri_common::dataset::DatasetError),
    #[error("{0}")]
    Protocol(String),
    /// Playback has no more recorded steps.
    #[error("the recording has no more steps")]
    Exhausted,
    /// The actor was asked to stop while the environment waited (a robot
    /// that does not answer): not a failure.
    #[error("stopped")]
    Stopped,
}

/// An environment the actor can act in.
pub trait Environment {
    /// Side of the square frames of its states.
    fn frame_size(&self) -> usize;

    /// Starts the next episode and returns its first observation.
    fn reset(&mut self) -> Result<Observation, EnvError>;

    /// Executes `action` in the current state (the last one observed).
    fn step(&mut self, action: Action) -> Result<Outcome, EnvError>;

    /// Told the policy's choice just before `step` (a robot passes its
    /// weights version on to its driver); most environments ignore it.
    fn choose(&mut self, _choice: &Choice) {}

    /// A real robot's reply counts (`--env robot`); None for the others.
    fn robot_io(&self) -> Option<RobotIoCounts> {
        None
    }
}
