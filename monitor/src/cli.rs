//! `hri-monitor`'s arguments, declared here so that the launcher builds its
//! command line from this type.

use clap::Parser;
use hri_broker::ClientArgs;
use serde::Serialize;
use std::net::SocketAddr;

#[derive(Debug, Clone, PartialEq, Parser, Serialize)]
#[command(
    name = "hri-monitor",
    version,
    about = "Watch the fleet: a live web page and /metrics, read-only",
    after_help = "On the secure profile: --zenoh broker-config/secure/monitor.json5, with HRI_ZENOH_SECRETS and \
                  HRI_ZENOH_CREDENTIALS (the monitor's user)."
)]
pub struct Cli {
    #[command(flatten)]
    pub client: ClientArgs,
    /// Where to serve the page (port 0: any free port, printed at start).
    #[arg(long, default_value = "127.0.0.1:9180")]
    pub listen: SocketAddr,
    /// The replay shard whose stats to show.
    #[arg(long, default_value = "main")]
    pub shard: String,
    /// Show the robots' newest frames. Off by default: the frames are people
    /// in public places. On the secure profile the monitor's role may not
    /// read them, so none arrive.
    #[arg(long)]
    pub frames: bool,
}
