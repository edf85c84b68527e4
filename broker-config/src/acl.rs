//! The secure profile's access control: deny by default, and for each role
//! exactly the messages it needs. Zenoh's ACL has no placeholders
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
//! | `actor-{site}-{robot}` | put its own step and status keys; read its own ack, `model/qnet`, `model/qnet/latest`; its liveliness token; ask its own `io/act` |
//! | `robot-{site}-{robot}` | the robot's driver (docs/robot-protocol.md): answer its own `io/act`, nothing else |
//! | `replay` | read every step; put acks; answer `replay/*/sample` and `replay/*/stats` |
//! | `learner` | put `model/qnet`, `model/pnet`, `learner/episode`; answer `model/qnet/latest`; ask the replay |
//! | `monitor` | ask `replay/*/stats`; read `learner/episode`, the robots' status and liveliness; never a step (frames), never a put |

use hri_messages::fleet::keys::{ALL_ALIVE, ALL_STATUS, ALL_STEPS, LEARNER_EPISODE, PNET, QNET, QNET_LATEST};
use hri_messages::fleet::RobotId;
use serde_json::{json, Value};

/// The ACL user of a robot's actor.
pub fn actor_user(robot: &RobotId) -> String {
    format!("actor-{}-{}", robot.site, robot.robot)
}

/// The ACL user of a robot's driver (docs/robot-protocol.md): it may only
/// answer its actor on the robot's own `io/act`.
pub fn driver_user(robot: &RobotId) -> String {
    format!("robot-{}-{}", robot.site, robot.robot)
}

/// The users of the roles other than actors.
pub const REPLAY_USER: &str = "replay";
pub const LEARNER_USER: &str = "learner";
pub const MONITOR_USER: &str = "monitor";

const REPLAY_SAMPLE: &str = "hri/v1/replay/*/sample";
const REPLAY_STATS: &str = "hri/v1/replay/*/stats";
const ALL_ACKS: &str = "hri/v1/site/*/robot/*/ack";
const ACTORS_ALIVE: &str = "hri/v1/alive/actor/*";

/// The ACL user of a site's router, as it logs in to the central router.
pub fn site_router_user(site: &str) -> String {
    format!("site-router-{site}")
}

/// The common name of the central router's certificate (`make-certs.sh`):
/// a site router knows its uplink by it.
pub const CENTRAL_ROUTER_CN: &str = "router";

fn rule(id: &str, flow: &str, messages: &[&str], keys: &[&str]) -> Value {
    json!({ "id": id, "permission": "allow", "flows": [flow], "messages": messages, "key_exprs": keys })
}

/// What a router's `access_control` section is made of.
#[derive(Default)]
struct Acl {
    rules: Vec<Value>,
    subjects: Vec<Value>,
    policies: Vec<Value>,
}

impl Acl {
    fn policy(&mut self, id: &str, subject: Value, rules: Vec<Value>) {
        self.subjects.push(subject);
        self.policies.push(json!({ "id": id, "subjects": [id], "rules": rules }));
    }

    /// What every robot may do besides its own keys (shared rules).
    fn actor_rules(&mut self) {
        self.rules.extend([
            rule("actors-in", "ingress", &["declare_subscriber"], &[QNET]),
            rule("actors-in-query", "ingress", &["query"], &[QNET_LATEST]),
            rule("actors-out", "egress", &["put"], &[QNET]),
            rule("actors-out-reply", "egress", &["reply"], &[QNET_LATEST]),
            // Where someone subscribes to what a robot puts: its steps, its status.
            rule("actors-out-subscribers", "egress", &["declare_subscriber"], &[ALL_STEPS, ALL_STATUS]),
        ]);
    }

    /// Each robot: its subject, its own keys' rules and its policy.
    fn robots(&mut self, robots: &[RobotId]) {
        for robot in robots {
            let user = actor_user(robot);
            let own_step = robot.step_key();
            let own_ack = robot.ack_key();
            let own_alive = robot.alive_key();
            let own_status = robot.status_key();
            self.rules.push(rule(&format!("{user}-in"), "ingress", &["put"], &[&own_step, &own_status]));
            self.rules.push(rule(&format!("{user}-in-ack"), "ingress", &["declare_subscriber"], &[&own_ack]));
            self.rules.push(rule(&format!("{user}-in-alive"), "ingress", &["liveliness_token"], &[&own_alive]));
            self.rules.push(rule(&format!("{user}-out-ack"), "egress", &["put"], &[&own_ack]));
            // The robot protocol (docs/robot-protocol.md): the actor asks on
            // its robot's own `io/act` and hears the driver's answer there.
            let own_io = robot.io_act_key();
            self.rules.push(rule(&format!("{user}-in-io"), "ingress", &["query"], &[&own_io]));
            self.rules.push(rule(&format!("{user}-out-io"), "egress", &["declare_queryable", "reply"], &[&own_io]));
            // The robot's driver logs in as its own user, which may answer
            // there and do nothing else: no steps, no weights.
            let driver = driver_user(robot);
            self.rules.push(rule(&format!("{driver}-in"), "ingress", &["declare_queryable", "reply"], &[&own_io]));
            self.rules.push(rule(&format!("{driver}-out"), "egress", &["query"], &[&own_io]));
            self.policy(
                &driver,
                json!({ "id": driver, "usernames": [driver] }),
                vec![json!(format!("{driver}-in")), json!(format!("{driver}-out"))],
            );
            let rules = vec![
                json!(format!("{user}-in")),
                json!(format!("{user}-in-ack")),
                json!(format!("{user}-in-alive")),
                json!(format!("{user}-out-ack")),
                json!(format!("{user}-in-io")),
                json!(format!("{user}-out-io")),
                json!("actors-in"),
                json!("actors-in-query"),
                json!("actors-out"),
                json!("actors-out-reply"),
                json!("actors-out-subscribers"),
            ];
            self.policy(&user, json!({ "id": user, "usernames": [user] }), rules);
        }
    }

