//! `hri-router`'s arguments, declared here so that the launcher builds its
//! command line from this type (a flag renamed here follows there).

use clap::{Parser, Subcommand};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(name = "hri-router", version, about = "The fleet's Zenoh router (a Zenoh session in router mode)")]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// A router config, e.g. broker-config/secure/router.json5 [default: the
    /// local profile's router.json5, embedded in this binary].
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Listen on these endpoints instead of the config's (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Connect to these routers instead of the config's (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Subcommand, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Command {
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
