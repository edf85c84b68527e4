//! The fleet's messages (docs/design.md §3-4). Each has a `to_bytes` and a
//! `from_bytes` that checks the header ([`super::wire`]) and then the
//! content: frame sizes that match the planes, actions and events in range,
//! ids that are valid key segments, finite numbers. A message that fails is
//! refused with the reason; nothing a peer sends can make a process panic.
//!
//! Frames travel as raw u8 planes (8 gray then 8 depth frames, each
//! frame_size x frame_size, row-major, oldest first; depth as the dataset
//! codes it: 0 nearest, 255 far or no reading). No compression: the sensor
//! noise makes frames nearly incompressible.

use super::keys::{check_id, RobotId};
use super::wire::{decode, encode, MessageKind, WireError};
use crate::{Action, Events, State, Step, FRAMES_PER_STATE, NUM_ACTIONS};
use serde::{Deserialize, Serialize};

/// The largest frame side anywhere in the fleet: on the wire, in a
/// dataset and in the learner's config (the nets take 100 and up). 16
/// frames of 1024x1024 as f32 are 64 MiB a state, beyond what a minibatch
/// of the learner can hold on a small machine.
pub const MAX_FRAME_SIZE: usize = 1024;

fn invalid(kind: MessageKind, reason: impl Into<String>) -> WireError {
    WireError::Invalid { kind, reason: reason.into() }
}

/// A state's planes as they travel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frames {
    pub frame_size: u32,
    pub gray: Vec<u8>,
    pub depth: Vec<u8>,
}

impl Frames {
    pub fn from_state(s: &State) -> Frames {
        Frames { frame_size: s.frame_size as u32, gray: s.gray.clone(), depth: s.depth.clone() }
    }

    pub fn into_state(self) -> State {
        State { frame_size: self.frame_size as usize, gray: self.gray, depth: self.depth }
    }

    fn check(&self, kind: MessageKind) -> Result<(), WireError> {
        let n = self.frame_size as usize;
        if !(1..=MAX_FRAME_SIZE).contains(&n) {
            return Err(invalid(kind, format!("frame size {n} is outside 1..={MAX_FRAME_SIZE}")));
        }
        let want = FRAMES_PER_STATE * n * n;
        if self.gray.len() != want || self.depth.len() != want {
            return Err(invalid(
                kind,
                format!(
                    "a {n}x{n} state has {want} bytes per modality, got gray {} and depth {}",
                    self.gray.len(),
                    self.depth.len()
                ),
            ));
        }
        Ok(())
    }
}

fn action_from(kind: MessageKind, a: u8) -> Result<Action, WireError> {
    Action::from_index(a as usize).ok_or_else(|| invalid(kind, format!("action {a} is not one of 0..3")))
}

/// One interaction step from a robot: s(t), a(t) and how it was chosen, e(t+1),
/// whether step t+1 ends the episode, ids and a timestamp. s(t+1) is the next
/// step's state and is not sent twice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepMessage {
    pub robot: RobotId,
    /// The robot's outbox (random, drawn when the outbox was created): a robot
    /// that starts again with a fresh outbox is a new stream of steps.
    pub outbox: u64,
    /// Per outbox, from 0, one per step ever taken: the outbox's order and the
    /// acknowledgement's unit.
    pub seq: u64,
    pub episode: u32,
    pub step: u32,
    pub state: Frames,
    pub action: u8,
    /// Greedy (true) or random (false).
    pub greedy: bool,
    pub epsilon: f32,
    /// Weights version the policy acted with (0: none, random).
    pub policy_version: u64,
    /// handshake, eye contact, smile.
    pub events: [bool; 3],
    pub terminal: bool,
    /// Milliseconds since the Unix epoch, on the robot.
    pub timestamp_ms: u64,
}

/// Steps an actor's uplink may have in flight beyond the replay service's
/// acknowledgement. The replay service refuses a sequence number at or
/// beyond `next_expected + UPLINK_WINDOW`: no honest uplink sends one, and a
/// forger who guesses ahead cannot reserve a robot's future steps.
pub const UPLINK_WINDOW: u64 = 32;