    fn into_section(self) -> Value {
        json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": self.rules,
            "subjects": self.subjects,
            "policies": self.policies,
        })
    }
}

/// The distinct sites of `robots`, in order.
fn sites(robots: &[RobotId]) -> Vec<String> {
    let mut sites: Vec<String> = Vec::new();
    for r in robots {
        if !sites.contains(&r.site) {
            sites.push(r.site.clone());
        }
    }
    sites
}

/// A site's keys: its robots' steps and acks.
fn site_keys(site: &str) -> (String, String) {
    (format!("hri/v1/site/{site}/robot/*/step"), format!("hri/v1/site/{site}/robot/*/ack"))
}

/// A site's robots' status key.
fn site_status(site: &str) -> String {
    format!("hri/v1/site/{site}/robot/*/status")
}

/// The central router's `access_control` section for a fleet of `robots`:
/// the roles, each robot connecting directly, and for each site a site
/// router (user `site-router-{site}`) that may carry its own site's robots
/// only, so that a site router gone wrong cannot speak for another site.
pub fn access_control(robots: &[RobotId]) -> Value {
    let mut acl = Acl::default();
    acl.actor_rules();
    acl.rules.extend([
        rule("replay-in-steps", "ingress", &["declare_subscriber"], &[ALL_STEPS]),
        rule("replay-in-acks", "ingress", &["put"], &[ALL_ACKS]),
        rule("replay-in-answers", "ingress", &["declare_queryable", "reply"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        rule("replay-in-alive", "ingress", &["liveliness_token"], &["hri/v1/alive/replay/*"]),
        rule("replay-out-steps", "egress", &["put"], &[ALL_STEPS]),
        rule("replay-out-queries", "egress", &["query"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        rule("learner-in-models", "ingress", &["put"], &[QNET, PNET, LEARNER_EPISODE]),
        rule("learner-in-latest", "ingress", &["declare_queryable", "reply"], &[QNET_LATEST]),
        rule("learner-in-ask", "ingress", &["query"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        rule("learner-in-alive", "ingress", &["liveliness_token"], &["hri/v1/alive/learner/*"]),
        rule("learner-out-latest", "egress", &["query"], &[QNET_LATEST]),
        rule("learner-out-answers", "egress", &["reply"], &[REPLAY_SAMPLE, REPLAY_STATS]),
        rule("monitor-in", "ingress", &["query"], &[REPLAY_STATS]),
        rule("monitor-in-reports", "ingress", &["declare_subscriber"], &[LEARNER_EPISODE]),
        rule("monitor-in-alive", "ingress", &["declare_liveliness_subscriber", "liveliness_query"], &[ALL_ALIVE]),
        rule("monitor-in-status", "ingress", &["declare_subscriber"], &[ALL_STATUS]),
        rule("monitor-out", "egress", &["reply"], &[REPLAY_STATS]),
        rule("monitor-out-reports", "egress", &["put"], &[LEARNER_EPISODE]),
        rule("monitor-out-alive", "egress", &["liveliness_token"], &[ALL_ALIVE]),
        rule("monitor-out-status", "egress", &["put"], &[ALL_STATUS]),
        // A site router routes its robots' queries up only if it knows the queryable.
        rule("site-routers-out-queryable", "egress", &["declare_queryable"], &[QNET_LATEST]),
    ]);
    let role = |id: &str, user: &str| json!({ "id": id, "usernames": [user] });
    let names = |ids: &[&str]| ids.iter().map(|i| json!(i)).collect::<Vec<_>>();
    acl.policy(
        "replay",
        role("replay", REPLAY_USER),
        names(&[
            "replay-in-steps",
            "replay-in-acks",
            "replay-in-answers",
            "replay-in-alive",
            "replay-out-steps",
            "replay-out-queries",
        ]),
    );
    acl.policy(
        "learner",
        role("learner", LEARNER_USER),
        names(&[
            "learner-in-models",
            "learner-in-latest",
            "learner-in-ask",
            "learner-in-alive",
            "learner-out-latest",
            "learner-out-answers",
        ]),
    );
    acl.policy(
        "monitor",
        role("monitor", MONITOR_USER),
        names(&[
            "monitor-in",
            "monitor-in-reports",
            "monitor-in-alive",
            "monitor-in-status",
            "monitor-out",
            "monitor-out-reports",
            "monitor-out-alive",
            "monitor-out-status",
        ]),
    );
    acl.robots(robots);
    for site in sites(robots) {
        let user = site_router_user(&site);
        let (steps, acks) = site_keys(&site);
        acl.rules.push(rule(&format!("{user}-in"), "ingress", &["put"], &[&steps, &site_status(&site)]));
        acl.rules.push(rule(&format!("{user}-in-subscribe"), "ingress", &["declare_subscriber"], &[&acks, QNET]));
        acl.rules.push(rule(&format!("{user}-in-alive"), "ingress", &["liveliness_token"], &[ACTORS_ALIVE]));
        acl.rules.push(rule(&format!("{user}-out"), "egress", &["put"], &[&acks]));
        let mut rules = names(&[]);
        for r in ["in", "in-subscribe", "in-alive", "out"] {
            rules.push(json!(format!("{user}-{r}")));
        }
        rules.extend(names(&[
            "actors-in-query",
            "actors-out",
            "actors-out-reply",
            "actors-out-subscribers",
            "site-routers-out-queryable",
        ]));
        acl.policy(&user, role(&user, &user), rules);
    }
    acl.into_section()
}

/// A site router's own `access_control` section: its `robots` as clients
/// (the same rules as at the central router), and its uplink to the central
/// router, known by the central router's certificate (common name
/// [`CENTRAL_ROUTER_CN`]: the connecting side of a link learns no user name),
/// carrying this site's steps up and its acks and the weights down.
pub fn site_router_access_control(site: &str, robots: &[RobotId]) -> Value {
    let mut acl = Acl::default();
    acl.actor_rules();
    let (steps, acks) = site_keys(site);
    acl.rules.extend([
        rule("central-in", "ingress", &["put"], &[&acks, QNET]),
        rule("central-in-reply", "ingress", &["reply"], &[QNET_LATEST]),
        rule("central-in-subscribers", "ingress", &["declare_subscriber"], &[ALL_STEPS, ALL_STATUS]),
        rule("central-in-queryables", "ingress", &["declare_queryable"], &[QNET_LATEST]),
        rule("central-out", "egress", &["put"], &[&steps, &site_status(site)]),
        rule("central-out-subscribers", "egress", &["declare_subscriber"], &[&acks, QNET]),
        rule("central-out-query", "egress", &["query"], &[QNET_LATEST]),
        rule("central-out-alive", "egress", &["liveliness_token"], &[ACTORS_ALIVE]),
    ]);
    let rules = [
        "central-in",
        "central-in-reply",
        "central-in-subscribers",
        "central-in-queryables",
        "central-out",
        "central-out-subscribers",
        "central-out-query",
        "central-out-alive",
    ];
    acl.policy(
        "central",
        json!({ "id": "central", "cert_common_names": [CENTRAL_ROUTER_CN] }),
        rules.iter().map(|r| json!(r)).collect(),
    );
    let own: Vec<RobotId> = robots.iter().filter(|r| r.site == site).cloned().collect();
    acl.robots(&own);
    acl.into_section()
}

/// Every user of a fleet of `robots` (the router's dictionary holds one line each).
pub fn users(robots: &[RobotId]) -> Vec<String> {
    let mut u: Vec<String> = [REPLAY_USER, LEARNER_USER, MONITOR_USER].iter().map(|s| s.to_string()).collect();
    u.extend(robots.iter().map(actor_user));
    u.extend(robots.iter().map(driver_user));
    u.extend(sites(robots).iter().map(|s| site_router_user(s)));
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
            json!(["hri/v1/site/cafeteria/robot/pepper-1/step", "hri/v1/site/cafeteria/robot/pepper-1/status"]),
            "an actor may put its own step and status keys only"
        );
        // 3 roles, 2 robots and their 2 drivers, the router of each of their 2 sites.
        assert_eq!(acl["policies"].as_array().unwrap().len(), 9);
        assert_eq!(users(&robots).len(), 9);
        assert_eq!(
            keys_of("robot-cafeteria-pepper-1-in"),
            json!(["hri/v1/site/cafeteria/robot/pepper-1/io/act"]),
            "a driver may answer on its own robot's io/act only"
        );
        assert_eq!(
            keys_of("site-router-cafeteria-in"),
            json!(["hri/v1/site/cafeteria/robot/*/step", "hri/v1/site/cafeteria/robot/*/status"]),
            "a site router may put its own site's steps and status only"
        );
        let site = site_router_access_control("cafeteria", &robots);
        let policies: Vec<&str> =
            site["policies"].as_array().unwrap().iter().map(|p| p["id"].as_str().unwrap()).collect();
        assert_eq!(
            policies,
            ["central", "robot-cafeteria-pepper-1", "actor-cafeteria-pepper-1"],
            "the uplink and the site's own robots only"
        );
        // Zenoh parses both (ids unique, every policy's rules and subjects exist).
        let mut config = zenoh::Config::default();
        config.insert_json5("access_control", &acl.to_string()).unwrap();
        config.insert_json5("access_control", &site.to_string()).unwrap();
    }
}
