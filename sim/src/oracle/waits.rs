//! What a W-labelled state shows: the evaluators call for no action when
//! nobody is in view or everyone in view is busy or leaving. This splits
//! those states by what keeps the people in view busy, so that a reader sees
//! which cue a predictor has to read to tell them from a state that calls
//! for an action (a talker in profile against a free person in profile, a
//! phone held at the chest, a back turned).

use crate::place::evaluator::{busy_with, counts_for_label, looking, Busy};
use crate::place::render::FrameView;
use serde::{Deserialize, Serialize};

/// What keeps the people in view of a W-labelled state busy: every kind
/// present, in [`Busy`]'s order; empty when nobody is in view. None for a
/// state in which someone in view is free to be addressed (not W).
pub fn wait_case(frames: &[FrameView]) -> Option<Vec<Busy>> {
    let Some(last) = frames.last() else { return Some(Vec::new()) };
    let mut kinds = Vec::new();
    for p in last.people.iter().filter(|p| counts_for_label(last, p)) {
        kinds.push(busy_with(p, looking(frames, p.id))?);
    }
    kinds.sort();
    kinds.dedup();
    Some(kinds)
}

/// One row of the split: the W-labelled states showing the same kinds of busy people.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaitRow {
    /// Empty: nobody in view.
    pub kinds: Vec<Busy>,
    pub states: usize,
}

impl WaitRow {
    pub fn name(&self) -> String {
        kinds_name(&self.kinds)
    }
}

/// What a reader sees of a W state's kinds of busy people ([`wait_case`]).
pub fn kinds_name(kinds: &[Busy]) -> String {
    if kinds.is_empty() {
        return "nobody in view".into();
    }
    kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(" + ")
}

/// The W-labelled states of a run, split by what the people in view do
/// (most frequent first).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WaitSplit {
    pub labelled_w: usize,
    pub rows: Vec<WaitRow>,
}

impl WaitSplit {
    /// From each W-labelled state's [`wait_case`].
    pub fn of<'a>(cases: impl IntoIterator<Item = &'a Vec<Busy>>) -> WaitSplit {
        let mut rows: Vec<WaitRow> = Vec::new();
        let mut labelled_w = 0;
        for kinds in cases {
            labelled_w += 1;
            match rows.iter_mut().find(|r| &r.kinds == kinds) {
                Some(r) => r.states += 1,
                None => rows.push(WaitRow { kinds: kinds.clone(), states: 1 }),
            }
        }
        rows.sort_by(|a, b| b.states.cmp(&a.states).then_with(|| a.kinds.cmp(&b.kinds)));
        WaitSplit { labelled_w, rows }
    }

    /// The share of the W-labelled states with a kind of busy person in view.
    pub fn share_with(&self, kind: Busy) -> f64 {
        let n: usize = self.rows.iter().filter(|r| r.kinds.contains(&kind)).map(|r| r.states).sum();
        n as f64 / self.labelled_w.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::place::person::{Activity, Facing, Intent};
    use crate::place::world::World;

    #[test]
    fn a_w_state_is_split_by_what_keeps_the_people_in_view_busy() {
        let mut world = World::new(crate::place::SceneConfig::preset("reception").unwrap(), 1);
        let mut at = |x: f32, y: f32, activity: Activity, facing: Facing| world.standing_pose(x, y, activity, facing);
        let talker = at(0.3, 3.0, Activity::Talking, Facing::Side);
        let phone = at(-0.3, 3.5, Activity::Phone, Facing::Down);
        let free = at(0.0, 4.0, Activity::Free, Facing::Side);
        let behind = at(0.0, -2.0, Activity::Free, Facing::Side);
        let far = at(0.0, 7.0, Activity::Free, Facing::Side);
        let leaving = crate::place::person::PersonPose { intent: Intent::Leaving, facing: Facing::Away, ..free };
        let looking_talker = crate::place::person::PersonPose { facing: Facing::Robot, ..talker };
        assert_eq!(wait_case(&[]), Some(vec![]));
        // Nobody counts who is behind the camera or beyond 6 m.
        assert_eq!(wait_case(&FrameView::still_state(vec![behind, far])), Some(vec![]));
        assert_eq!(wait_case(&FrameView::still_state(vec![talker])), Some(vec![Busy::Talking]));
        assert_eq!(
            wait_case(&FrameView::still_state(vec![phone, talker, leaving])),
            Some(vec![Busy::Leaving, Busy::Phone, Busy::Talking])
        );
        // A free person, or a talker who looks at the robot, calls for an action.
        assert_eq!(wait_case(&FrameView::still_state(vec![talker, free])), None);
        assert_eq!(wait_case(&FrameView::still_state(vec![looking_talker])), None);

        let cases = [vec![Busy::Talking], vec![], vec![Busy::Talking], vec![Busy::Phone, Busy::Talking]];
        let split = WaitSplit::of(&cases);
        assert_eq!(split.labelled_w, 4);
        assert_eq!(split.rows[0], WaitRow { kinds: vec![Busy::Talking], states: 2 });
        assert_eq!(split.rows.iter().map(|r| r.states).sum::<usize>(), 4);
        assert_eq!(split.rows[1].name(), "nobody in view");
        assert_eq!(split.rows[2].name(), "phone + talking");
        assert!((split.share_with(Busy::Talking) - 0.75).abs() < 1e-12);
        assert_eq!(split.share_with(Busy::Camera), 0.0);
    }
}
