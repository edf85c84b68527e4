//! The secure profile's access control: deny by default, and for each role
//! exactly the messages it needs (issue 19). Zenoh's ACL has no placeholders
//! (a rule cannot say "this robot's own key"), so each robot gets its own
//! subject, rules and policy; [`access_control`] writes them for a fleet and
//! `hri-router acl --robot SITE/ROBOT ...` prints them for an operator.
//!
//! How Zenoh applies it (zenoh 1.10.2, `net/routing/interceptor/`): the
//! router checks every message twice, at the sender's *ingress* and at each
//! receiver's *egress*, against the subject its transport authenticated as
//! (the user of `transport.auth.usrpwd`). A rule's key must *include* the
//! message's key, so a wildcard subscription needs a wildcard rule. A denied
//! put, subscription or query is dropped silently: the sender's call still
//! returns Ok, which is why the tests check the receiving side.
//!
//! | role (user) | may |
//! | --- | --- |
//! | `actor-{site}-{robot}` | put its own step key; read its own ack, `model/qnet`, `model/qnet/latest`; its liveliness token |
//! | `replay` | read every step; put acks; answer `replay/*/sample` and `replay/*/stats` |
//! | `learner` | put `model/qnet`, `model/pnet`, `learner/episode`; answer `model/qnet/latest`; ask the replay |
//! | `monitor` | ask `replay/*/stats`; read `learner/episode` and liveliness |

use hri_common::fleet::keys::{ALL_ALIVE, ALL_STEPS, LEARNER_EPISODE, PNET, QNET, QNET_LATEST};
use hri_common::fleet::RobotId;
use serde_json::{json, Value};

/// The ACL user of a robot's actor.
pub fn actor_user(robot: &RobotId) -> String {
    format!("actor-{}-{}", robot.site, robot.robot)
}

/// The users of the roles other than actors.
pub const REPLAY_USER: &str = "replay";
pub const LEARNER_USER: &str = "learner";
pub const MONITOR_USER: &str = "monitor";

const REPLAY_SAMPLE: &str = "hri/v1/replay/*/sample";
const REPLAY_STATS: &str = "hri/v1/replay/*/stats";
const ALL_ACKS: &str = "hri/v1/site/*/robot/*/ack";

fn rule(id: &str, flow: &str, messages: &[&str], keys: &[&str]) -> Value {
    json!({ "id": id, "permission": "allow", "flows": [flow], "messages": messages, "key_exprs": keys })
}

