//! The robots' latest frames, for the page's `--frames` view only. Frames are
//! people in public places: the monitor reads steps (which carry them) only
//! when started with `--frames`, and on the secure profile the `monitor`
//! role may not read steps at all, so the router gives it none.

use hri_messages::fleet::StepMessage;
use hri_messages::FRAMES_PER_STATE;

/// A robot's newest grayscale frame (the last of its newest state's eight).
#[derive(Debug, Clone, PartialEq)]
pub struct LatestFrame {
    pub size: u32,
    pub gray: Vec<u8>,
}

impl LatestFrame {
    pub fn from_step(step: &StepMessage) -> LatestFrame {
        let n = (step.state.frame_size * step.state.frame_size) as usize;
        let last = (FRAMES_PER_STATE - 1) * n;
        LatestFrame { size: step.state.frame_size, gray: step.state.gray[last..last + n].to_vec() }
    }

    /// The frame as an 8-bit grayscale PNG.
    pub fn to_png(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, self.size, self.size);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("writing to a Vec cannot fail");
        writer.write_image_data(&self.gray).expect("the frame has size x size bytes");
        drop(writer);
        bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hri_messages::fleet::{ChoiceInfo, RobotId};
    use hri_messages::{Action, Events, State, Step};

    #[test]
    fn the_latest_frame_is_the_states_last_gray_frame_as_a_png() {
        let mut state = State::blank(4);
        let last = 7 * 16;
        state.gray[last] = 200;
        state.gray[0] = 9;
        let step = Step {
            episode: 0,
            index: 0,
            state,
            action: Action::Wait,
            events: Events::default(),
            terminal: false,
            label: None,
        };
        let info = ChoiceInfo { greedy: false, epsilon: 1.0, policy_version: 0 };
        let msg = StepMessage::new(RobotId::new("lab", "r").unwrap(), 1, 0, &step, info, 0);
        let frame = LatestFrame::from_step(&msg);
        assert_eq!((frame.size, frame.gray.len(), frame.gray[0]), (4, 16, 200));
        let png = frame.to_png();
        assert_eq!(&png[1..4], b"PNG");
    }
}
