//! A toy scene: the smallest world in which the paper's method has something
//! to learn. It stands in for the simulated public place until that exists,
//! and gives the learning tests data whose right answer is known.
//!
//! Each step draws an independent scene. With probability `person_rate` a
//! person stands in view: a bright, near rectangle in the gray and depth frames
//! that drifts one pixel per frame; otherwise the frames hold only noise and
//! far background. The events of the next step follow fixed rules:
//!
//! | scene | action | handshake | eye contact | smile |
//! | --- | --- | --- | --- | --- |
//! | nobody | any | 0 | 0 | 0 |
//! | person | HS | 1 | 1 | 1 |
//! | person | W | 0 | 1 with p = 0.5 | 0 |
//! | person | LTH or H | 0 | 1 | 1 with p = 0.5 |
//!
//! So the events depend on a visible image feature and on the action; with a
//! person in view only HS has a fully predictable outcome, so an intrinsically
//! rewarded Qnet should come to prefer HS there, and is indifferent when
//! nobody is around. A Pnet that learned the rules predicts all three events
//! right for 30% + 70% x (1/4 + 3/4 x 1/2) = 74% of random-policy steps, while
//! always predicting the most frequent outcome (nothing) gets 39%.

use hri_common::{Action, Events, State, FRAMES_PER_STATE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A reproducible stream of toy scenes.
pub struct ToyScene {
    frame_size: usize,
    person_rate: f64,
    rng: ChaCha8Rng,
}

/// One drawn scene: its frames and whether a person is in it.
pub struct ToyObservation {
    pub state: State,
    pub person: bool,
}

impl ToyScene {
    /// Scenes of `frame_size` x `frame_size`, a person in 70% of them.
    pub fn new(frame_size: usize, seed: u64) -> ToyScene {
        ToyScene { frame_size, person_rate: 0.7, rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    pub fn frame_size(&self) -> usize {
        self.frame_size
    }

    /// Draws the next scene.
    pub fn observe(&mut self) -> ToyObservation {
        let n = self.frame_size;
        let mut state = State::blank(n);
        for v in state.gray.iter_mut() {
            *v = self.rng.random_range(0..60);
        }
        for v in state.depth.iter_mut() {
            *v = self.rng.random_range(200..=255);
        }
        let person = self.rng.random_bool(self.person_rate);
        if person {
            let (w, h) = ((n / 5).max(2), (n / 2).max(2));
            let x0 = self.rng.random_range(0..n - w - FRAMES_PER_STATE);
            let y0 = self.rng.random_range(0..n - h);
            let (gray, depth) = (self.rng.random_range(190..=235u8), self.rng.random_range(30..=80u8));
            for f in 0..FRAMES_PER_STATE {
                for y in y0..y0 + h {
                    for x in x0 + f..x0 + f + w {
                        let i = f * n * n + y * n + x;
                        state.gray[i] = gray + self.rng.random_range(0..20);
                        state.depth[i] = depth + self.rng.random_range(0..10);
                    }
                }
            }
        }
        ToyObservation { state, person }
    }

    /// The events that follow `action` in a scene (the table in the module docs).
    pub fn respond(&mut self, person: bool, action: Action) -> Events {
        toy_response(person, action, &mut self.rng)
    }
}

/// The toy scene's response rule (the table in the module docs), drawing from
/// `rng`: what the scene does and what the oracle forks.
pub fn toy_response(person: bool, action: Action, rng: &mut impl Rng) -> Events {
    if !person {
        return Events::default();
    }
    match action {
        Action::Handshake => Events { handshake: true, eye_contact: true, smile: true },
        Action::Wait => Events { handshake: false, eye_contact: rng.random_bool(0.5), smile: false },
        Action::LookTowardsHuman | Action::WaveHand => {
            Events { handshake: false, eye_contact: true, smile: rng.random_bool(0.5) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_person_is_bright_and_near_and_nobody_is_not() {
        let mut scene = ToyScene::new(100, 1);
        let mut seen = [false; 2];
        for _ in 0..20 {
            let obs = scene.observe();
            let bright = obs.state.gray.iter().filter(|&&v| v >= 190).count();
            let near = obs.state.depth.iter().filter(|&&v| v <= 90).count();
            if obs.person {
                assert!(bright > 8 * 20 * 50 / 2 && near > 8 * 20 * 50 / 2);
            } else {
                assert_eq!((bright, near), (0, 0));
            }
            seen[obs.person as usize] = true;
        }
        assert_eq!(seen, [true, true]);
    }

    #[test]
    fn responses_follow_the_table() {
        let mut scene = ToyScene::new(100, 2);
        for a in Action::ALL {
            assert_eq!(scene.respond(false, a), Events::default());
        }
        assert_eq!(scene.respond(true, Action::Handshake), Events { handshake: true, eye_contact: true, smile: true });
        for _ in 0..50 {
            let w = scene.respond(true, Action::Wait);
            assert!(!w.handshake && !w.smile);
            let l = scene.respond(true, Action::LookTowardsHuman);
            assert!(!l.handshake && l.eye_contact);
        }
    }
}
