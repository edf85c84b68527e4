//! The vocabulary of one interaction step: the robot's four actions, the three
//! events the event detector reports, and the state (8 grayscale + 8 depth frames).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Frames per state and per modality (paper 4.4/4.5: the 8 most recent frames).
pub const FRAMES_PER_STATE: usize = 8;
/// Number of actions |A| (paper 4.1).
pub const NUM_ACTIONS: usize = 4;
/// Number of events J (paper 3, 4.2).
pub const NUM_EVENTS: usize = 3;

/// The robot's four greeting actions, indexed 0..3 as in the paper and MDQN.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Action {
    /// W: turn the head at random.
    Wait = 0,
    /// LTH: track the nearest detected person with the head.
    LookTowardsHuman = 1,
    /// H: look, wave the hand and say hello.
    WaveHand = 2,
    /// HS: raise the right arm for three seconds, waiting for a touch.
    Handshake = 3,
}

impl Action {
    pub const ALL: [Action; NUM_ACTIONS] =
        [Action::Wait, Action::LookTowardsHuman, Action::WaveHand, Action::Handshake];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The action with index `i`, or `None` when `i >= 4`.
    pub fn from_index(i: usize) -> Option<Action> {
        Self::ALL.get(i).copied()
    }

    /// The paper's short name: W, LTH, H, HS.
    pub fn short_name(self) -> &'static str {
        match self {
            Action::Wait => "W",
            Action::LookTowardsHuman => "LTH",
            Action::WaveHand => "H",
            Action::Handshake => "HS",
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

impl FromStr for Action {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "W" | "0" => Ok(Action::Wait),
            "LTH" | "1" => Ok(Action::LookTowardsHuman),
            "H" | "2" => Ok(Action::WaveHand),
            "HS" | "3" => Ok(Action::Handshake),
            other => Err(format!("unknown action {other:?}: expected one of W, LTH, H, HS (or 0..3)")),
        }
    }
}

/// The events e(t+1) of the next step: handshake (touch sensor), eye contact, smile.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Events {
    pub handshake: bool,
    pub eye_contact: bool,
    pub smile: bool,
}

impl Events {
    /// The events' names for people, in Pnet's order (paper 3: handshake,
    /// eye contact, smile).
    pub const NAMES: [&'static str; NUM_EVENTS] = ["handshake", "eye contact", "smile"];

    /// The events as the 0/1 vector Pnet predicts, in the order handshake, eye contact, smile.
    pub fn as_array(self) -> [f32; NUM_EVENTS] {
        [self.handshake as u8 as f32, self.eye_contact as u8 as f32, self.smile as u8 as f32]
    }

    pub fn from_array(a: [bool; NUM_EVENTS]) -> Events {
        Events { handshake: a[0], eye_contact: a[1], smile: a[2] }
    }

    pub fn to_bools(self) -> [bool; NUM_EVENTS] {
        [self.handshake, self.eye_contact, self.smile]
    }
}

/// One state s(t): `FRAMES_PER_STATE` grayscale and as many depth frames, each
/// `frame_size` x `frame_size`, row-major u8 planes, oldest frame first.
///
/// Depth is quantised to u8: 0 is nearest, 255 is the far limit (or no reading).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct State {
    pub frame_size: usize,
    /// `FRAMES_PER_STATE * frame_size * frame_size` bytes.
    pub gray: Vec<u8>,
    /// `FRAMES_PER_STATE * frame_size * frame_size` bytes.
    pub depth: Vec<u8>,
}

/// The two frame modalities of a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Modality {
    Gray,
    Depth,
}

impl Modality {
    pub const ALL: [Modality; 2] = [Modality::Gray, Modality::Depth];

    /// `gray` or `depth`: the modality's name in file names and messages.
    pub fn name(self) -> &'static str {
        match self {
            Modality::Gray => "gray",
            Modality::Depth => "depth",
        }
    }
}

impl State {
    /// The frames of one modality: `FRAMES_PER_STATE` planes, oldest first.
    pub fn frames(&self, modality: Modality) -> &[u8] {
        match modality {
            Modality::Gray => &self.gray,
            Modality::Depth => &self.depth,
        }
    }

    /// [`State::frames`], to write into.
    pub fn frames_mut(&mut self, modality: Modality) -> &mut [u8] {
        match modality {
            Modality::Gray => &mut self.gray,
            Modality::Depth => &mut self.depth,
        }
    }

    /// A black, far state: useful as a blank to draw into.
    pub fn blank(frame_size: usize) -> State {
        let n = FRAMES_PER_STATE * frame_size * frame_size;
        State { frame_size, gray: vec![0; n], depth: vec![255; n] }
    }

    /// Bytes of one modality of one state.
    pub fn plane_len(frame_size: usize) -> usize {
        FRAMES_PER_STATE * frame_size * frame_size
    }

    /// Frame `i` (0 = oldest) of the gray planes.
    pub fn gray_frame(&self, i: usize) -> &[u8] {
        let n = self.frame_size * self.frame_size;
        &self.gray[i * n..(i + 1) * n]
    }

    /// Frame `i` (0 = oldest) of the depth planes.
    pub fn depth_frame(&self, i: usize) -> &[u8] {
        let n = self.frame_size * self.frame_size;
        &self.depth[i * n..(i + 1) * n]
    }
}

/// One recorded interaction step t: the state s(t), the action a(t), the events
/// e(t+1) it led to, and whether step t+1 ends the episode. The next state s(t+1)
/// is the state of step t+1 of the same episode: it is never stored twice.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub episode: u32,
    /// Index of the step within its episode, from 0.
    pub index: u32,
    pub state: State,
    pub action: Action,
    pub events: Events,
    /// True when step t+1 is terminal: the Bellman target is then r alone.
    pub terminal: bool,
    /// For test sets: the action the human evaluator judged appropriate.
    pub label: Option<Action>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_names_round_trip() {
        for a in Action::ALL {
            assert_eq!(a.short_name().parse::<Action>().unwrap(), a);
            assert_eq!(Action::from_index(a.index()), Some(a));
        }
        assert!("X".parse::<Action>().is_err());
        assert_eq!(Action::from_index(4), None);
    }

    #[test]
    fn events_vector_order_is_handshake_eye_smile() {
        let e = Events { handshake: true, eye_contact: false, smile: true };
        assert_eq!(e.as_array(), [1.0, 0.0, 1.0]);
        assert_eq!(Events::from_array(e.to_bools()), e);
    }
}
