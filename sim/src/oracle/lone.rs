//! The states in which one person alone counts for the label and stands
//! beyond arm's reach and the near zone: whether they are free
//! and not looking (H), free and looking (LTH) or busy (W) is all the label
//! says of them, so this split tells which cue a predictor must read there
//! to say H: their gaze, what they do, or both.

use crate::place::evaluator::{busy_with, counts_for_label, looking, Busy};
use crate::place::person::Placed;
use crate::place::render::FrameView;
use crate::place::response::NEAR_M;
use hri_common::Action;
use serde::{Deserialize, Serialize};

/// The one person who counts, standing beyond the near zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum LoneCase {
    /// Free, not seen looking: H.
    Free,
    /// Free and seen looking: LTH.
    FreeLooking,
    /// Kept busy: W.
    Busy(Busy),
}

impl LoneCase {
    pub fn name(self) -> &'static str {
        match self {
            LoneCase::Free => "free, not looking",
            LoneCase::FreeLooking => "free, looking",
            LoneCase::Busy(b) => b.name(),
        }
    }

    /// The evaluators' label of such a state.
    pub fn label(self) -> Action {
        match self {
            LoneCase::Free => Action::WaveHand,
            LoneCase::FreeLooking => Action::LookTowardsHuman,
            LoneCase::Busy(_) => Action::Wait,
        }
    }
}

/// The case of a state's one person, or None unless exactly one person
/// counts for the label and they stand (no stride) beyond the near zone.
pub fn lone_case(frames: &[FrameView]) -> Option<LoneCase> {
    let last = frames.last()?;
    let mut counted = last.people.iter().filter(|p| counts_for_label(last, p));
    let (p, None) = (counted.next()?, counted.next()) else { return None };
    if p.stride.is_some() || p.distance() <= NEAR_M {
        return None;
    }
    let seen_looking = looking(frames, p.id);
    Some(match busy_with(p, seen_looking) {
        Some(b) => LoneCase::Busy(b),
        None if seen_looking => LoneCase::FreeLooking,
        None => LoneCase::Free,
    })
}

/// How many states of a run had each case (most frequent first).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LoneSplit {
    pub states: usize,
    pub rows: Vec<(LoneCase, usize)>,
}

impl LoneSplit {
    pub fn of(cases: impl IntoIterator<Item = LoneCase>) -> LoneSplit {
        let mut rows: Vec<(LoneCase, usize)> = Vec::new();
        let mut states = 0;
        for case in cases {
            states += 1;
            match rows.iter_mut().find(|(c, _)| *c == case) {
                Some((_, n)) => *n += 1,
                None => rows.push((case, 1)),
            }
        }
        rows.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        LoneSplit { states, rows }
    }

    /// The share of H among the states: what a predictor that sees the
    /// person but neither their gaze nor what they do can say.
    pub fn h_share(&self) -> f64 {
        self.share(|_| true)
    }

    /// The share of H among the states whose case `keep` admits.
    pub fn share(&self, keep: impl Fn(LoneCase) -> bool) -> f64 {
        let of = |f: &dyn Fn(LoneCase) -> bool| -> usize {
            self.rows.iter().filter(|(c, _)| keep(*c) && f(*c)).map(|(_, n)| n).sum()
        };
        of(&|c| c == LoneCase::Free) as f64 / of(&|_| true).max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::place::person::{Activity, Facing};
    use crate::place::world::World;

    #[test]
    fn one_person_standing_at_a_distance_is_split_by_gaze_and_activity() {
        let mut world = World::new(crate::place::SceneConfig::preset("reception").unwrap(), 1);
        let mut at = |x: f32, y: f32, activity: Activity, facing: Facing| world.standing_pose(x, y, activity, facing);
        let free = at(0.2, 3.0, Activity::Free, Facing::Side);
        let looking = at(0.2, 3.0, Activity::Free, Facing::Robot);
        let phone = at(0.2, 3.0, Activity::Phone, Facing::Down);
        let near = at(0.2, 1.2, Activity::Free, Facing::Side);
        let walking = crate::place::person::PersonPose { stride: Some(1.0), ..free };
        let behind = at(0.0, -2.0, Activity::Free, Facing::Side);
        assert_eq!(lone_case(&FrameView::still_state(vec![free])), Some(LoneCase::Free));
        assert_eq!(lone_case(&FrameView::still_state(vec![looking])), Some(LoneCase::FreeLooking));
        assert_eq!(lone_case(&FrameView::still_state(vec![phone])), Some(LoneCase::Busy(Busy::Phone)));
        // Somebody behind the camera does not count; a second person in view does.
        assert_eq!(lone_case(&FrameView::still_state(vec![free, behind])), Some(LoneCase::Free));
        assert_eq!(lone_case(&FrameView::still_state(vec![free, phone])), None);
        assert_eq!(lone_case(&FrameView::still_state(vec![near])), None);
        assert_eq!(lone_case(&FrameView::still_state(vec![walking])), None);
        assert_eq!(lone_case(&[]), None);
        // The case's label is the evaluators'.
        for p in [free, looking, phone] {
            let frames = FrameView::still_state(vec![p]);
            assert_eq!(lone_case(&frames).unwrap().label(), crate::place::evaluator::evaluator_label(&frames));
        }

        let split = LoneSplit::of([LoneCase::Free, LoneCase::Free, LoneCase::FreeLooking, LoneCase::Busy(Busy::Phone)]);
        assert_eq!((split.states, split.rows[0]), (4, (LoneCase::Free, 2)));
        assert!((split.h_share() - 0.5).abs() < 1e-12);
        // Knowing the gaze leaves free-looking out: 2 of 3; knowing the activity, 2 of 3.
        assert!((split.share(|c| c != LoneCase::FreeLooking) - 2.0 / 3.0).abs() < 1e-12);
        assert!((split.share(|c| !matches!(c, LoneCase::Busy(_))) - 2.0 / 3.0).abs() < 1e-12);
    }
}