/// How an action was chosen, for the step message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChoiceInfo {
    pub greedy: bool,
    pub epsilon: f32,
    pub policy_version: u64,
}

impl StepMessage {
    pub fn new(
        robot: RobotId,
        outbox: u64,
        seq: u64,
        step: &Step,
        choice: ChoiceInfo,
        timestamp_ms: u64,
    ) -> StepMessage {
        StepMessage {
            robot,
            outbox,
            seq,
            episode: step.episode,
            step: step.index,
            state: Frames::from_state(&step.state),
            action: step.action.index() as u8,
            greedy: choice.greedy,
            epsilon: choice.epsilon,
            policy_version: choice.policy_version,
            events: step.events.to_bools(),
            terminal: step.terminal,
            timestamp_ms,
        }
    }

    /// A step of random-policy shape with blank frames (one gray byte set
    /// from `seq`, so consecutive steps differ): what the transport's test
    /// tools and benchmarks send, where only the bytes' path matters.
    pub fn blank(robot: &RobotId, outbox: u64, seq: u64, frame_size: usize) -> StepMessage {
        let mut state = State::blank(frame_size);
        let n = state.gray.len();
        state.gray[(seq as usize) % n] = 1;
        StepMessage {
            robot: robot.clone(),
            outbox,
            seq,
            episode: 0,
            step: seq as u32,
            state: Frames::from_state(&state),
            action: 0,
            greedy: false,
            epsilon: 1.0,
            policy_version: 0,
            events: [false; 3],
            terminal: false,
            timestamp_ms: 0,
        }
    }

    /// The step as the learner sees it (no label: the nets never see one),
    /// taking the frames without a copy.
    pub fn into_step(self) -> Step {
        let action = Action::from_index(self.action as usize).unwrap_or(Action::Wait);
        Step {
            episode: self.episode,
            index: self.step,
            state: self.state.into_state(),
            action,
            events: Events::from_array(self.events),
            terminal: self.terminal,
            label: None,
        }
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::Step, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<StepMessage, WireError> {
        let m: StepMessage = decode(bytes, MessageKind::Step)?;
        let kind = MessageKind::Step;
        check_id("site", &m.robot.site).map_err(|e| invalid(kind, e.to_string()))?;
        check_id("robot", &m.robot.robot).map_err(|e| invalid(kind, e.to_string()))?;
        m.state.check(kind)?;
        action_from(kind, m.action)?;
        if !(0.0..=1.0).contains(&m.epsilon) {
            return Err(invalid(kind, format!("epsilon {} is outside [0, 1]", m.epsilon)));
        }
        Ok(m)
    }
}

/// The replay service's acknowledgement to one robot's outbox: every step
/// with a sequence number below `next_expected` is stored durably.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AckMessage {
    pub outbox: u64,
    pub next_expected: u64,
}

impl AckMessage {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::Ack, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<AckMessage, WireError> {
        decode(bytes, MessageKind::Ack)
    }
}

/// The learner's request for a minibuffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SampleRequest {
    /// How many distinct transitions, uniformly without replacement (fewer
    /// when fewer are sampleable).
    pub count: u32,
    /// Seeds the replay service's draw, so a learning phase is reproducible
    /// from the same memory.
    pub seed: u64,
}

/// The most transitions one query may ask for.
pub const MAX_SAMPLE: u32 = 100_000;

impl SampleRequest {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::SampleRequest, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<SampleRequest, WireError> {
        let r: SampleRequest = decode(bytes, MessageKind::SampleRequest)?;
        if r.count == 0 || r.count > MAX_SAMPLE {
            return Err(invalid(MessageKind::SampleRequest, format!("count {} is outside 1..={MAX_SAMPLE}", r.count)));
        }
        Ok(r)
    }
}

/// One transition (s, a, e, terminal, s') of a minibuffer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransitionMessage {
    pub robot: RobotId,
    pub episode: u32,
    pub step: u32,
    pub state: Frames,
    pub action: u8,
    pub events: [bool; 3],
    pub terminal: bool,
    /// s(t+1); None only when terminal.
    pub next_state: Option<Frames>,
}

