//! `hri-router`: a Zenoh router with one of the fleet's router configs.

use anyhow::Result;
use clap::Parser;
use hri_broker::cli::{Cli, Command};
use hri_broker::router::run_router;
use hri_broker::Endpoints;
use hri_messages::fleet::RobotId;

#[tokio::main]
async fn main() -> Result<()> {
    hri_messages::telemetry::init_tracing();
    let cli = Cli::parse();
    if let Some(Command::Acl { robots, site_router }) = cli.command {
        let robots = robots
            .iter()
            .map(|r| {
                let (site, robot) =
                    r.split_once('/').ok_or_else(|| anyhow::anyhow!("--robot {r:?}: use SITE/ROBOT"))?;
                Ok(RobotId::new(site, robot)?)
            })
            .collect::<Result<Vec<_>>>()?;
        let section = match site_router {
            Some(site) => {
                hri_messages::fleet::keys::check_id("site", &site)?;
                hri_broker::acl::site_router_access_control(&site, &robots)
            }
            None => hri_broker::acl::access_control(&robots),
        };
        println!("{}", serde_json::to_string_pretty(&section)?);
        return Ok(());
    }
    let config = hri_broker::ConfigSource::given_or_local(cli.config, "router.json5");
    run_router(&config, &Endpoints { listen: cli.listen, connect: cli.connect }).await?;
    Ok(())
}
