//! The learning test: on toy data whose events depend on a visible feature and
//! the action, Pnet learns to predict them and Qnet comes to prefer the action
//! whose outcome is predictable.
//!
//! The algorithm and network are the paper's, at the smallest frame size, with
//! Pnet's loss summed over the minibatch (the author's code), and two settings
//! raised so that it learns in about a minute instead of hours: Pnet's SGD
//! learning rate (0.002 on the sum, 0.05 on the mean, instead of 0.00025) and
//! Qnet's RMSprop rate (0.001 instead of 0.00025).
//!
//! The reward rounds at 0.5. Under the paper's one-decimal rounding an event
//! counts as predicted only once Pnet is confident (below 0.05 or from 0.95),
//! so the reward is -0.1 everywhere until then: measured on this test, the
//! mean reward of the five phases was -0.1, -0.1, -0.1, -0.078, -0.028, with
//! Pnet at 0.64 against the majority's 0.32, and Qnet had not yet turned to HS.
//! Five phases are what a test can afford; the paper run uses one-decimal.

use hri_common::reward::{RewardMode, RewardTable, Rounding};
use hri_common::{Action, State};
use hri_learner::backend::candle::CandleBackend;
use hri_learner::replay_memory::InMemoryReplay;
use hri_learner::trainer::Trainer;
use hri_learner::{PnetLoss, RmsPropConfig, TrainConfig};
use hri_tests::{greedy_actions, pnet_accuracy_and_majority_baseline, toy_steps, TEST_FRAME_SIZE};

#[test]
fn pnet_beats_the_majority_baseline_and_qnet_prefers_the_predictable_action() {
    let (train, _) = toy_steps(2000, 100, 1);
    let (held_out, persons) = toy_steps(300, 100, 2);
    let memory = InMemoryReplay::from_steps(train).unwrap();
    let config = TrainConfig {
        frame_size: TEST_FRAME_SIZE,
        replays_per_episode: 2,
        minibuffer_size: 800,
        minibatch_size: 25,
        pnet_lr: 0.002,
        pnet_loss: PnetLoss::Sum,
        qnet_rmsprop: RmsPropConfig { lr: 0.001, ..RmsPropConfig::default() },
        reward: RewardMode::intrinsic(RewardTable::NEUTRAL).with_rounding(Rounding::Half),
        seed: 3,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(CandleBackend::new(TEST_FRAME_SIZE, 3).unwrap(), config).unwrap();
    let before = greedy_actions(trainer.backend().qnet(), &person_states(&held_out, &persons));
    let mut history = Vec::new();
    for _ in 0..5 {
        history.push(trainer.learning_phase(&memory).unwrap());
    }
    let (accuracy, baseline) = pnet_accuracy_and_majority_baseline(trainer.backend().pnet(), &held_out);
    let after = greedy_actions(trainer.backend().qnet(), &person_states(&held_out, &persons));
    let share = |a: &[Action]| a.iter().filter(|&&x| x == Action::Handshake).count() as f64 / a.len() as f64;
    let summary = format!(
        "pnet accuracy {accuracy:.3} vs majority {baseline:.3}; HS share with a person in view {:.3} -> {:.3}; history {:?}",
        share(&before),
        share(&after),
        history.iter().map(|s| (s.pnet_loss, s.pnet_accuracy_all, s.mean_reward)).collect::<Vec<_>>()
    );
    eprintln!("{summary}");
    // The rules allow 74% at best and the majority triple is ~39%.
    assert!(accuracy > baseline + 0.2, "{summary}");
    assert!(share(&after) > 0.8, "{summary}");
    assert!(share(&after) > share(&before) + 0.3, "{summary}");
}

fn person_states<'a>(steps: &'a [hri_common::Step], persons: &[bool]) -> Vec<&'a State> {
    steps.iter().zip(persons).filter(|(_, p)| **p).map(|(s, _)| &s.state).collect()
}
