//! The event detector (paper 4.2): eye contact and a smile are events when a
//! face showing them is seen in any of the 8 frames of the next state; a
//! handshake when the touch sensor felt a hand during the HS action. It
//! reads what the camera shows (faces in the frame, near enough for a face
//! detector), not the people's intentions.

use super::camera::Camera;
use super::person::{Facing, PersonPose, Placed};
use super::render::FrameView;
use super::response::FACE_RANGE_M;
use hri_common::Events;

/// Whether `p`'s face is in the frame (whatever its size).
pub fn face_in_frame(view: &FrameView, p: &PersonPose) -> bool {
    Camera::sees(view.head, p.x, p.y, p.face_height())
}

/// Whether `p`'s face is in the frame and near enough to be detected.
pub fn face_detectable(view: &FrameView, p: &PersonPose) -> bool {
    p.distance() <= FACE_RANGE_M && face_in_frame(view, p)
}

/// The events e(t+1) of a step: from its frames, and the touch sensor.
pub fn detect_events(frames: &[FrameView], touched: bool) -> Events {
    let mut events = Events { handshake: touched, ..Events::default() };
    for view in frames {
        for p in &view.people {
            if !face_detectable(view, p) {
                continue;
            }
            let frontal = p.facing == Facing::Robot;
            events.eye_contact |= frontal;
            // OpenCV's smile cascade (haarcascade_smile) is searched inside
            // the faces its frontal-face cascade finds (paper 4.2: "OpenCV
            // based models"): a smile in profile, at a companion, is not one.
            events.smile |= p.smiling && frontal;
        }
    }
    events
}
