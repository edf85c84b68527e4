//! The robot protocol's two messages (docs/robot-protocol.md): the actor's
//! command (JSON, the query's payload) and the robot's frame bundle (the
//! reply: a 4-byte magic, a JSON header and raw u8 planes). No bincode: a
//! driver in Python or C++ writes them with its standard library.
//!
//! [`FrameBundle::parse`] checks everything a reply claims before anything
//! of it is used: the step id asked for, the counts and sizes of the frames,
//! the exact length of the planes, NaN in depth. A reply that fails any
//! check is refused whole ([`BundleError`]); nothing of it is recorded.

use serde::{Deserialize, Serialize};

/// The protocol's version, in every command and header (`"v"`).
pub const PROTOCOL_VERSION: u32 = 1;
/// The first four bytes of a frame bundle.
pub const BUNDLE_MAGIC: &[u8; 4] = b"HRIF";
/// Frames per modality in a step (the paper's 8 most recent).
pub const FRAMES_PER_STEP: usize = hri_common::FRAMES_PER_STATE;
/// Camera sides the actor accepts (Pepper's QQVGA is 160x120, VGA 640x480).
pub const MIN_SIDE: usize = 16;
pub const MAX_SIDE: usize = 2048;
/// The header's longest length: it is a few hundred bytes of JSON.
pub const MAX_HEADER: usize = 64 * 1024;
/// Pepper's depth range with colour space 0 (8-bit depth), in millimetres:
/// 0 maps to the near end, 255 to the far end (docs/research/robot-io.md
/// section 2). The 16-bit and float encodings are mapped onto the same scale.
pub const DEPTH_NEAR_MM: f64 = 400.0;
pub const DEPTH_FAR_MM: f64 = 3680.0;

/// What the actor asks of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandKind {
    /// Capture the step's frames without acting: an episode's first state.
    Observe,
    /// Execute `action`, capturing the frames while it runs.
    Act,
}

/// The query's payload (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Command {
    pub v: u32,
    /// A random id of the actor's run (a restarted actor has a new one).
    pub run_id: u64,
    /// Unique within the actor's run; the reply must carry it back.
    pub step_id: u64,
    /// 1 for a command's first sending, 2, 3, ... when it is sent again.
    pub attempt: u32,
    pub command: CommandKind,
    /// The paper's short name (W, LTH, H, HS), with `act`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action: Option<String>,
    /// Frames to capture per modality (8).
    pub frames: usize,
    /// The episode and the step within it, for the driver's log.
    pub episode: u32,
    pub index: u32,
    /// The weights version that chose the action (0: random, before any).
    pub policy_version: u64,
    /// Whether the action was the greedy one.
    pub greedy: bool,
    /// Why the command is sent again (absent the first time). After
    /// `unanswered`, a driver that did answer this step id may send the
    /// same reply again instead of acting twice (the reply was lost).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retry: Option<Retry>,
}

/// Why a command is sent again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Retry {
    /// The reply was refused: act again.
    Refused,
    /// The driver sent an error reply.
    Error,
    /// No reply came in time.
    Unanswered,
}

impl Command {
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("a command serialises")
    }
}

/// How a plane's pixels are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// Gray: one byte per pixel (NAOqi's Y channel, colour space 0).
    Gray8,
    /// Depth: one byte per pixel, 0 = nearest, 255 = farthest or no reading
    /// (Pepper's colour space 0 on the depth camera).
    Depth8,
    /// Depth: little-endian u16 millimetres, 0 = no reading (colour space 17).
    Depth16Mm,
    /// Depth: little-endian f32 metres; 0 or infinity = no reading, NaN refused.
    Depth32fM,
}

impl Encoding {
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            Encoding::Gray8 | Encoding::Depth8 => 1,
            Encoding::Depth16Mm => 2,
            Encoding::Depth32fM => 4,
        }
    }

    fn is_depth(self) -> bool {
        self != Encoding::Gray8
    }
}

/// One modality's frames in the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlaneSpec {
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    pub encoding: Encoding,
}

impl PlaneSpec {
    /// Bytes of all its frames in the body.
    pub fn body_len(&self) -> usize {
        self.width * self.height * self.frames * self.encoding.bytes_per_pixel()
    }
}

/// The robot's own event detections over the step's gray frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct DriverEvents {
    pub eye_contact: bool,
    pub smile: bool,
}

