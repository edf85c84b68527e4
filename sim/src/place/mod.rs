//! The simulated public place (docs/design.md §8): the environment the fleet is
//! developed, tested and evaluated on, since the paper's 14 days of real
//! interactions are not public.
//!
//! - [`scene_config`]: a place as a TOML file (presets in `sim/scenes/`);
//! - [`drawn`]: places drawn at random inside the presets' ranges;
//! - [`person`]: a person's position, trajectory, gaze, activity and hidden engagement;
//! - [`world`]: the crowd and the robot's head, second by second;
//! - [`hidden`]: the world stepped as the environment steps it, without rendering;
//! - [`response`]: the human response model (`docs/simulator.md`);
//! - [`camera`], [`background`], [`render`]: the frames the robot sees;
//! - [`detector`]: the event detector that reads them;
//! - [`evaluator`]: the human evaluators' label, from the hidden state.
//!
//! [`SimEnvironment`] puts them behind the actor's [`Environment`] trait.

pub mod background;
pub mod camera;
pub mod detector;
pub mod drawn;
pub mod evaluator;
pub mod hidden;
pub mod person;
pub mod render;
pub mod response;
pub mod scene_config;
pub mod world;

use crate::env::{EnvError, Environment, Observation, Outcome};
use hidden::HiddenSim;
use hri_common::{Action, State};
use render::{FrameView, Renderer};
pub use scene_config::{SceneConfig, SceneConfigError, PRESETS};
use world::World;

/// The simulated place as an actor's environment: states of 8 gray + 8 depth
/// frames, one per second, the events the detector finds in the next state,
/// the evaluator's label on every state. It is the hidden world
/// ([`HiddenSim`]) seen through a camera ([`Renderer`]).
pub struct SimEnvironment {
    hidden: HiddenSim,
    renderer: Renderer,
    frame_size: usize,
}

impl SimEnvironment {
    /// The place `config` seen at `frame_size`; the same seed gives the same
    /// frames and events, byte for byte, for the same actions.
    pub fn new(config: SceneConfig, frame_size: usize, seed: u64) -> SimEnvironment {
        let renderer = Renderer::new(&config, frame_size, seed);
        SimEnvironment { hidden: HiddenSim::new(config, seed), renderer, frame_size }
    }

    pub fn config(&self) -> &SceneConfig {
        self.hidden.config()
    }

    /// The hidden world, for tests and inspection; never shown to the nets.
    pub fn world(&self) -> &World {
        self.hidden.world()
    }

    /// The frames of the last state observed (its hidden truth, frame by frame).
    pub fn last_frames(&self) -> &[FrameView] {
        self.hidden.frames()
    }

    fn observe(&mut self) -> Observation {
        let state = self.render();
        Observation { state, label: Some(self.hidden.label()) }
    }

    /// Renders the kept frame views as a state. Private: each call draws sensor
    /// noise, so an extra call would change every later frame.
    fn render(&mut self) -> State {
        let mut state = State::blank(self.frame_size);
        let n = self.frame_size * self.frame_size;
        for (i, view) in self.hidden.frames().iter().enumerate() {
            self.renderer.render_frame(view, &mut state.gray[i * n..(i + 1) * n], &mut state.depth[i * n..(i + 1) * n]);
        }
        state
    }
}

impl Environment for SimEnvironment {
    fn frame_size(&self) -> usize {
        self.frame_size
    }

    fn reset(&mut self) -> Result<Observation, EnvError> {
        self.hidden.reset();
        Ok(self.observe())
    }

    fn step(&mut self, action: Action) -> Result<Outcome, EnvError> {
        if !self.hidden.started() {
            return Err(EnvError::Protocol("step before reset".into()));
        }
        let out = self.hidden.step(action);
        let next = if out.terminal { None } else { Some(self.observe()) };
        Ok(Outcome { executed: action, events: out.events, terminal: out.terminal, next })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::RandomPolicy;
    use crate::record::collect;

    fn run(preset: &str, seed: u64, steps: usize) -> Vec<hri_common::Step> {
        let mut config = SceneConfig::preset(preset).unwrap();
        config.episode.steps = 7;
        let mut env = SimEnvironment::new(config, 100, seed);
        collect(&mut env, &mut RandomPolicy::new(seed), steps).unwrap().0
    }

    #[test]
    fn the_same_seed_gives_the_same_frames_events_and_labels_byte_for_byte() {
        for preset in ["cafeteria", "common-room"] {
            let a = run(preset, 5, 16);
            assert_eq!(a, run(preset, 5, 16));
            let b = run(preset, 6, 16);
            assert_ne!(a[3].state.gray, b[3].state.gray);
            assert!(a.iter().all(|s| s.label.is_some()));
            // Episodes of the configured length: steps 6 and 13 end theirs.
            assert!(a[6].terminal && a[13].terminal && !a[7].terminal);
            assert_eq!((a[7].episode, a[7].index), (1, 0));
        }
    }

    #[test]
    fn wait_turns_the_head_and_the_view_moves() {
        let mut env = SimEnvironment::new(SceneConfig::preset("cafeteria").unwrap(), 100, 9);
        let first = env.reset().unwrap();
        let mut yaws = vec![env.world().head.yaw];
        let mut changed = 0;
        let mut last = first.state;
        for _ in 0..5 {
            let out = env.step(Action::Wait).unwrap();
            yaws.push(env.world().head.yaw);
            let next = out.next.unwrap().state;
            changed += (next.gray_frame(7) != last.gray_frame(7)) as usize;
            last = next;
        }
        assert!(yaws.windows(2).all(|w| w[0] != w[1]), "{yaws:?}");
        assert_eq!(changed, 5);
    }

    #[test]
    fn step_before_reset_is_refused() {
        let mut env = SimEnvironment::new(SceneConfig::preset("reception").unwrap(), 100, 1);
        assert!(matches!(env.step(Action::Wait), Err(EnvError::Protocol(_))));
    }
}
