//! What a trained Pnet predicts on a profile's test set, scene by scene: the
//! mean and spread of each event's predicted probability beside the event's
//! rate, and the mean prediction with every state's action set to each of
//! the four in turn, beside the rate after the steps that took that action.
//! REPORT.md's Table 1 gives the first part over all scenes; this breaks it
//! down, to tell a Pnet that reads the state and the action from one that
//! predicts the same thing everywhere.
//!
//! ```sh
//! cargo run --example pnet_predictions -- \
//!     runs/report-paper/models/qnet_im/seed-1/checkpoints/episode-0014/pnet.safetensors --profile paper
//! ```

use anyhow::Result;
use clap::Parser;
use hri_common::{Action, Step};
use hri_evaluation::data::{simulate, Purpose};
use hri_evaluation::nets::{load_pnet, predictions};
use hri_evaluation::protocol::Profile;
use std::path::PathBuf;

#[derive(Parser)]
struct Args {
    /// A Pnet weights file (`pnet.safetensors` in a checkpoint folder).
    pnet: PathBuf,
    /// The profile whose test set to simulate (frame size, steps per scene, data seed).
    #[arg(long, default_value = "paper")]
    profile: String,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let profile = Profile::load(&args.profile)?;
    let pnet = load_pnet(&args.pnet)?;
    let test = simulate(profile.frame_size, profile.test_steps_per_scene, profile.data_seed, Purpose::Test)?;
    println!("events: [handshake, eye contact, smile]");
    for scene in &test {
        let steps = &scene.steps;
        let taken: Vec<Action> = steps.iter().map(|s| s.action).collect();
        let (mean, sd) = mean_sd(&predictions(&pnet, &states(steps), &taken)?);
        println!("{}: {} transitions", scene.source, steps.len());
        println!("  mean prediction {mean:.4?}, sd over transitions {sd:.4?}, rate {:.3?}", rate(steps.iter()));
        for action in Action::ALL {
            let (mean, _) = mean_sd(&predictions(&pnet, &states(steps), &vec![action; steps.len()])?);
            let after = steps.iter().filter(|s| s.action == action);
            println!(
                "  every action {action}: mean prediction {mean:.4?}; rate after the {action} steps {:.3?}",
                rate(after)
            );
        }
    }
    Ok(())
}

fn states(steps: &[Step]) -> Vec<&hri_common::State> {
    steps.iter().map(|s| &s.state).collect()
}

fn mean_sd(p: &[[f32; 3]]) -> ([f64; 3], [f64; 3]) {
    let n = p.len() as f64;
    let mean: [f64; 3] = std::array::from_fn(|j| p.iter().map(|x| x[j] as f64).sum::<f64>() / n);
    let sd = std::array::from_fn(|j| (p.iter().map(|x| (x[j] as f64 - mean[j]).powi(2)).sum::<f64>() / n).sqrt());
    (mean, sd)
}

fn rate<'a>(steps: impl Iterator<Item = &'a Step>) -> [f64; 3] {
    let (mut n, mut k) = (0usize, [0usize; 3]);
    for s in steps {
        n += 1;
        s.events.to_bools().iter().enumerate().for_each(|(j, &b)| k[j] += b as usize);
    }
    k.map(|k| k as f64 / n.max(1) as f64)
}
