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
use super::person::{Activity, Facing, Intent, PersonPose};
use super::render::FrameView;
use super::response::{in_front_of_robot, zone, Zone, SENSE_RANGE_M};
use hri_common::Action;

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
    let d = p.distance();
    if d > SENSE_RANGE_M || !Camera::in_view(p.bearing(), view.head.yaw) {
        return Action::Wait;
    }
    let busy = match p.activity {
        Activity::Camera => true,
        Activity::Phone | Activity::Talking => !looking,
        Activity::Free => false,
    };
    if busy || p.intent == Intent::Leaving {
        return Action::Wait;
    }
    let standing_in_front = p.stride.is_none() && in_front_of_robot(p.x, p.y);
    match (zone(d), looking) {
        (_, true) if standing_in_front => Action::Handshake,
        (Zone::Near, _) | (_, true) => Action::LookTowardsHuman,
        (_, false) => Action::WaveHand,
    }
}

fn rank(a: Action) -> u8 {
    match a {
        Action::Wait => 0,
        Action::WaveHand => 1,
        Action::LookTowardsHuman => 2,
        Action::Handshake => 3,
    }
}
