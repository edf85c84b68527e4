//! The toy scene as an [`Environment`]: episodes of a fixed number of steps.

use super::{EnvError, Environment, Observation, Outcome};
use crate::toy_scene::ToyScene;
use hri_common::Action;

pub struct ToyEnvironment {
    scene: ToyScene,
    episode_len: usize,
    step_in_episode: usize,
    person: Option<bool>,
}

impl ToyEnvironment {
    pub fn new(scene: ToyScene, episode_len: usize) -> ToyEnvironment {
        ToyEnvironment { scene, episode_len: episode_len.max(1), step_in_episode: 0, person: None }
    }

    fn observe(&mut self) -> Observation {
        let obs = self.scene.observe();
        self.person = Some(obs.person);
        Observation { state: obs.state, label: None }
    }
}

impl Environment for ToyEnvironment {
    fn frame_size(&self) -> usize {
        self.scene.frame_size()
    }

    fn reset(&mut self) -> Result<Observation, EnvError> {
        self.step_in_episode = 0;
        Ok(self.observe())
    }

    fn step(&mut self, action: Action) -> Result<Outcome, EnvError> {
        let person = self.person.take().ok_or_else(|| EnvError::Protocol("step before reset".into()))?;
        let events = self.scene.respond(person, action);
        self.step_in_episode += 1;
        let terminal = self.step_in_episode == self.episode_len;
        let next = if terminal { None } else { Some(self.observe()) };
        Ok(Outcome { executed: action, events, terminal, next })
    }
}
