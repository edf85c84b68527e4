//! `hri-foreign`: a process that is not part of the fleet, connected to its
//! router on the open (local) profile, putting bad messages on every key the
//! fleet listens on: garbage, truncated messages, another schema version,
//! another kind, wrong frame sizes, oversized payloads, NaN weights, forged
//! acknowledgements, bad sample requests. It prints what it sent
//! (`HRI-FOREIGN-SENT {json}`) for the test to compare with what every
//! receiver counted as refused. A test tool: it attacks, it does not check.

use anyhow::{Context, Result};
use clap::Parser;
use hri_broker::{load_config, Endpoints};
use hri_common::fleet::keys::{sample_key, stats_key, LEARNER_EPISODE, QNET};
use hri_common::fleet::messages::MAX_SAMPLE;
use hri_common::fleet::wire::{HEADER_LEN, MAGIC, MAX_PAYLOAD};
use hri_common::fleet::{
    AckMessage, EpisodeReport, ReplayStats, RobotId, SampleRequest, StepMessage, WeightsMessage, WeightsSigner,
};
use hri_common::model::weights::{decode_tensors, encode_tensors, encode_weights};
use hri_common::model::{NetKind, NetParams, TrunkDims, WeightsMeta};
use hri_tests::foreign::ForeignSent;
use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use std::time::Duration;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

#[derive(Parser)]
#[command(name = "hri-foreign", about = "Puts bad messages on every key of a fleet (a test tool)")]
struct Cli {
    /// Zenoh client config (the local profile's).
    #[arg(long)]
    zenoh: PathBuf,
    #[arg(long)]
    connect: Vec<String>,
    /// A robot of the fleet, SITE/ROBOT (repeatable).
    #[arg(long = "robot", required = true)]
    robots: Vec<String>,
    /// The fleet's frame side.
    #[arg(long)]
    frame_size: usize,
    /// The replay shard.
    #[arg(long, default_value = "main")]
    shard: String,
    /// The learner's private key, as if leaked: the NaN and wrong-size
    /// weights are then signed with it.
    #[arg(long)]
    signing_key: Option<PathBuf>,
}

/// A version the fleet has not reached, within the actors' bound on a jump.
const FOREIGN_VERSION: u64 = 500;

fn step(robot: &RobotId, outbox: u64, seq: u64, frame_size: usize) -> StepMessage {
    hri_common::fleet::StepMessage::blank(robot, outbox, seq, frame_size)
}

/// A header of our own with a body of nothing: over the size limit.
fn oversized(kind: u8) -> Vec<u8> {
    let mut v = vec![0u8; MAX_PAYLOAD + 1];
    v[..4].copy_from_slice(&MAGIC);
    v[4..6].copy_from_slice(&hri_common::fleet::wire::SCHEMA_VERSION.to_le_bytes());
    v[6] = kind;
    v
}

fn other_schema(mut bytes: Vec<u8>) -> Vec<u8> {
    bytes[4..6].copy_from_slice(&99u16.to_le_bytes());
    bytes
}

fn truncated(bytes: &[u8]) -> Vec<u8> {
    bytes[..HEADER_LEN + (bytes.len() - HEADER_LEN) / 2].to_vec()
}

fn weights_message(version: u64, frame_size: usize, nan: bool) -> Result<WeightsMessage> {
    let tensors = NetParams::new(NetKind::Qnet, TrunkDims::new(frame_size)?, 1)?.export()?;
    let mut safetensors = encode_weights(WeightsMeta { net: NetKind::Qnet, version, frame_size }, &tensors)?;
    if nan {
        let (metadata, mut tensors) = decode_tensors(&safetensors, "foreign")?;
        tensors.values_mut().next().context("a net without tensors")?.data[0] = f32::NAN;
        safetensors = encode_tensors(metadata, &tensors)?;
    }
    Ok(WeightsMessage { net: "qnet".into(), version, frame_size: frame_size as u32, fleet_steps: 0, safetensors })
}

/// The replay service's count of refused messages.
fn replay_refused(session: &zenoh::Session, shard: &str) -> Option<u64> {
    let replies = session.get(stats_key(shard)).timeout(Duration::from_secs(10)).wait().ok()?;
    let mut refused = None;
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            refused = ReplayStats::from_bytes(&sample.payload().to_bytes()).ok().map(|s| s.refused);
        }
    }
    refused
}

