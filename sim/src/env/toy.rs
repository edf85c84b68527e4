//! The toy scene as an [`Environment`]: episodes of a fixed number of steps.

use super::{EnvError, Environment, Observation, Outcome};
use crate::toy_scene::ToyScene;
use hri_common::Action;

pub struct ToyEnvironment {
    scene: ToyScene,
    episode_len: usize,
    step_in_episode: usize,
    person: Option<bool>,
    /// Whether a person was in view, for every observation so far, in order.
    persons: Vec<bool>,
}

impl ToyEnvironment {
    pub fn new(scene: ToyScene, episode_len: usize) -> ToyEnvironment {
        ToyEnvironment { scene, episode_len: episode_len.max(1), step_in_episode: 0, person: None, persons: Vec::new() }
    }

    /// The hidden truth behind each observation so far (oldest first): whether a
    /// person was in view. For tests that judge a policy by it; never shown to the nets.
    pub fn persons_in_view(&self) -> &[bool] {
        &self.persons
    }

    fn observe(&mut self) -> Observation {
        let obs = self.scene.observe();
        self.person = Some(obs.person);
        self.persons.push(obs.person);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::RandomPolicy;
    use crate::record::collect;

    fn run(seed: u64) -> (Vec<hri_common::Step>, Vec<bool>) {
        let mut env = ToyEnvironment::new(ToyScene::new(100, seed), 3);
        let (steps, _) = collect(&mut env, &mut RandomPolicy::new(seed), 5).unwrap();
        (steps, env.persons_in_view()[..5].to_vec())
    }

    #[test]
    fn same_seed_same_steps_in_episodes_of_the_given_length() {
        let (a, pa) = run(4);
        let (b, pb) = run(4);
        assert_eq!((a.clone(), pa), (b, pb));
        assert_ne!(run(5).0, a);
        assert!(a[2].terminal && a[4].terminal && !a[3].terminal);
        assert_eq!((a[3].episode, a[3].index), (1, 0));
    }
}
