//! The main job's fleet (`hri-fleet`): its sites, defined once, and the
//! check that the shipped secure profile's access control is this fleet's.

use hri_messages::fleet::keys::BadId;
use hri_messages::fleet::RobotId;

/// (site, scene preset) of each simulated robot of the main job.
pub const MAIN_JOB_SITES: [(&str, &str); 3] =
    [("cafeteria", "cafeteria"), ("reception", "reception"), ("common-room", "common-room")];

/// Each simulated site's robot.
pub const SITE_ROBOT: &str = "pepper-1";

/// The replay-fed robot's id: it plays back a recording of the simulated reception.
pub const REPLAY_FED: (&str, &str) = ("lab", "replay-1");

/// A fleet's robots: [`SITE_ROBOT`] at each of `sites`, then the
/// replay-fed one if there is one.
pub fn robots<'a>(sites: impl Iterator<Item = &'a str>, replay_fed: bool) -> Result<Vec<RobotId>, BadId> {
    let ids = sites.map(|site| (site, SITE_ROBOT)).chain(replay_fed.then_some(REPLAY_FED));
    ids.map(|(site, robot)| RobotId::new(site, robot)).collect()
}

/// The main job's robots (the secure profile's shipped access control is theirs).
pub fn main_job_robots() -> Vec<RobotId> {
    robots(MAIN_JOB_SITES.iter().map(|(site, _)| *site), true).expect("the main job's ids are valid")
}

/// [`MAIN_JOB_SITES`] as [`crate::FleetOptions::sites`] takes them.
pub fn main_job_sites() -> Vec<(String, String)> {
    MAIN_JOB_SITES.iter().map(|(site, scene)| (site.to_string(), scene.to_string())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::{fleet_robots, FleetOptions};
    use hri_broker::acl::{access_control, site_router_access_control};
    use hri_broker::profiles::SECURE;
    use serde_json::Value;
    use std::time::Duration;

    #[test]
    fn the_shipped_secure_routers_hold_the_acl_of_the_main_jobs_robots() {
        let options = FleetOptions {
            out: "/out".into(),
            configs: "/configs".into(),
            port: 7447,
            frame_size: 100,
            episodes: 3,
            episode_steps: 200,
            minibuffer: 200,
            replays: 3,
            learner_config: None,
            steps_per_second: 10.0,
            sites: main_job_sites(),
            replay_fed_steps: 300,
            linger: Duration::from_secs(5),
            timeout: Duration::from_secs(60),
            secure: true,
            beside: None,
            monitor: None,
        };
        let robots = fleet_robots(&options).unwrap();
        assert_eq!(robots, main_job_robots(), "the robots hri-fleet starts");
        let shipped = |name: &str| {
            let file = SECURE.iter().find(|f| f.name == name).unwrap();
            let config = zenoh::Config::from_json5(file.text).unwrap();
            serde_json::from_str::<Value>(&config.get_json("access_control").unwrap()).unwrap()
        };
        let parsed = |section: Value| {
            let mut config = zenoh::Config::default();
            config.insert_json5("access_control", &section.to_string()).unwrap();
            serde_json::from_str::<Value>(&config.get_json("access_control").unwrap()).unwrap()
        };
        assert_eq!(
            shipped("router.json5"),
            parsed(access_control(&robots)),
            "broker-config/secure/router.json5 is stale: paste the output of `hri-router acl` for the main job's robots"
        );
        assert_eq!(
            shipped("site-router.json5"),
            parsed(site_router_access_control("cafeteria", &robots)),
            "broker-config/secure/site-router.json5 is stale: paste `hri-router acl --site-router cafeteria` for the main job's robots"
        );
    }
}