fn main() -> Result<()> {
    hri_common::telemetry::init_tracing();
    let cli = Cli::parse();
    let robots: Vec<RobotId> = cli
        .robots
        .iter()
        .map(|r| {
            let (site, robot) = r.split_once('/').context("a robot is SITE/ROBOT")?;
            Ok(RobotId::new(site, robot)?)
        })
        .collect::<Result<_>>()?;
    let config = load_config(&cli.zenoh, &Endpoints { listen: vec![], connect: cli.connect.clone() })?;
    let session = zenoh::open(config).wait().map_err(|e| anyhow::anyhow!("{e}"))?;
    let put = |key: &str, bytes: Vec<u8>, attachment: Option<Vec<u8>>| -> Result<()> {
        let mut p = session.put(key, bytes).congestion_control(CongestionControl::Block);
        if let Some(a) = attachment {
            p = p.attachment(a);
        }
        p.wait().map_err(|e| anyhow::anyhow!("put on {key}: {e}"))
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let mut garbage = |n: usize| -> Vec<u8> { (0..n).map(|_| rng.random()).collect() };
    let mut sent = ForeignSent { robots: robots.len() as u64, ..ForeignSent::default() };
    let other_size = if cli.frame_size == 50 { 60 } else { 50 };
    let intruder = RobotId::new("intruder", "x")?;

    // The replay service's stats name every robot's outbox and position: on
    // the open profile anyone can read them, and forge an acknowledgement.
    let stats = {
        let replies = session.get(stats_key(&cli.shard)).timeout(Duration::from_secs(10)).wait();
        let replies = replies.map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut stats = None;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                stats = ReplayStats::from_bytes(&sample.payload().to_bytes()).ok();
            }
        }
        stats.context("the replay service does not answer stats")?
    };

    for robot in &robots {
        let key = robot.step_key();
        let good = step(robot, 7, 0, cli.frame_size).to_bytes();
        let steps: Vec<Vec<u8>> = vec![
            garbage(1000),
            truncated(&good),
            other_schema(good.clone()),
            oversized(1),
            AckMessage { outbox: 7, next_expected: 1 }.to_bytes(),
            step(robot, 7, 0, other_size).to_bytes(),
            step(&intruder, 7, 0, cli.frame_size).to_bytes(),
            step(robot, 7, 1_000_000, cli.frame_size).to_bytes(),
        ];
        sent.steps_per_robot = steps.len() as u64;
        sent.beyond_window_per_robot = 1;
        for bytes in steps {
            put(&key, bytes, None)?;
        }

        let key = robot.ack_key();
        let good = AckMessage { outbox: 7, next_expected: 1 }.to_bytes();
        let mut acks: Vec<Vec<u8>> = vec![
            garbage(17),
            truncated(&good),
            other_schema(good.clone()),
            oversized(2),
            step(robot, 7, 0, cli.frame_size).to_bytes(),
        ];
        let real = stats
            .robots
            .iter()
            .find(|c| &c.robot == robot)
            .with_context(|| format!("{robot:?} not in the replay's stats yet"))?;
        acks.push(AckMessage { outbox: real.outbox, next_expected: real.next_expected + 1_000_000 }.to_bytes());
        sent.acks_per_robot = acks.len() as u64;
        for bytes in acks {
            put(&key, bytes, None)?;
        }
    }

    let signer = cli.signing_key.as_deref().map(WeightsSigner::load).transpose()?;
    sent.signed_with_learner_key = signer.is_some();
    let sign = |bytes: &[u8]| signer.as_ref().map(|s| s.sign(bytes));
    let good = weights_message(FOREIGN_VERSION, cli.frame_size, false)?.to_bytes();
    let nan = weights_message(FOREIGN_VERSION, cli.frame_size, true)?.to_bytes();
    // (The paper's net takes 100x100 frames at the least.)
    let wrong_size = weights_message(FOREIGN_VERSION + 1, cli.frame_size + 10, false)?.to_bytes();
    let report = EpisodeReport {
        version: 1,
        transitions: 0,
        pnet_loss: None,
        pnet_accuracy: None,
        pnet_majority: None,
        mean_reward: 0.0,
        greedy_shares: [[0.0; 4]; 2],
        mean_abs_td_error: [0.0; 2],
        mean_max_q: [0.0; 2],
        seconds: 0.0,
        replay_steps: 0,
        last: false,
    }
    .to_bytes();
    // Signed with the leaked key where there is one, so that each reaches the
    // check meant for it, not only the signature's; one is left unsigned.
    let unreadable = [garbage(5000), truncated(&good), other_schema(good.clone()), oversized(6), report.clone()];
    let mut weights: Vec<(Vec<u8>, Option<Vec<u8>>)> = unreadable.into_iter().map(|b| (b.clone(), sign(&b))).collect();
    weights.push((nan.clone(), sign(&nan)));
    weights.push((wrong_size.clone(), sign(&wrong_size)));
    weights.push((good.clone(), None));
    sent.weights = weights.len() as u64;
    for (bytes, attachment) in weights {
        put(QNET, bytes, attachment)?;
    }

    let reports = vec![garbage(40), truncated(&report), other_schema(report.clone()), oversized(7), good.clone()];
    sent.reports = reports.len() as u64;
    for bytes in reports {
        put(LEARNER_EPISODE, bytes, None)?;
    }

    let requests: Vec<Option<Vec<u8>>> = vec![
        None,
        Some(garbage(9)),
        Some(SampleRequest { count: 0, seed: 1 }.to_bytes()),
        Some(SampleRequest { count: MAX_SAMPLE + 1, seed: 1 }.to_bytes()),
    ];
    sent.sample_requests = requests.len() as u64;
    for payload in requests {
        let mut get = session.get(sample_key(&cli.shard)).timeout(Duration::from_secs(10));
        if let Some(p) = payload {
            get = get.payload(p);
        }
        let replies = get.wait().map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut refused = false;
        while let Ok(reply) = replies.recv() {
            refused |= reply.result().is_err();
        }
        sent.sample_requests_answered_with_an_error += refused as u64;
    }
    // Before closing, see the replay service count every bad step (they
    // went out first and are the bulk of the bytes), so what follows them
    // on the same router has left too.
    let expect = stats.refused + sent.robots * sent.steps_per_robot;
    let started = std::time::Instant::now();
    loop {
        let refused = replay_refused(&session, &cli.shard);
        if refused.is_some_and(|r| r >= expect) || started.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(1));
    session.close().wait().map_err(|e| anyhow::anyhow!("{e}"))?;
    println!("{}", sent.to_line());
    Ok(())
}
