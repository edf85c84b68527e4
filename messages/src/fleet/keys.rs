//! Every Zenoh key expression of the fleet, in one place (docs/design.md §3).
//!
//! The key space is versioned (`hri/v1/...`), so a second schema can run
//! beside the first, and sites, robots and shards are path segments, so a
//! second site or shard is a config change. Ids are restricted to characters
//! that cannot change a key's meaning (no `/`, `*`, `$`, `?`, `#`).
//!
//! | key expression | put by | taken by | what |
//! | --- | --- | --- | --- |
//! | `hri/v1/site/{site}/robot/{robot}/step` | actor | replay service | one interaction step ([`super::StepMessage`]) |
//! | `hri/v1/site/{site}/robot/{robot}/ack` | replay service | that actor | steps stored durably, up to a sequence number |
//! | `hri/v1/site/{site}/robot/{robot}/status` | actor | monitors | what the robot does now, about once a second ([`super::RobotStatus`]) |
//! | `hri/v1/site/{site}/robot/{robot}/io/act` | (queryable) the robot's driver | that robot's actor | one command, answered with the step's frames (docs/robot-protocol.md) |
//! | `hri/v1/replay/{shard}/sample` | (queryable) | learner | a minibuffer of linked transitions |
//! | `hri/v1/replay/{shard}/stats` | (queryable) | anyone | counts per site and robot, capacity, evictions |
//! | `hri/v1/model/qnet` | learner | actors | new Qnet weights, monotonic version |
//! | `hri/v1/model/qnet/latest` | (queryable) | a starting actor | the current Qnet weights |
//! | `hri/v1/model/pnet` | learner | inspection | new Pnet weights |
//! | `hri/v1/learner/episode` | learner | monitors | what a learning phase did |
//! | `hri/v1/alive/{role}/{id}` | liveliness tokens | monitors | who is up |

use std::fmt;

/// The prefix every key of this schema starts with.
pub const ROOT: &str = "hri/v1";

/// All steps of all sites (the replay service's subscription).
pub const ALL_STEPS: &str = "hri/v1/site/*/robot/*/step";
/// Every robot's status (the monitor's subscription).
pub const ALL_STATUS: &str = "hri/v1/site/*/robot/*/status";
pub const QNET: &str = "hri/v1/model/qnet";
pub const QNET_LATEST: &str = "hri/v1/model/qnet/latest";
pub const PNET: &str = "hri/v1/model/pnet";
pub const LEARNER_EPISODE: &str = "hri/v1/learner/episode";
/// Every liveliness token.
pub const ALL_ALIVE: &str = "hri/v1/alive/**";

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} {id:?} is not a valid id: use 1-64 letters, digits, '-' or '_'")]
pub struct BadId {
    pub what: &'static str,
    pub id: String,
}

/// Checks an id used as a key segment.
pub fn check_id(what: &'static str, id: &str) -> Result<(), BadId> {
    let ok = !id.is_empty() && id.len() <= 64 && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(BadId { what, id: id.to_string() })
    }
}

/// A robot of the fleet: its site and its own id.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct RobotId {
    pub site: String,
    pub robot: String,
}

impl RobotId {
    pub fn new(site: &str, robot: &str) -> Result<RobotId, BadId> {
        check_id("site", site)?;
        check_id("robot", robot)?;
        Ok(RobotId { site: site.to_string(), robot: robot.to_string() })
    }

    /// Where this robot's actor puts its steps.
    pub fn step_key(&self) -> String {
        format!("{ROOT}/site/{}/robot/{}/step", self.site, self.robot)
    }

    /// Where the replay service acknowledges this robot's steps.
    pub fn ack_key(&self) -> String {
        format!("{ROOT}/site/{}/robot/{}/ack", self.site, self.robot)
    }

    /// Where this robot's actor puts its status.
    pub fn status_key(&self) -> String {
        format!("{ROOT}/site/{}/robot/{}/status", self.site, self.robot)
    }

    /// The liveliness token of this robot's actor.
    pub fn alive_key(&self) -> String {
        alive_key("actor", &format!("{}-{}", self.site, self.robot))
    }

    /// The robot driver's queryable: the actor asks it to act (or only to
    /// look) and it answers with the step's frames (docs/robot-protocol.md).
    pub fn io_act_key(&self) -> String {
        format!("{ROOT}/site/{}/robot/{}/io/act", self.site, self.robot)
    }

    /// Everything of this robot's driver protocol (access control).
    pub fn io_keys(&self) -> String {
        format!("{ROOT}/site/{}/robot/{}/io/**", self.site, self.robot)
    }

    /// The robot a step key names, or None for any other key.
    pub fn from_step_key(key: &str) -> Option<RobotId> {
        let rest = key.strip_prefix(ROOT)?.strip_prefix("/site/")?;
        let parts: Vec<&str> = rest.split('/').collect();
        match parts.as_slice() {
            [site, "robot", robot, "step"] => RobotId::new(site, robot).ok(),
            _ => None,
        }
    }
}

impl fmt::Display for RobotId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.site, self.robot)
    }
}

/// The sample queryable of a replay shard.
pub fn sample_key(shard: &str) -> String {
    format!("{ROOT}/replay/{shard}/sample")
}

/// The stats queryable of a replay shard.
pub fn stats_key(shard: &str) -> String {
    format!("{ROOT}/replay/{shard}/stats")
}

/// The liveliness token of a process: role (actor, replay, learner, router) and id.
pub fn alive_key(role: &str, id: &str) -> String {
    format!("{ROOT}/alive/{role}/{id}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_keys_round_trip_and_match_the_replay_subscription() {
        let r = RobotId::new("cafeteria", "pepper-1").unwrap();
        assert_eq!(r.step_key(), "hri/v1/site/cafeteria/robot/pepper-1/step");
        assert_eq!(RobotId::from_step_key(&r.step_key()), Some(r.clone()));
        assert_eq!(RobotId::from_step_key("hri/v1/site/a/robot/b/ack"), None);
        assert_eq!(RobotId::from_step_key("hri/v2/site/a/robot/b/step"), None);
        assert!(ALL_STEPS.starts_with(ROOT) && r.ack_key().ends_with("/ack"));
        assert_eq!(r.io_act_key(), "hri/v1/site/cafeteria/robot/pepper-1/io/act");
        assert_eq!(r.status_key(), "hri/v1/site/cafeteria/robot/pepper-1/status");
        assert_eq!(RobotId::from_step_key(&r.status_key()), None);
        // The driver's key is no step key: the replay service never takes frames from it.
        assert_eq!(RobotId::from_step_key(&r.io_act_key()), None);
        assert!(r.io_act_key().starts_with(r.io_keys().trim_end_matches("**")));
    }

    #[test]
    fn ids_that_would_change_a_keys_meaning_are_refused() {
        for bad in ["", "a/b", "*", "**", "a$b", "x?y", &"n".repeat(65)] {
            assert!(RobotId::new(bad, "r").is_err() && RobotId::new("s", bad).is_err(), "{bad:?}");
        }
        assert!(check_id("site", "common-room_2").is_ok());
    }
}
