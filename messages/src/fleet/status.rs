//! A robot's status, put by its actor about once a second for monitors
//! (`hri-monitor`): what it is doing now, without its frames. The frames
//! travel only in steps, which a monitor reads only when told to
//! (`hri-monitor --frames`).
//!
//! The shares of actions and events are counted over the robot's last
//! [`STATUS_WINDOW`] steps ([`RecentSteps`]), so a page shows what the robot
//! does now, not since it started.

use super::keys::RobotId;
use super::wire::{decode, encode, MessageKind, WireError};
use crate::{Action, Events, NUM_ACTIONS, NUM_EVENTS};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Steps the shares of a status count.
pub const STATUS_WINDOW: usize = 200;

/// How often an actor puts its status.
pub const STATUS_EVERY_MS: u64 = 1000;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotStatus {
    pub robot: RobotId,
    /// Steps taken since this actor process started.
    pub steps: u64,
    /// Steps per second since the previous status.
    pub steps_per_second: f32,
    /// Steps in the outbox that the replay service has not acknowledged.
    pub outbox_depth: u64,
    /// The weights version the robot acts with (0: none yet, random actions).
    pub version: u64,
    /// The epsilon of its last step.
    pub epsilon: f32,
    /// Steps counted by `actions` and `events`: the last [`STATUS_WINDOW`], or fewer.
    pub window: u32,
    /// Of those steps, how many took each action (W, LTH, H, HS).
    pub actions: [u32; NUM_ACTIONS],
    /// Of those steps, how many were followed by each event (handshake, eye contact, smile).
    pub events: [u32; NUM_EVENTS],
    /// When the actor put this, milliseconds since the Unix epoch (its clock).
    pub sent_ms: u64,
}

impl RobotStatus {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::RobotStatus, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<RobotStatus, WireError> {
        let s: RobotStatus = decode(bytes, MessageKind::RobotStatus)?;
        let invalid = |reason: String| Err(WireError::Invalid { kind: MessageKind::RobotStatus, reason });
        // The id came through serde, not RobotId::new: check it as a key segment.
        if RobotId::new(&s.robot.site, &s.robot.robot).is_err() {
            return invalid(format!("bad robot id {:?}", s.robot));
        }
        if s.window as usize > STATUS_WINDOW {
            return invalid(format!("a window of {} steps, over {STATUS_WINDOW}", s.window));
        }
        // Summed as u64: four u32 counts from a peer cannot overflow it.
        let actions: u64 = s.actions.iter().map(|&n| n as u64).sum();
        if actions != s.window as u64 || s.events.iter().any(|&e| e > s.window) {
            return invalid(format!("counts {:?} / {:?} do not fit a window of {}", s.actions, s.events, s.window));
        }
        if !(s.steps_per_second.is_finite() && s.steps_per_second >= 0.0) {
            return invalid(format!("steps per second {}", s.steps_per_second));
        }
        if !(0.0..=1.0).contains(&s.epsilon) {
            return invalid(format!("epsilon {}", s.epsilon));
        }
        Ok(s)
    }
}

/// The last [`STATUS_WINDOW`] steps' actions and events, counted as they come.
#[derive(Debug, Clone, Default)]
pub struct RecentSteps {
    steps: VecDeque<(Action, Events)>,
    actions: [u32; NUM_ACTIONS],
    events: [u32; NUM_EVENTS],
}

impl RecentSteps {
    pub fn push(&mut self, action: Action, events: Events) {
        if self.steps.len() == STATUS_WINDOW {
            let (a, e) = self.steps.pop_front().expect("a full window");
            self.count(a, e, false);
        }
        self.steps.push_back((action, events));
        self.count(action, events, true);
    }

    fn count(&mut self, action: Action, events: Events, add: bool) {
        let step = |n: &mut u32| if add { *n += 1 } else { *n -= 1 };
        step(&mut self.actions[action.index()]);
        for (n, happened) in self.events.iter_mut().zip(events.to_bools()) {
            if happened {
                step(n);
            }
        }
    }

    /// (steps counted, per action, per event).
    pub fn counts(&self) -> (u32, [u32; NUM_ACTIONS], [u32; NUM_EVENTS]) {
        (self.steps.len() as u32, self.actions, self.events)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(window: u32, actions: [u32; 4], events: [u32; 3]) -> RobotStatus {
        RobotStatus {
            robot: RobotId::new("cafeteria", "pepper-1").unwrap(),
            steps: 1234,
            steps_per_second: 9.5,
            outbox_depth: 3,
            version: 2,
            epsilon: 0.4,
            window,
            actions,
            events,
            sent_ms: 1_700_000_000_000,
        }
    }

    #[test]
    fn a_status_round_trips_and_impossible_counts_are_refused() {
        let s = status(10, [1, 2, 3, 4], [1, 5, 10]);
        assert_eq!(RobotStatus::from_bytes(&s.to_bytes()).unwrap(), s);
        for bad in [
            status(10, [1, 2, 3, 3], [0, 0, 0]),
            status(10, [1, 2, 3, 4], [11, 0, 0]),
            // Counts that would wrap a u32 sum to the window.
            status(10, [u32::MAX, 11, 0, 0], [0, 0, 0]),
            status(STATUS_WINDOW as u32 + 1, [STATUS_WINDOW as u32 + 1, 0, 0, 0], [0; 3]),
            RobotStatus { epsilon: 1.5, ..s.clone() },
            RobotStatus { steps_per_second: f32::NAN, ..s.clone() },
            RobotStatus { robot: RobotId { site: "a/b".into(), robot: "r".into() }, ..s.clone() },
        ] {
            assert!(RobotStatus::from_bytes(&bad.to_bytes()).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn recent_steps_count_the_last_window_only() {
        let mut recent = RecentSteps::default();
        let shake = Events { handshake: true, eye_contact: true, smile: false };
        for _ in 0..STATUS_WINDOW {
            recent.push(Action::Handshake, shake);
        }
        let w = STATUS_WINDOW as u32;
        assert_eq!(recent.counts(), (w, [0, 0, 0, w], [w, w, 0]));
        // Half a window of waiting pushes half the handshakes out.
        for _ in 0..STATUS_WINDOW / 2 {
            recent.push(Action::Wait, Events::default());
        }
        let half = w / 2;
        assert_eq!(recent.counts(), (w, [half, 0, 0, half], [half, half, 0]));
    }
}