/// The `access_control` section for a fleet of `robots`.
pub fn access_control(robots: &[RobotId]) -> Value {
    let mut rules = vec![
        // Every actor: the model keys, and (egress) the replay's wildcard
        // subscription, without which a declared publisher sends nothing.
        rule("actors-in", "ingress", &["declare_subscriber"], &[QNET]),
        rule("actors-in-query", "ingress", &["query"], &[QNET_LATEST]),
        rule("actors-out", "egress", &["put"], &[QNET]),
        rule("actors-out-reply", "egress", &["reply"], &[QNET_LATEST]),
        rule("actors-out-subscribers", "egress", &["declare_subscriber"], &[ALL_STEPS]),
        // The replay service.
        rule("replay-in-steps", "ingress", &["declare_subscriber"], &[ALL_STEPS]),
        rule("replay-in-acks", "ingress", &["put"], &[ALL_ACKS]),
        rule("replay-in-answers", "ingress", &["declare_queryable", "reply"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        rule("replay-in-alive", "ingress", &["liveliness_token"], &["hri/v1/alive/replay/*"]),
        rule("replay-out-steps", "egress", &["put"], &[ALL_STEPS]),
        rule("replay-out-queries", "egress", &["query"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        // The learner.
        rule("learner-in-models", "ingress", &["put"], &[QNET, PNET, LEARNER_EPISODE]),
        rule("learner-in-latest", "ingress", &["declare_queryable", "reply"], &[QNET_LATEST]),
        rule("learner-in-ask", "ingress", &["query"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        rule("learner-in-alive", "ingress", &["liveliness_token"], &["hri/v1/alive/learner/*"]),
        rule("learner-out-latest", "egress", &["query"], &[QNET_LATEST]),
        rule("learner-out-answers", "egress", &["reply"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        // A monitor: stats, episode reports, who is up.
        rule("monitor-in", "ingress", &["query"], &[REPLAY_STATS]),
        rule("monitor-in-reports", "ingress", &["declare_subscriber"], &[LEARNER_EPISODE]),
        rule("monitor-in-alive", "ingress", &["declare_liveliness_subscriber", "liveliness_query"], &[ALL_ALIVE]),
        rule("monitor-out", "egress", &["reply"], &[REPLAY_STATS]),
        rule("monitor-out-reports", "egress", &["put"], &[LEARNER_EPISODE]),
        rule("monitor-out-alive", "egress", &["liveliness_token"], &[ALL_ALIVE]),
    ];
    let mut subjects = vec![
        json!({ "id": "replay", "usernames": [REPLAY_USER] }),
        json!({ "id": "learner", "usernames": [LEARNER_USER] }),
        json!({ "id": "monitor", "usernames": [MONITOR_USER] }),
    ];
    let mut policies = vec![
        json!({ "id": "replay", "subjects": ["replay"], "rules": [
            "replay-in-steps", "replay-in-acks", "replay-in-answers", "replay-in-alive",
            "replay-out-steps", "replay-out-queries"] }),
        json!({ "id": "learner", "subjects": ["learner"], "rules": [
            "learner-in-models", "learner-in-latest", "learner-in-ask", "learner-in-alive",
            "learner-out-latest", "learner-out-answers"] }),
        json!({ "id": "monitor", "subjects": ["monitor"], "rules": [
            "monitor-in", "monitor-in-reports", "monitor-in-alive",
            "monitor-out", "monitor-out-reports", "monitor-out-alive"] }),
    ];
    for robot in robots {
        let user = actor_user(robot);
        let own_step = robot.step_key();
        let own_ack = robot.ack_key();
        let own_alive = hri_common::fleet::keys::alive_key("actor", &format!("{}-{}", robot.site, robot.robot));
        rules.push(rule(&format!("{user}-in"), "ingress", &["put"], &[&own_step]));
        rules.push(rule(&format!("{user}-in-ack"), "ingress", &["declare_subscriber"], &[&own_ack]));
        rules.push(rule(&format!("{user}-in-alive"), "ingress", &["liveliness_token"], &[&own_alive]));
        rules.push(rule(&format!("{user}-out-ack"), "egress", &["put"], &[&own_ack]));
        subjects.push(json!({ "id": user, "usernames": [user] }));
        policies.push(json!({ "id": user, "subjects": [user], "rules": [
            format!("{user}-in"), format!("{user}-in-ack"), format!("{user}-in-alive"), format!("{user}-out-ack"),
            "actors-in", "actors-in-query", "actors-out", "actors-out-reply", "actors-out-subscribers"] }));
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

/// Every user of a fleet of `robots` (the router's dictionary holds one line each).
pub fn users(robots: &[RobotId]) -> Vec<String> {
    let mut u: Vec<String> = [REPLAY_USER, LEARNER_USER, MONITOR_USER].iter().map(|s| s.to_string()).collect();
    u.extend(robots.iter().map(actor_user));
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_robot_gets_its_own_subject_and_zenoh_accepts_the_section() {
        let robots = [RobotId::new("cafeteria", "pepper-1").unwrap(), RobotId::new("lab", "replay-1").unwrap()];
        let acl = access_control(&robots);
        let rules = acl["rules"].as_array().unwrap();
        let keys_of = |id: &str| rules.iter().find(|r| r["id"] == id).unwrap()["key_exprs"].clone();
        assert_eq!(
            keys_of("actor-cafeteria-pepper-1-in"),
            json!(["hri/v1/site/cafeteria/robot/pepper-1/step"]),
            "an actor may put its own step key only"
        );
        assert_eq!(acl["policies"].as_array().unwrap().len(), 5);
        assert_eq!(users(&robots).len(), 5);
        // Zenoh parses it (ids unique, every policy's rules and subjects exist).
        let mut config = zenoh::Config::default();
        config.insert_json5("access_control", &acl.to_string()).unwrap();
    }

    #[test]
    fn the_shipped_secure_router_holds_the_acl_of_the_main_jobs_robots() {
        let robots: Vec<RobotId> =
            [("cafeteria", "pepper-1"), ("reception", "pepper-1"), ("common-room", "pepper-1"), ("lab", "replay-1")]
                .iter()
                .map(|(s, r)| RobotId::new(s, r).unwrap())
                .collect();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("secure/router.json5");
        let shipped = zenoh::Config::from_file(&path).unwrap();
        let mut expected = zenoh::Config::default();
        expected.insert_json5("access_control", &access_control(&robots).to_string()).unwrap();
        let section =
            |c: &zenoh::Config| serde_json::from_str::<Value>(&c.get_json("access_control").unwrap()).unwrap();
        assert_eq!(
            section(&shipped),
            section(&expected),
            "secure/router.json5 is stale: paste the output of `hri-router acl` for the main job's robots"
        );
    }
}
