//! The simulated place without its camera: the hidden world stepped exactly
//! as [`super::SimEnvironment`] steps it (the same draws, episodes and
//! labels), but never rendered. The environment is this plus a renderer; the
//! oracle ([`crate::oracle`]) runs this alone, so that it visits the very
//! states an environment of the same scene and seed shows, at no rendering cost.

use super::detector;
use super::evaluator;
use super::render::FrameView;
use super::scene_config::SceneConfig;
use super::world::{HeadGoal, World, SECONDS_PER_STEP};
use hri_common::{Action, Events};

/// What one step of the hidden world gave.
#[derive(Debug, Clone, PartialEq)]
pub struct HiddenOutcome {
    /// e(t+1), read from the step's frames and the touch sensor.
    pub events: Events,
    /// True when the episode ends with this step.
    pub terminal: bool,
}

pub struct HiddenSim {
    world: World,
    steps_per_episode: usize,
    step_in_episode: usize,
    started: bool,
    frames: Vec<FrameView>,
}

impl HiddenSim {
    pub fn new(config: SceneConfig, seed: u64) -> HiddenSim {
        let steps_per_episode = config.episode.steps;
        HiddenSim {
            world: World::new(config, seed),
            steps_per_episode,
            step_in_episode: 0,
            started: false,
            frames: Vec::with_capacity(SECONDS_PER_STEP),
        }
    }

    pub fn config(&self) -> &SceneConfig {
        self.world.config()
    }

    /// The hidden world at this instant: between two steps, the state the
    /// robot decides on.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The frame views of the state last observed (the last step's 8 seconds).
    pub fn frames(&self) -> &[FrameView] {
        &self.frames
    }

    pub fn started(&self) -> bool {
        self.started
    }

    /// The evaluator's label of the state last observed.
    pub fn label(&self) -> Action {
        evaluator::evaluator_label(&self.frames)
    }

    /// Empties the place, lets it fill for the warm-up and observes the first state.
    pub fn reset(&mut self) {
        self.world.reset();
        self.step_in_episode = 0;
        self.started = true;
        run_seconds(&mut self.world, HeadGoal::Hold, &mut self.frames);
    }

    /// Executes `action` in the current state; the caller checks [`Self::started`].
    pub fn step(&mut self, action: Action) -> HiddenOutcome {
        let events = step_world(&mut self.world, action, &mut self.frames);
        self.step_in_episode += 1;
        let terminal = self.step_in_episode >= self.steps_per_episode;
        if terminal {
            self.started = false;
        }
        HiddenOutcome { events, terminal }
    }
}

/// One interaction step of `world`: the action starts (people respond and
/// change their minds), 8 seconds pass (their views into `frames`), the
/// detector reads the events. The one definition of a step, for the environment and for the
/// oracle's forks alike.
pub fn step_world(world: &mut World, action: Action, frames: &mut Vec<FrameView>) -> Events {
    let plan = world.begin_step(action);
    run_seconds(world, plan.head, frames);
    detector::detect_events(frames, plan.handshake_by.is_some())
}

/// Lets `SECONDS_PER_STEP` seconds pass with the head doing `goal`, keeping
/// each second's view.
fn run_seconds(world: &mut World, goal: HeadGoal, frames: &mut Vec<FrameView>) {
    frames.clear();
    for _ in 0..SECONDS_PER_STEP {
        world.tick(goal);
        frames.push(world.view());
    }
}
