//! The human evaluators' judgement (paper 5.3 and 6.2, DESIGN 8): for a state,
//! the action people judged appropriate. It reads the hidden state of the
//! people in view at the state's last frame (where they are, whether they look
//! at the robot, what they are doing, whether they are leaving); it is written
//! into test sets and never shown to the nets.
//!
//! | situation (people in view, within sensing range) | label |
//! | --- | --- |
//! | nobody; or everyone busy (phone, camera, talking and not looking) or leaving | W |
//! | someone in front of the robot (<= 1.5 m) and looking at it | HS |
//! | someone in front not looking, or someone further away looking at it | LTH |
//! | someone further away (> 1.5 m), not looking | H |
//!
//! With several people, the most engaging situation decides (HS, then LTH, then H).

use super::camera::Camera;
use super::person::{Activity, Facing, Intent, PersonPose};
use super::render::FrameView;
use super::response::{zone, Zone, SENSE_RANGE_M};
use hri_common::Action;

/// The action a human evaluator would judge appropriate for a state whose last frame is `view`.
pub fn evaluator_label(view: &FrameView) -> Action {
    let mut best = Action::Wait;
    for p in &view.people {
        let label = person_label(view, p);
        if rank(label) > rank(best) {
            best = label;
        }
    }
    best
}

/// The label one person alone calls for.
pub fn person_label(view: &FrameView, p: &PersonPose) -> Action {
    let d = p.distance();
    if d > SENSE_RANGE_M || !Camera::in_view(p.bearing(), view.head.yaw) {
        return Action::Wait;
    }
    let looking = p.facing == Facing::Robot;
    let busy = match p.activity {
        Activity::Camera => true,
        Activity::Phone | Activity::Talking => !looking,
        Activity::Free => false,
    };
    if busy || p.intent == Intent::Leaving {
        return Action::Wait;
    }
    match (zone(d), looking) {
        (Zone::Near, true) => Action::Handshake,
        (Zone::Near, false) | (_, true) => Action::LookTowardsHuman,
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
