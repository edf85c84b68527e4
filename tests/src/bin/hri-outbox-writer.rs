//! `hri-outbox-writer` (a test tool): fills an actor outbox the way a robot
//! does (open, start an episode, push steps, take acknowledgements) and says
//! on stdout each operation that returned, so that a test that stops it at a
//! durable write's crash point (`HRI_DURABLE_CRASH_AT`) knows what the outbox
//! promised before it died. See `tests/integration/durable.rs`.

use anyhow::{Context, Result};
use clap::Parser;
use hri_actor::fleet::outbox::Outbox;
use hri_tests::outbox_test_step;
use std::io::Write;
use std::path::PathBuf;

#[derive(Parser)]
struct Cli {
    #[arg(long)]
    dir: PathBuf,
    /// Steps pushed.
    #[arg(long, default_value_t = 6)]
    steps: u64,
    /// After every this many pushes, all but the newest two are acknowledged.
    #[arg(long, default_value_t = 3)]
    ack_every: u64,
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let mut out = std::io::stdout().lock();
    let mut say = |line: String| -> Result<()> {
        writeln!(out, "{line}")?;
        out.flush().context("stdout")
    };
    let mut outbox = Outbox::open(&cli.dir)?;
    say("opened".into())?;
    outbox.start_episode(outbox.episodes())?;
    say(format!("episode {}", outbox.episodes()))?;
    for _ in 0..cli.steps {
        let seq = outbox.push(outbox_test_step)?;
        say(format!("pushed {seq}"))?;
        if (seq + 1) % cli.ack_every == 0 {
            let upto = (seq + 1).saturating_sub(2);
            outbox.acknowledge(upto)?;
            say(format!("acked {upto}"))?;
        }
    }
    say(format!("writes {}", hri_common::durable::writes_begun()))
}