/// Part `index` of `of` of the answer to a sample request: the replay
/// service answers a minibuffer in chunks, each a message under the limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleChunk {
    pub index: u32,
    pub of: u32,
    pub transitions: Vec<TransitionMessage>,
}

impl SampleChunk {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::SampleChunk, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<SampleChunk, WireError> {
        let kind = MessageKind::SampleChunk;
        let c: SampleChunk = decode(bytes, kind)?;
        if c.index >= c.of {
            return Err(invalid(kind, format!("chunk {} of {}", c.index, c.of)));
        }
        for t in &c.transitions {
            t.state.check(kind)?;
            action_from(kind, t.action)?;
            match &t.next_state {
                Some(next) => {
                    next.check(kind)?;
                    if next.frame_size != t.state.frame_size {
                        return Err(invalid(kind, "next state's frame size differs from the state's"));
                    }
                }
                None if !t.terminal => return Err(invalid(kind, "a non-terminal transition without a next state")),
                None => {}
            }
        }
        Ok(c)
    }
}

/// Counts for one robot in the replay service.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RobotCounts {
    pub robot: RobotId,
    pub outbox: u64,
    /// Distinct steps stored (ever, evicted ones included).
    pub stored: u64,
    /// Steps received again and dropped as duplicates.
    pub duplicates: u64,
    /// The acknowledgement: every seq below this is stored.
    pub next_expected: u64,
    /// The content chain over the stored steps `0..next_expected`
    /// ([`super::digest::StepChain`], hex): equal to the robot's own at that
    /// position only if every step stored is the one it sent.
    pub digest: String,
}

/// What a replay shard holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayStats {
    pub shard: String,
    pub capacity: u64,
    /// Steps in memory now.
    pub in_memory: u64,
    /// Transitions that can be sampled now (linked to a successor, or terminal).
    pub sampleable: u64,
    pub evicted: u64,
    /// Messages refused (bad schema, size, content, wrong key, beyond the window), by any sender.
    pub refused: u64,
    /// Of those, steps refused because their sequence number was beyond what
    /// the robot's uplink can have in flight ([`UPLINK_WINDOW`]).
    pub beyond_window: u64,
    /// Sample requests refused (no payload, not a request, a count out of range).
    pub refused_requests: u64,
    pub robots: Vec<RobotCounts>,
}

impl ReplayStats {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::Stats, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<ReplayStats, WireError> {
        decode(bytes, MessageKind::Stats)
    }

    /// Distinct steps stored from all robots.
    pub fn total_stored(&self) -> u64 {
        self.robots.iter().map(|r| r.stored).sum()
    }
}

/// New weights from the learner: a safetensors file (the same bytes as the
/// checkpoint's), its net and version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WeightsMessage {
    /// "qnet" or "pnet".
    pub net: String,
    pub version: u64,
    pub frame_size: u32,
    /// Steps the replay service held when these weights were trained (for a
    /// fleet-wide epsilon schedule).
    pub fleet_steps: u64,
    pub safetensors: Vec<u8>,
}

impl WeightsMessage {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::Weights, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<WeightsMessage, WireError> {
        let w: WeightsMessage = decode(bytes, MessageKind::Weights)?;
        if w.net != "qnet" && w.net != "pnet" {
            return Err(invalid(MessageKind::Weights, format!("unknown net {:?}", w.net)));
        }
        Ok(w)
    }
}

/// What one learning phase did, for monitors and the main job's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeReport {
    /// The weights version published after it.
    pub version: u64,
    pub transitions: u64,
    pub pnet_loss: Option<f32>,
    pub pnet_accuracy: Option<f32>,
    /// What always guessing the most common event triple scores on the same
    /// transitions: the bar Pnet's accuracy is to be read against.
    pub pnet_majority: Option<f32>,
    pub mean_reward: f32,
    /// The share of the replayed states on which each action was the
    /// greedy one before the step, W..HS, per stream (grayscale, depth).
    pub greedy_shares: [[f32; NUM_ACTIONS]; 2],
    /// Mean |TD error| of the phase's minibatches, per stream (grayscale, depth).
    pub mean_abs_td_error: [f32; 2],
    /// Mean of the greedy max-Q over the phase's minibatches, per stream.
    pub mean_max_q: [f32; 2],
    pub seconds: f32,
    /// Steps stored in the replay service when the phase started.
    pub replay_steps: u64,
    /// The learner's last phase of its run: it stops after publishing this,
    /// so a learner gone after it has finished, not died.
    pub last: bool,
}