/// The frame bundle's JSON header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BundleHeader {
    pub v: u32,
    pub step_id: u64,
    pub command: CommandKind,
    pub gray: PlaneSpec,
    pub depth: PlaneSpec,
    /// Each frame pair's capture time on the robot's clock (ms), oldest first.
    #[serde(default)]
    pub frame_ms: Vec<f64>,
    /// With `act` HS: whether the hand was touched while it waited.
    #[serde(default)]
    pub handshake: Option<bool>,
    /// The touch sensor's strongest reading during HS (the log's figure).
    #[serde(default)]
    pub touch: Option<f64>,
    /// The driver's own detections, where it runs a detector.
    #[serde(default)]
    pub events: Option<DriverEvents>,
    /// A random id the driver picks at start: a new one tells the actor the
    /// robot restarted.
    #[serde(default)]
    pub boot_id: Option<String>,
    /// With `act`: the robot's interaction ended with this step (a fake
    /// robot at the end of a recorded episode); the step is terminal.
    #[serde(default)]
    pub episode_over: bool,
}

/// The driver's error reply (`reply_err`, JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DriverError {
    #[serde(default)]
    pub step_id: Option<u64>,
    pub error: String,
}

/// Why a reply was refused. Each names what the driver got wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BundleError {
    #[error("not a frame bundle: {0}")]
    NotABundle(String),
    #[error("bad header: {0}")]
    BadHeader(String),
    #[error("protocol version {got}, this actor speaks {PROTOCOL_VERSION}")]
    Version { got: u32 },
    #[error("the reply is for step id {got}, but step id {asked} was asked for")]
    WrongStep { asked: u64, got: u64 },
    #[error("the reply answers a {got:?} command, but {asked:?} was asked for")]
    WrongCommand { asked: CommandKind, got: CommandKind },
    #[error("{modality}: {got} frames, the protocol wants {FRAMES_PER_STEP}")]
    FrameCount { modality: &'static str, got: usize },
    #[error("{modality}: {width}x{height} is outside {MIN_SIDE}..={MAX_SIDE} pixels a side")]
    Size { modality: &'static str, width: usize, height: usize },
    #[error("{modality}: encoding {encoding:?} is not one for this plane")]
    Encoding { modality: &'static str, encoding: Encoding },
    #[error("the planes are {got} bytes, the header's sizes make {expected} (truncated or padded frames)")]
    Length { expected: usize, got: usize },
    #[error("depth frame {frame} has {count} NaN pixels")]
    NanDepth { frame: usize, count: usize },
    #[error("a handshake step's reply must say whether the hand was touched (\"handshake\")")]
    MissingHandshake,
    #[error("the reply carries no \"events\", and this actor takes the driver's detections (--detector driver)")]
    MissingEvents,
    #[error("the camera's sizes (gray, depth) changed from {was:?} to {now:?} without a restart of the driver")]
    SizeChanged { was: [(usize, usize); 2], now: [(usize, usize); 2] },
    #[error("frame_ms has {got} times for {FRAMES_PER_STEP} frames")]
    Timestamps { got: usize },
}

/// A reply that passed every check: the frames at the camera's size, depth
/// already on the 0-255 scale.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameBundle {
    pub header: BundleHeader,
    /// `FRAMES_PER_STEP` frames of `header.gray.width x height`, oldest first.
    pub gray: Vec<u8>,
    /// `FRAMES_PER_STEP` frames of `header.depth.width x height`, 0 = nearest.
    pub depth: Vec<u8>,
}

impl FrameBundle {
    /// Checks and decodes a reply to `command`.
    pub fn parse(bytes: &[u8], command: &Command) -> Result<FrameBundle, BundleError> {
        if bytes.len() < 8 || &bytes[..4] != BUNDLE_MAGIC {
            return Err(BundleError::NotABundle(format!(
                "{} bytes not starting with {:?}",
                bytes.len(),
                std::str::from_utf8(BUNDLE_MAGIC).expect("ascii")
            )));
        }
        let header_len = u32::from_le_bytes(bytes[4..8].try_into().expect("4 bytes")) as usize;
        if header_len > MAX_HEADER || 8 + header_len > bytes.len() {
            return Err(BundleError::NotABundle(format!(
                "a header of {header_len} bytes in a message of {}",
                bytes.len()
            )));
        }
        let header: BundleHeader =
            serde_json::from_slice(&bytes[8..8 + header_len]).map_err(|e| BundleError::BadHeader(e.to_string()))?;
        if header.v != PROTOCOL_VERSION {
            return Err(BundleError::Version { got: header.v });
        }
        if header.step_id != command.step_id {
            return Err(BundleError::WrongStep { asked: command.step_id, got: header.step_id });
        }
        if header.command != command.command {
            return Err(BundleError::WrongCommand { asked: command.command, got: header.command });
        }
        for (modality, plane, depth) in [("gray", &header.gray, false), ("depth", &header.depth, true)] {
            if plane.frames != FRAMES_PER_STEP {
                return Err(BundleError::FrameCount { modality, got: plane.frames });
            }
            let side_ok = |s: usize| (MIN_SIDE..=MAX_SIDE).contains(&s);
            if !side_ok(plane.width) || !side_ok(plane.height) {
                return Err(BundleError::Size { modality, width: plane.width, height: plane.height });
            }
            if plane.encoding.is_depth() != depth {
                return Err(BundleError::Encoding { modality, encoding: plane.encoding });
            }
        }
        if !header.frame_ms.is_empty() && header.frame_ms.len() != FRAMES_PER_STEP {
            return Err(BundleError::Timestamps { got: header.frame_ms.len() });
        }
        let body = &bytes[8 + header_len..];
        let (gray_len, depth_len) = (header.gray.body_len(), header.depth.body_len());
        if body.len() != gray_len + depth_len {
            return Err(BundleError::Length { expected: gray_len + depth_len, got: body.len() });
        }
        if command.action.as_deref() == Some("HS") && header.handshake.is_none() {
            return Err(BundleError::MissingHandshake);
        }
        let depth = depth_to_u8(&body[gray_len..], &header.depth)?;
        Ok(FrameBundle { gray: body[..gray_len].to_vec(), depth, header })
    }

    /// The bundle's bytes (drivers written in Rust, and the tests).
    pub fn encode(header: &BundleHeader, gray: &[u8], depth_body: &[u8]) -> Vec<u8> {
        let json = serde_json::to_vec(header).expect("a header serialises");
        let mut out = Vec::with_capacity(8 + json.len() + gray.len() + depth_body.len());
        out.extend_from_slice(BUNDLE_MAGIC);
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&json);
        out.extend_from_slice(gray);
        out.extend_from_slice(depth_body);
        out
    }
}

