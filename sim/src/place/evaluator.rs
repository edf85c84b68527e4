//! The human evaluators' judgement (paper 5.3 and 6.2, docs/design.md §8): for a state,
//! the action people judged appropriate. The paper's evaluators watched the 8
//! frames; this reads what those frames show, from the hidden state: who is
//! in view at the last frame, where they stand, what they are doing, whether
//! they are leaving, and whether they looked at the robot with their face in
//! the frame. It is written into test sets and never shown to the nets.
//!
//! | situation (people in view at the last frame, within 6 m) | label |
//! | --- | --- |
//! | nobody; or everyone busy (camera; phone or talking, not looking) or leaving | W |
//! | someone standing in front of the robot (within reach) and looking at it | HS |
//! | someone else within 1.5 m, or someone further away looking at it | LTH |
//! | someone further away (> 1.5 m), not looking | H |
//!
//! "Looking" is a face turned to the robot and inside the frame in the last
//! frame or in at least 2 of the 8. With several people, the most engaging
//! situation decides (HS, then LTH, then H).

use super::camera::Camera;
use super::detector::face_in_frame;
use super::person::{Activity, Facing, Intent, PersonPose, Placed};
use super::render::FrameView;
use super::response::{in_front_of_robot, zone, Zone, SENSE_RANGE_M};
use hri_common::Action;
use serde::{Deserialize, Serialize};

/// The action a human evaluator would judge appropriate for the state whose
/// frames are `frames` (oldest first; Wait for none).
pub fn evaluator_label(frames: &[FrameView]) -> Action {
    let Some(last) = frames.last() else { return Action::Wait };
    let mut best = Action::Wait;
    for p in &last.people {
        let label = person_label(last, p, looking(frames, p.id));
        if rank(label) > rank(best) {
            best = label;
        }
    }
    best
}

/// Whether person `id` is seen looking at the robot in `frames` (a state's,
/// oldest first): their face turned to it and inside the frame in the last
/// frame or in at least 2 of them. The one definition of looking: the
/// evaluator's label and the people's response to the robot both use it.
pub fn looking(frames: &[FrameView], id: u32) -> bool {
    let looked =
        |v: &FrameView| v.people.iter().any(|q| q.id == id && q.facing == Facing::Robot && face_in_frame(v, q));
    frames.last().is_some_and(|last| looked(last)) || frames.iter().filter(|v| looked(v)).count() >= 2
}

/// The label one person alone calls for, seen in `view`, `looking` at the robot or not.
pub fn person_label(view: &FrameView, p: &PersonPose, looking: bool) -> Action {
    if !counts_for_label(view, p) {
        return Action::Wait;
    }
    if busy_with(p, looking).is_some() {
        return Action::Wait;
    }
    let standing_in_front = p.stride.is_none() && in_front_of_robot(p.x, p.y);
    match (zone(p.distance()), looking) {
        (_, true) if standing_in_front => Action::Handshake,
        (Zone::Near, _) | (_, true) => Action::LookTowardsHuman,
        (_, false) => Action::WaveHand,
    }
}

/// What keeps a person from being addressed, by the evaluators' rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Busy {
    /// Going away (whatever they are doing).
    Leaving,
    /// A camera in front of the face.
    Camera,
    /// On the phone, not looking at the robot.
    Phone,
    /// Talking with their party, not looking at the robot.
    Talking,
}

impl Busy {
    pub fn name(self) -> &'static str {
        match self {
            Busy::Leaving => "leaving",
            Busy::Camera => "camera",
            Busy::Phone => "phone",
            Busy::Talking => "talking",
        }
    }
}

/// Why `p`, `looking` at the robot or not, calls for nothing; None when
/// they are free to be addressed.
pub fn busy_with(p: &PersonPose, looking: bool) -> Option<Busy> {
    if p.intent == Intent::Leaving {
        return Some(Busy::Leaving);
    }
    match p.activity {
        Activity::Camera => Some(Busy::Camera),
        Activity::Phone if !looking => Some(Busy::Phone),
        Activity::Talking if !looking => Some(Busy::Talking),
        _ => None,
    }
}

/// Whether `p` counts for the label in `view`: within the robot's 6 m and
/// inside the frame.
pub fn counts_for_label(view: &FrameView, p: &PersonPose) -> bool {
    p.distance() <= SENSE_RANGE_M && Camera::in_view(p.bearing(), view.head.yaw)
}

fn rank(a: Action) -> u8 {
    match a {
        Action::Wait => 0,
        Action::WaveHand => 1,
        Action::LookTowardsHuman => 2,
        Action::Handshake => 3,
    }
}
