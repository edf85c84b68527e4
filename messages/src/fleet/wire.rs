//! The wire format: a fixed header (magic, schema version, kind) and a
//! bincode 2 body (serde, standard config, with a size limit).
//!
//! The header is plain bytes, read before anything else, so a peer on another
//! schema or a stray payload is refused with a clear error instead of a
//! garbled decode. Every decode is bounded: a payload over [`MAX_PAYLOAD`] is
//! refused before it is parsed, and bincode's own limit stops a length field
//! from asking for more memory than the payload holds. Nothing here panics on
//! bad input (tested with random bytes).

use serde::de::DeserializeOwned;
use serde::Serialize;

/// First bytes of every fleet message.
pub const MAGIC: [u8; 4] = *b"HRIF";
/// The newest schema of any kind of message (the highest [`schema_of`]).
pub const SCHEMA_VERSION: u16 = 5;
/// Magic, schema version (u16 LE), kind (u8).
pub const HEADER_LEN: usize = 7;
/// The largest message accepted, bytes: a sample chunk of 8 transitions at
/// 1024x1024 frames is about 32 MiB; the Qnet's weights at 198x198 are < 10 MiB.
pub const MAX_PAYLOAD: usize = 64 << 20;

/// What a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum MessageKind {
    Step = 1,
    Ack = 2,
    SampleRequest = 3,
    SampleChunk = 4,
    Stats = 5,
    Weights = 6,
    EpisodeReport = 7,
    RobotStatus = 8,
}

impl MessageKind {
    pub fn from_u8(v: u8) -> Option<MessageKind> {
        use MessageKind::*;
        [Step, Ack, SampleRequest, SampleChunk, Stats, Weights, EpisodeReport, RobotStatus]
            .into_iter()
            .find(|k| *k as u8 == v)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("payload of {len} bytes is over the {max}-byte limit")]
    TooLarge { len: usize, max: usize },
    #[error("payload of {0} bytes is too short for a message header")]
    Truncated(usize),
    #[error("not an HRI fleet message (its first bytes are not the magic)")]
    NotOurs,
    #[error("message schema version {found}, this build speaks {expected}: upgrade the older side")]
    Schema { found: u16, expected: u16 },
    #[error("unknown message kind {0}")]
    UnknownKind(u8),
    #[error("expected a {expected:?} message, got {found:?}")]
    WrongKind { found: MessageKind, expected: MessageKind },
    #[error("malformed {kind:?} body: {reason}")]
    Body { kind: MessageKind, reason: String },
    #[error("invalid {kind:?} message: {reason}")]
    Invalid { kind: MessageKind, reason: String },
}

/// The schema a kind is written with: the version in which its body last
/// changed. Versioned per kind, a peer one schema behind keeps reading every
/// kind that did not change: a robot of the last build still takes this
/// build's acknowledgements and weights, and its steps are still stored.
/// - 2: the replay's stats carry each stream's content digest;
/// - 3: the replay's stats count refused sample requests;
/// - 4: the learner's episode reports carry TD error and max-Q, and robots
///   put their status;
/// - 5: the episode reports carry the majority guess beside Pnet's accuracy,
///   the greedy actions' shares and whether the phase is the run's last.
pub fn schema_of(kind: MessageKind) -> u16 {
    match kind {
        MessageKind::EpisodeReport => 5,
        MessageKind::RobotStatus => 4,
        MessageKind::Stats => 3,
        _ => 2,
    }
}

/// The oldest schema whose body of `kind` is today's: every kind but the
/// stats, the episode reports (new in 5) and the robots' status (new in 4)
/// has kept its body since schema 1.
fn oldest_readable(kind: MessageKind) -> u16 {
    match kind {
        MessageKind::EpisodeReport => 5,
        MessageKind::RobotStatus => 4,
        MessageKind::Stats => 3,
        _ => 1,
    }
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_PAYLOAD>()
}

/// Encodes `body` as a message of `kind`.
pub fn encode<T: Serialize>(kind: MessageKind, body: &T) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + 64);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&schema_of(kind).to_le_bytes());
    out.push(kind as u8);
    bincode::serde::encode_into_std_write(body, &mut out, config()).expect("writing to a Vec cannot fail");
    out
}

/// Reads the header: the kind of message, after the size, magic and schema checks.
pub fn peek_kind(bytes: &[u8]) -> Result<MessageKind, WireError> {
    if bytes.len() > MAX_PAYLOAD {
        return Err(WireError::TooLarge { len: bytes.len(), max: MAX_PAYLOAD });
    }
    if bytes.len() < HEADER_LEN {
        return Err(WireError::Truncated(bytes.len()));
    }
    if bytes[..4] != MAGIC {
        return Err(WireError::NotOurs);
    }
    let schema = u16::from_le_bytes([bytes[4], bytes[5]]);
    match MessageKind::from_u8(bytes[6]) {
        Some(kind) if (oldest_readable(kind)..=schema_of(kind)).contains(&schema) => Ok(kind),
        Some(kind) => Err(WireError::Schema { found: schema, expected: schema_of(kind) }),
        // A kind this build does not know: from a newer peer, or not a kind at all.
        None if schema > SCHEMA_VERSION => Err(WireError::Schema { found: schema, expected: SCHEMA_VERSION }),
        None => Err(WireError::UnknownKind(bytes[6])),
    }
}

/// Decodes a message that must be of kind `expected`.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], expected: MessageKind) -> Result<T, WireError> {
    let found = peek_kind(bytes)?;
    if found != expected {
        return Err(WireError::WrongKind { found, expected });
    }
    let (value, read) = bincode::serde::decode_from_slice(&bytes[HEADER_LEN..], config())
        .map_err(|e| WireError::Body { kind: expected, reason: e.to_string() })?;
    if HEADER_LEN + read != bytes.len() {
        return Err(WireError::Body {
            kind: expected,
            reason: format!("{} trailing bytes", bytes.len() - HEADER_LEN - read),
        });
    }
    Ok(value)
}