/// Millimetres on the 8-bit depth scale: near..far onto 0..255, clamped.
fn mm_to_u8(mm: f64) -> u8 {
    let t = (mm - DEPTH_NEAR_MM) / (DEPTH_FAR_MM - DEPTH_NEAR_MM);
    (t.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The depth planes on the dataset's scale (0 = nearest, 255 = farthest or no reading).
fn depth_to_u8(body: &[u8], plane: &PlaneSpec) -> Result<Vec<u8>, BundleError> {
    let per_frame = plane.width * plane.height;
    Ok(match plane.encoding {
        Encoding::Depth8 => body.to_vec(),
        Encoding::Depth16Mm => body
            .chunks_exact(2)
            .map(|b| match u16::from_le_bytes([b[0], b[1]]) {
                0 => 255,
                mm => mm_to_u8(mm as f64),
            })
            .collect(),
        Encoding::Depth32fM => {
            let values: Vec<f32> = body.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
            for (frame, chunk) in values.chunks(per_frame).enumerate() {
                let count = chunk.iter().filter(|v| v.is_nan()).count();
                if count > 0 {
                    return Err(BundleError::NanDepth { frame, count });
                }
            }
            values
                .iter()
                .map(|&m| if m <= 0.0 || m.is_infinite() { 255 } else { mm_to_u8(m as f64 * 1000.0) })
                .collect()
        }
        Encoding::Gray8 => unreachable!("checked: a depth plane has a depth encoding"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(step_id: u64, action: Option<&str>) -> Command {
        Command {
            v: PROTOCOL_VERSION,
            run_id: 9,
            step_id,
            attempt: 1,
            command: if action.is_some() { CommandKind::Act } else { CommandKind::Observe },
            action: action.map(str::to_string),
            frames: FRAMES_PER_STEP,
            episode: 0,
            index: 0,
            policy_version: 0,
            greedy: false,
            retry: None,
        }
    }

    fn header(step_id: u64, command: CommandKind, w: usize, h: usize, depth: Encoding) -> BundleHeader {
        BundleHeader {
            v: PROTOCOL_VERSION,
            step_id,
            command,
            gray: PlaneSpec { width: w, height: h, frames: 8, encoding: Encoding::Gray8 },
            depth: PlaneSpec { width: w, height: h, frames: 8, encoding: depth },
            frame_ms: vec![],
            handshake: Some(false),
            touch: None,
            events: None,
            boot_id: None,
            episode_over: false,
        }
    }

    fn bundle(h: &BundleHeader) -> Vec<u8> {
        let gray: Vec<u8> = (0..h.gray.body_len()).map(|i| (i % 251) as u8).collect();
        FrameBundle::encode(h, &gray, &vec![7; h.depth.body_len()])
    }

    #[test]
    fn a_good_reply_is_taken_with_its_frames_in_order() {
        let c = command(5, Some("HS"));
        let h = header(5, CommandKind::Act, 32, 24, Encoding::Depth8);
        let b = FrameBundle::parse(&bundle(&h), &c).unwrap();
        assert_eq!(b.gray.len(), 8 * 32 * 24);
        assert_eq!((b.gray[0], b.gray[250], b.gray[251]), (0, 250, 0));
        assert!(b.depth.iter().all(|&d| d == 7));
        assert_eq!(b.header.handshake, Some(false));
    }

    #[test]
    fn every_bad_reply_is_refused_with_what_was_wrong() {
        let c = command(5, Some("HS"));
        let good = header(5, CommandKind::Act, 32, 24, Encoding::Depth8);
        let mut bytes = bundle(&good);
        bytes.pop();
        assert_eq!(
            FrameBundle::parse(&bytes, &c),
            Err(BundleError::Length { expected: 2 * 8 * 32 * 24, got: 2 * 8 * 32 * 24 - 1 })
        );
        let wrong_step = header(6, CommandKind::Act, 32, 24, Encoding::Depth8);
        assert_eq!(FrameBundle::parse(&bundle(&wrong_step), &c), Err(BundleError::WrongStep { asked: 5, got: 6 }));
        let mut seven = good.clone();
        seven.gray.frames = 7;
        assert!(matches!(
            FrameBundle::parse(&bundle(&seven), &c),
            Err(BundleError::FrameCount { modality: "gray", got: 7 })
        ));
        let tiny = header(5, CommandKind::Act, 8, 24, Encoding::Depth8);
        assert!(matches!(FrameBundle::parse(&bundle(&tiny), &c), Err(BundleError::Size { .. })));
        let mut swapped = good.clone();
        swapped.gray.encoding = Encoding::Depth8;
        assert!(matches!(FrameBundle::parse(&bundle(&swapped), &c), Err(BundleError::Encoding { .. })));
        let mut no_touch = good.clone();
        no_touch.handshake = None;
        assert_eq!(FrameBundle::parse(&bundle(&no_touch), &c), Err(BundleError::MissingHandshake));
        let observe = header(5, CommandKind::Observe, 32, 24, Encoding::Depth8);
        assert!(matches!(FrameBundle::parse(&bundle(&observe), &c), Err(BundleError::WrongCommand { .. })));
        assert!(matches!(FrameBundle::parse(b"HRIF\xff\xff\xff\x7f{}", &c), Err(BundleError::NotABundle(_))));
        assert!(matches!(FrameBundle::parse(b"garbage!", &c), Err(BundleError::NotABundle(_))));
        let mut bad_json = bundle(&good);
        bad_json[8] = b'[';
        assert!(matches!(FrameBundle::parse(&bad_json, &c), Err(BundleError::BadHeader(_))));
        let mut future = good.clone();
        future.v = 2;
        assert_eq!(FrameBundle::parse(&bundle(&future), &c), Err(BundleError::Version { got: 2 }));
    }

    #[test]
    fn depth_in_millimetres_and_metres_lands_on_the_8_bit_scale_and_nan_is_refused() {
        let c = command(1, None);
        let mut h = header(1, CommandKind::Observe, 16, 16, Encoding::Depth16Mm);
        let gray = vec![0u8; h.gray.body_len()];
        let n = 8 * 16 * 16;
        let mm: Vec<u8> = (0..n).flat_map(|i| [0u16, 400, 2040, 3680, 9000][i % 5].to_le_bytes()).collect();
        let b = FrameBundle::parse(&FrameBundle::encode(&h, &gray, &mm), &c).unwrap();
        assert_eq!(&b.depth[..5], &[255, 0, 128, 255, 255]);
        h.depth.encoding = Encoding::Depth32fM;
        let mut metres: Vec<u8> =
            (0..n).flat_map(|i| [0.0f32, 0.4, 1.22, f32::INFINITY][i % 4].to_le_bytes()).collect();
        let b = FrameBundle::parse(&FrameBundle::encode(&h, &gray, &metres), &c).unwrap();
        assert_eq!(&b.depth[..4], &[255, 0, 64, 255]);
        let frame3 = 3 * 16 * 16 * 4;
        metres[frame3..frame3 + 8].copy_from_slice(&[f32::NAN.to_le_bytes(), f32::NAN.to_le_bytes()].concat());
        assert_eq!(
            FrameBundle::parse(&FrameBundle::encode(&h, &gray, &metres), &c),
            Err(BundleError::NanDepth { frame: 3, count: 2 })
        );
    }
}