impl EpisodeReport {
    pub fn to_bytes(&self) -> Vec<u8> {
        encode(MessageKind::EpisodeReport, self)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<EpisodeReport, WireError> {
        decode(bytes, MessageKind::EpisodeReport)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::wire::{HEADER_LEN, MAX_PAYLOAD, SCHEMA_VERSION};
    use proptest::prelude::*;

    fn step_message(n: usize) -> StepMessage {
        let mut state = State::blank(n);
        state.gray[7] = 200;
        let step = Step {
            episode: 2,
            index: 5,
            state,
            action: Action::WaveHand,
            events: Events { handshake: false, eye_contact: true, smile: true },
            terminal: false,
            label: Some(Action::Handshake),
        };
        let choice = ChoiceInfo { greedy: true, epsilon: 0.25, policy_version: 3 };
        StepMessage::new(RobotId::new("reception", "r1").unwrap(), 9, 41, &step, choice, 1_700_000_000_000)
    }

    fn sample_stats() -> ReplayStats {
        ReplayStats {
            shard: "main".into(),
            capacity: 10,
            in_memory: 1,
            sampleable: 0,
            evicted: 0,
            refused: 0,
            beyond_window: 0,
            refused_requests: 0,
            robots: vec![RobotCounts {
                robot: RobotId::new("s", "r").unwrap(),
                outbox: 1,
                stored: 1,
                duplicates: 0,
                next_expected: 1,
                digest: "00".repeat(32),
            }],
        }
    }

    #[test]
    fn a_step_round_trips_and_never_carries_the_label() {
        let m = step_message(100);
        let bytes = m.to_bytes();
        assert!(bytes.len() > 2 * 8 * 100 * 100 && bytes.len() < 2 * 8 * 100 * 100 + 200, "{}", bytes.len());
        let back = StepMessage::from_bytes(&bytes).unwrap();
        assert_eq!(back, m);
        let step = back.into_step();
        assert_eq!((step.episode, step.index, step.action, step.label), (2, 5, Action::WaveHand, None));
        assert_eq!(step.state.gray[7], 200);
    }

    #[test]
    fn other_schemas_kinds_sizes_and_contents_are_refused_with_the_reason() {
        let bytes = step_message(100).to_bytes();
        let mut other = bytes.clone();
        other[4..6].copy_from_slice(&(SCHEMA_VERSION + 1).to_le_bytes());
        assert_eq!(StepMessage::from_bytes(&other), Err(WireError::Schema { found: SCHEMA_VERSION + 1, expected: 2 }));
        // An episode report of an older learner (no TD error or max-Q) is refused by name.
        let report = EpisodeReport {
            version: 1,
            transitions: 2,
            pnet_loss: None,
            pnet_accuracy: None,
            pnet_majority: None,
            mean_reward: 0.0,
            greedy_shares: [[0.25; NUM_ACTIONS]; 2],
            mean_abs_td_error: [0.5, 0.25],
            mean_max_q: [1.0, 2.0],
            seconds: 1.0,
            replay_steps: 3,
            last: false,
        };
        assert_eq!(EpisodeReport::from_bytes(&report.to_bytes()), Ok(report.clone()));
        let mut old_report = report.to_bytes();
        old_report[4..6].copy_from_slice(&2u16.to_le_bytes());
        assert_eq!(EpisodeReport::from_bytes(&old_report), Err(WireError::Schema { found: 2, expected: 5 }));
        // The last schema's report (no majority guess, no greedy shares) too.
        old_report[4..6].copy_from_slice(&4u16.to_le_bytes());
        assert_eq!(EpisodeReport::from_bytes(&old_report), Err(WireError::Schema { found: 4, expected: 5 }));
        let mut schema_1 = bytes.clone();
        schema_1[4..6].copy_from_slice(&1u16.to_le_bytes());
        assert!(StepMessage::from_bytes(&schema_1).is_ok(), "a schema-1 step is still read");
        let mut stats_1 = ReplayStats::from_bytes(&sample_stats().to_bytes()).unwrap().to_bytes();
        stats_1[4..6].copy_from_slice(&2u16.to_le_bytes());
        assert_eq!(ReplayStats::from_bytes(&stats_1), Err(WireError::Schema { found: 2, expected: 3 }));
        // Kinds whose body did not change are read at every schema since 1,
        // so a robot one build behind still takes acknowledgements.
        let ack = AckMessage { outbox: 3, next_expected: 9 };
        for schema in [1u16, 2] {
            let mut old = ack.to_bytes();
            old[4..6].copy_from_slice(&schema.to_le_bytes());
            assert_eq!(AckMessage::from_bytes(&old), Ok(ack), "an ack of schema {schema}");
        }
        assert_eq!(&ack.to_bytes()[4..6], &2u16.to_le_bytes(), "written with the schema its body last changed in");
        assert_eq!(StepMessage::from_bytes(b"{\"json\": 1}"), Err(WireError::NotOurs));
        assert_eq!(StepMessage::from_bytes(&bytes[..3]), Err(WireError::Truncated(3)));
        assert!(matches!(AckMessage::from_bytes(&bytes), Err(WireError::WrongKind { .. })));
        assert!(matches!(StepMessage::from_bytes(&bytes[..bytes.len() - 1]), Err(WireError::Body { .. })));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(matches!(StepMessage::from_bytes(&longer), Err(WireError::Body { .. })));
        let huge = vec![0u8; MAX_PAYLOAD + 1];
        assert!(matches!(StepMessage::from_bytes(&huge), Err(WireError::TooLarge { .. })));

        let mut m = step_message(100);
        m.state.gray.pop();
        let err = StepMessage::from_bytes(&m.to_bytes()).unwrap_err().to_string();
        assert!(err.contains("80000 bytes per modality, got gray 79999"), "{err}");
        let mut m = step_message(100);
        m.action = 4;
        assert!(StepMessage::from_bytes(&m.to_bytes()).unwrap_err().to_string().contains("action 4"));
        let mut m = step_message(100);
        m.epsilon = f32::NAN;
        assert!(StepMessage::from_bytes(&m.to_bytes()).is_err());
        let mut m = step_message(100);
        m.robot.site = "a/b".into();
        assert!(StepMessage::from_bytes(&m.to_bytes()).unwrap_err().to_string().contains("not a valid id"));
        let chunk = SampleChunk {
            index: 0,
            of: 1,
            transitions: vec![TransitionMessage {
                robot: m.robot.clone(),
                episode: 0,
                step: 0,
                state: Frames::from_state(&State::blank(100)),
                action: 1,
                events: [false; 3],
                terminal: false,
                next_state: None,
            }],
        };
        assert!(SampleChunk::from_bytes(&chunk.to_bytes()).unwrap_err().to_string().contains("without a next state"));
        assert!(SampleRequest::from_bytes(&SampleRequest { count: 0, seed: 1 }.to_bytes()).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn random_bytes_never_panic(body in proptest::collection::vec(any::<u8>(), 0..256), kind in 1u8..9) {
            let mut bytes = b"HRIF".to_vec();
            bytes.extend_from_slice(&SCHEMA_VERSION.to_le_bytes());
            bytes.push(kind);
            bytes.extend_from_slice(&body);
            let _ = StepMessage::from_bytes(&bytes);
            let _ = SampleChunk::from_bytes(&bytes);
            let _ = ReplayStats::from_bytes(&bytes);
            let _ = WeightsMessage::from_bytes(&bytes);
            let _ = EpisodeReport::from_bytes(&bytes);
            let _ = crate::fleet::RobotStatus::from_bytes(&bytes);
            let _ = AckMessage::from_bytes(&bytes[..bytes.len().min(HEADER_LEN + 3)]);
        }

        #[test]
        fn every_truncation_of_a_step_is_refused(cut in 0usize..(2 * 8 * 100 * 100 + 60)) {
            let bytes = step_message(100).to_bytes();
            prop_assume!(cut < bytes.len());
            prop_assert!(StepMessage::from_bytes(&bytes[..cut]).is_err());
        }
    }
}
