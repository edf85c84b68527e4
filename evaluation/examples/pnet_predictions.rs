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
use hri_common::{Action, Events, State};
use hri_evaluation::data::{simulate, Purpose};
use hri_evaluation::nets::{load_pnet, predictions};
use hri_evaluation::protocol::Profile;
use hri_evaluation::test_set::score_predictions;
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
        let states: Vec<&State> = steps.iter().map(|s| &s.state).collect();
        let events: Vec<Events> = steps.iter().map(|s| s.events).collect();
        let taken: Vec<Action> = steps.iter().map(|s| s.action).collect();
        let predicted = predictions(&pnet, &states, &taken)?;
        // Table 1's summary (`PredictionSpread`), for this scene alone.
        let all = score_predictions(&predicted, &events)?.spread;
        println!("{}: {} transitions", scene.source, steps.len());
        println!("  mean prediction {:.4?}, sd over transitions {:.4?}, rate {:.3?}", all.mean, all.sd, all.rate);
        for action in Action::ALL {
            let every = score_predictions(&predictions(&pnet, &states, &vec![action; steps.len()])?, &events)?.spread;
            let (p, e): (Vec<_>, Vec<_>) = predicted
                .iter()
                .copied()
                .zip(events.iter().copied())
                .zip(&taken)
                .filter(|(_, &a)| a == action)
                .map(|(pe, _)| pe)
                .unzip();
            let after = score_predictions(&p, &e)?.spread;
            println!(
                "  every action {action}: mean prediction {:.4?}; rate after the {action} steps {:.3?}",
                every.mean, after.rate
            );
        }
    }
    Ok(())
}
