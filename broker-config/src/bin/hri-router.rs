//! `hri-router`: a Zenoh router with one of the fleet's router configs.

use anyhow::Result;
use clap::{Parser, Subcommand};
use hri_broker::router::run_router;
use hri_broker::Endpoints;
use hri_messages::fleet::RobotId;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "hri-router", version, about = "The fleet's Zenoh router (a Zenoh session in router mode)")]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// A router config, e.g. broker-config/secure/router.json5 [default: the
    /// local profile's router.json5, embedded in this binary].
    #[arg(long)]
    config: Option<PathBuf>,
    /// Listen on these endpoints instead of the config's (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long)]
    listen: Vec<String>,
    /// Connect to these routers instead of the config's (repeatable).
    #[arg(long)]
    connect: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Print the secure profile's `access_control` section (json5) for a
    /// fleet: deny by default, one subject per robot (see broker-config/secure/).
    Acl {
        /// A robot of the fleet as SITE/ROBOT (repeatable).
        #[arg(long = "robot", required = true)]
        robots: Vec<String>,
        /// Print the section of this site's router instead of the central one's.
        #[arg(long)]
        site_router: Option<String>,
    },
}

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
