//! The case of each state of a random-policy run, by what the label rests
//! on: one person standing at a distance, free or busy and how
//! ([`super::lone`]); everyone in view busy, and with what
//! ([`super::waits`]); or anything else, by its label. A label probe's
//! outputs split by these cases say which situation it cannot tell from
//! which (a free person from a talker, a phone, a back turned), where its
//! ROC area by label says only how much it reads.

use super::lone::{lone_case, LoneCase};
use super::waits::{kinds_name, wait_case};
use super::RandomRun;
use crate::place::evaluator::{counts_for_label, Busy};
use crate::place::SceneConfig;
use hri_common::Action;
use serde::{Deserialize, Serialize};

/// What one state's label rests on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum StateCase {
    /// Exactly one person counts, standing beyond the near zone.
    Lone(LoneCase),
    /// Labelled W with more than one person in view, or nobody, or a walker:
    /// what keeps those in view busy (the kinds of [`wait_case`]; empty: nobody),
    /// and whether any of them walks.
    Waiting(Vec<Busy>, Walking),
    /// Any other state, by its label, and whether anyone who counts walks.
    Other(Action, Walking),
}

/// Whether anyone who counts for a state's label walks (legs in a stride):
/// a walker's situation is drawn in motion, a standing one's in a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Walking {
    Nobody,
    Someone,
}

impl StateCase {
    /// The case of the state whose frames are `frames`, labelled `label`.
    pub fn of(frames: &[crate::place::render::FrameView], label: Action) -> StateCase {
        if let Some(lone) = lone_case(frames) {
            return StateCase::Lone(lone);
        }
        let walking = match frames.last() {
            Some(last) if last.people.iter().any(|p| counts_for_label(last, p) && p.stride.is_some()) => {
                Walking::Someone
            }
            _ => Walking::Nobody,
        };
        match (label, wait_case(frames)) {
            (Action::Wait, Some(kinds)) => StateCase::Waiting(kinds, walking),
            _ => StateCase::Other(label, walking),
        }
    }

    /// The evaluators' label of the case's states.
    pub fn label(&self) -> Action {
        match self {
            StateCase::Lone(c) => c.label(),
            StateCase::Waiting(..) => Action::Wait,
            StateCase::Other(a, _) => *a,
        }
    }

    /// What a reader sees in a table.
    pub fn name(&self) -> String {
        match self {
            StateCase::Lone(c) => format!("one person standing at 1.5-6 m: {}", c.name()),
            StateCase::Waiting(kinds, walking) => {
                format!("W, {}{}", kinds_name(kinds), walking.suffix())
            }
            StateCase::Other(a, walking) => format!("any other {} state{}", a.short_name(), walking.suffix()),
        }
    }
}

impl Walking {
    fn suffix(self) -> &'static str {
        match self {
            Walking::Nobody => "",
            Walking::Someone => ", someone walking",
        }
    }
}

/// The case of each of `steps` states of a random-policy run of `config`
/// from `seed`: the very states an environment of the same scene and seed
/// records, in order, each with its label.
pub fn state_cases(config: &SceneConfig, seed: u64, steps: usize) -> Vec<(Action, StateCase)> {
    let mut run = RandomRun::new(config, seed, steps);
    let mut out = Vec::with_capacity(steps);
    while let Some(action) = run.next_action() {
        let label = run.sim().label();
        out.push((label, StateCase::of(run.sim().frames(), label)));
        run.step(action);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::place::person::{Activity, Facing};
    use crate::place::render::FrameView;
    use crate::place::world::World;

    #[test]
    fn a_state_is_split_by_what_its_label_rests_on() {
        let mut world = World::new(SceneConfig::preset("reception").unwrap(), 1);
        let mut at = |x: f32, y: f32, activity: Activity, facing: Facing| world.standing_pose(x, y, activity, facing);
        let free = at(0.2, 3.0, Activity::Free, Facing::Side);
        let phone = at(0.4, 3.5, Activity::Phone, Facing::Down);
        let talker = at(-0.4, 4.0, Activity::Talking, Facing::Side);
        let case = |people: Vec<_>| {
            let frames = FrameView::still_state(people);
            let label = crate::place::evaluator::evaluator_label(&frames);
            let case = StateCase::of(&frames, label);
            assert_eq!(case.label(), label, "{case:?}");
            case
        };
        assert_eq!(case(vec![free]), StateCase::Lone(LoneCase::Free));
        assert_eq!(case(vec![phone]), StateCase::Lone(LoneCase::Busy(Busy::Phone)));
        assert_eq!(case(vec![phone, talker]), StateCase::Waiting(vec![Busy::Phone, Busy::Talking], Walking::Nobody));
        assert_eq!(case(vec![]), StateCase::Waiting(vec![], Walking::Nobody));
        assert_eq!(case(vec![free, phone]), StateCase::Other(Action::WaveHand, Walking::Nobody));
        let walker = crate::place::person::PersonPose { stride: Some(1.0), ..free };
        let case_of_walker = case(vec![walker]);
        assert_eq!(case_of_walker, StateCase::Other(Action::WaveHand, Walking::Someone));
        assert_eq!(case_of_walker.name(), "any other H state, someone walking");
        assert_eq!(StateCase::Waiting(vec![], Walking::Nobody).name(), "W, nobody in view");
        assert_eq!(StateCase::Lone(LoneCase::Busy(Busy::Talking)).name(), "one person standing at 1.5-6 m: talking");
    }

    #[test]
    fn the_cases_follow_the_states_an_environment_records() {
        let scene = SceneConfig::preset("cafeteria").unwrap();
        let cases = state_cases(&scene, 5, 40);
        let mut env = crate::place::SimEnvironment::new(scene, 198, 5);
        let (steps, _) =
            crate::record::collect(&mut env, &mut crate::policy::RandomPolicy::new(5), 40).expect("a random run");
        let labels: Vec<Option<Action>> = steps.iter().map(|s| s.label).collect();
        assert_eq!(labels, cases.iter().map(|(l, _)| Some(*l)).collect::<Vec<_>>());
        assert!(cases.iter().all(|(l, c)| c.label() == *l));
    }
}
