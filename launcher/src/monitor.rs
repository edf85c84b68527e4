//! Starting the fleet's monitor (`hri-monitor`) and reading the address of
//! its page.

use crate::cmdlines::Cmdlines;
use crate::processes::{Binaries, Proc, ProcessError};
use hri_broker::acl::MONITOR_USER;
use std::net::SocketAddr;
use std::path::Path;
use std::time::{Duration, Instant};

/// Starts a monitor serving on `listen` (without frames) and waits for the
/// address it prints.
pub fn start_monitor(
    bins: &Binaries,
    cmd: &Cmdlines,
    listen: SocketAddr,
    logs: &Path,
) -> Result<(Proc, String), ProcessError> {
    start_monitor_named(bins, cmd, "monitor", &cmd.monitor(listen, false), logs)
}

/// Starts a monitor process `name` with `args` ([`Cmdlines::monitor`]) and
/// waits for the address it prints.
pub fn start_monitor_named(
    bins: &Binaries,
    cmd: &Cmdlines,
    name: &str,
    args: &[String],
    logs: &Path,
) -> Result<(Proc, String), ProcessError> {
    let mut p = cmd.start(bins, "hri-monitor", name, args, Some(MONITOR_USER), logs)?;
    let started = Instant::now();
    loop {
        let stdout = std::fs::read_to_string(&p.stdout).unwrap_or_default();
        if let Some(url) = hri_messages::fleet::monitor_address(&stdout) {
            return Ok((p, url));
        }
        if !p.running() || started.elapsed() > Duration::from_secs(30) {
            return Err(ProcessError::failed(name, format!("did not start serving; log:\n{}", p.log_tail(10))));
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}
