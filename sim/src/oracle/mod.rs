//! The oracle (docs/design.md §8): what a perfect predictor could know of
//! the simulated place. For each state of a random-policy run it forks the
//! hidden world many times per action, with fresh random streams, and runs
//! the step without rendering. From the forks:
//!
//! - [`ceilings`]: the best possible accuracy of an event predictor (per
//!   event and all three), the majority guess beside it, and the share of
//!   states in which some action's outcome is certain;
//! - [`objectives`]: the expected reward of each action under each reward
//!   (the tables of Table 4 under either rounding, and the direct reward), and
//!   the policy that takes the best: its action shares, its F1 against the
//!   evaluator's labels, its handshake ratio;
//! - the random policy's handshake ratio, and whether eye contact follows the
//!   evaluator's action more than it follows W.
//!
//! Every learned figure of a report is read against these ceilings. The run
//! visits the very states `hri-sim test-set` records for the same scene and
//! seed ([`crate::place::hidden`] steps the world as the environment does).

pub mod cases;
pub mod ceilings;
pub mod forks;
pub mod lone;
pub mod objectives;
pub mod refusals;
pub mod table;
pub mod targets;
pub mod waits;

use crate::place::hidden::{HiddenOutcome, HiddenSim};
use crate::place::SceneConfig;
use crate::policy::{Policy, RandomPolicy};
use ceilings::{EyeContactAfterLabel, LabelPredictability, Predictability};
use forks::{ForkableWorld, StateForks};
use hri_common::reward::{RewardMode, RewardTable, Rounding};
use hri_common::{Action, State};
use lone::{lone_case, LoneSplit};
use objectives::ObjectivePolicy;
use refusals::{HandshakeCase, HandshakeSplit};
use serde::{Deserialize, Serialize};
use waits::{wait_case, WaitSplit};

/// How much to fork.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OracleSettings {
    /// Random-policy steps (states) per scene: the paper's test set has 560.
    pub steps: usize,
    /// Forks per state and action, split in two halves (even, so both are equal).
    pub forks: usize,
    /// Seeds the scene and the policy as `hri-sim test-set --seed` does.
    pub seed: u64,
}

impl Default for OracleSettings {
    fn default() -> Self {
        OracleSettings { steps: 560, forks: 64, seed: 1 }
    }
}

/// Everything the oracle found in one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneOracle {
    pub scene: String,
    pub states: usize,
    pub forks: usize,
    pub predictability: Predictability,
    /// The random policy's expected handshake ratio: the mean over states of
    /// the handshake probability after HS.
    pub random_handshake_ratio: f64,
    /// What the run's own random actions gave: (successful, attempted) handshakes.
    pub random_handshakes_seen: (usize, usize),
    pub eye_contact_after_label: EyeContactAfterLabel,
    /// The HS-labelled states split by why a handshake is taken or refused.
    pub handshake_split: HandshakeSplit,
    /// The best policy of each objective ([`objectives_to_print`], or a report's models).
    pub policies: Vec<ObjectivePolicy>,
    /// The evaluator's label of each state (W..HS), in the run's order.
    pub labels: Vec<Action>,
    /// The best possible and the label-and-action accuracy per label (none
    /// in figures written before they were measured).
    #[serde(default)]
    pub by_label: Vec<LabelPredictability>,
    /// The W-labelled states split by what the people in view do (empty in
    /// figures written before it was measured).
    #[serde(default)]
    pub wait_split: WaitSplit,
    /// The states in which one person alone counts and stands beyond the
    /// near zone, split by their gaze and activity (empty in figures
    /// written before it was measured).
    #[serde(default)]
    pub lone_split: LoneSplit,
}

/// The objectives the command prints: the three tables of Table 4 under
/// each rounding, and the direct reward of Qnet_d.
pub fn objectives_to_print() -> Vec<(String, RewardMode)> {
    let mut out = Vec::new();
    for rounding in [Rounding::OneDecimal, Rounding::Half] {
        for name in ["strict", "neutral", "kind"] {
            let table = RewardTable::named(name).expect("a table of Table 4");
            out.push((format!("{name}, {}", rounding.name()), RewardMode::Intrinsic { table, rounding }));
        }
    }
    out.push(("direct".to_string(), RewardMode::Direct));
    out
}

/// A random-policy run of the hidden world, stepped as the environment of
/// the same scene and seed steps it (an episode ends, the next begins), so
/// that whatever visits its states visits the ones a recording of that
/// seed holds.
pub struct RandomRun {
    sim: HiddenSim,
    policy: RandomPolicy,
    steps: usize,
    done: usize,
}

impl RandomRun {
    pub fn new(config: &SceneConfig, seed: u64, steps: usize) -> RandomRun {
        let mut sim = HiddenSim::new(config.clone(), seed);
        sim.reset();
        RandomRun { sim, policy: RandomPolicy::new(seed), steps, done: 0 }
    }

    /// The random policy's action in the current state; None once `steps` were taken.
    pub fn next_action(&mut self) -> Option<Action> {
        (self.done < self.steps)
            .then(|| self.policy.choose(&State::blank(0)).expect("a random policy does not fail").action)
    }

    /// The hidden world at the current state, with its frames.
    pub fn sim(&self) -> &HiddenSim {
        &self.sim
    }

    /// Executes `action`; a terminal step starts the next episode unless the run is over.
    pub fn step(&mut self, action: Action) -> HiddenOutcome {
        let outcome = self.sim.step(action);
        self.done += 1;
        if outcome.terminal && self.done < self.steps {
            self.sim.reset();
        }
        outcome
    }
}

/// Forks every state of a random-policy run of `config` (nothing rendered).
pub fn fork_scene(config: &SceneConfig, settings: &OracleSettings) -> Vec<StateForks> {
    let mut run = RandomRun::new(config, settings.seed, settings.steps);
    let mut out = Vec::with_capacity(settings.steps);
    while let Some(action) = run.next_action() {
        let i = out.len();
        let sim = run.sim();
        let label = sim.label();
        let world = sim.world().clone();
        // What the state's own frames show, before the step draws the next.
        let w_case = if label == Action::Wait { wait_case(sim.frames()) } else { None };
        let lone = lone_case(sim.frames());
        let outcome = run.step(action);
        let state_seed = settings.seed.wrapping_mul(0x1000_0000_01b3) ^ i as u64;
        let mut forks = StateForks::measure(&world, Some(label), action, outcome.events, settings.forks, state_seed);
        match label {
            Action::Handshake => forks.hs_case = Some(HandshakeCase::of(&world)),
            Action::Wait => forks.w_case = w_case,
            _ => {}
        }
        forks.lone_case = lone;
        out.push(forks);
    }
    out
}

/// Forks the given worlds (e.g. the toy scene's), `settings.forks` times each.
pub fn fork_worlds<W: ForkableWorld>(worlds: &[(W, Option<Action>)], settings: &OracleSettings) -> Vec<StateForks> {
    worlds
        .iter()
        .enumerate()
        .map(|(i, (w, label))| {
            StateForks::measure(w, *label, Action::Wait, Default::default(), settings.forks, settings.seed ^ i as u64)
        })
        .collect()
}

/// The oracle's figures from forked states.
pub fn analyse(scene: &str, states: &[StateForks], forks: usize, objectives: &[(String, RewardMode)]) -> SceneOracle {
    let hs_after_hs: Vec<f64> =
        states.iter().map(|s| s.of(Action::Handshake).event_probabilities()[0] as f64).collect();
    let tried: Vec<&StateForks> = states.iter().filter(|s| s.taken == Action::Handshake).collect();
    SceneOracle {
        scene: scene.to_string(),
        states: states.len(),
        forks,
        predictability: Predictability::of(states),
        random_handshake_ratio: hs_after_hs.iter().sum::<f64>() / hs_after_hs.len().max(1) as f64,
        random_handshakes_seen: (tried.iter().filter(|s| s.events.handshake).count(), tried.len()),
        eye_contact_after_label: EyeContactAfterLabel::of(states),
        handshake_split: HandshakeSplit::of(states),
        policies: objectives.iter().map(|(name, r)| ObjectivePolicy::of(name, *r, states)).collect(),
        labels: states.iter().map(|s| s.label.unwrap_or(Action::Wait)).collect(),
        by_label: LabelPredictability::of(states),
        wait_split: WaitSplit::of(states.iter().filter_map(|s| s.w_case.as_ref())),
        lone_split: LoneSplit::of(states.iter().filter_map(|s| s.lone_case)),
    }
}

/// Forks and analyses one scene.
pub fn scene_oracle(
    config: &SceneConfig,
    settings: &OracleSettings,
    objectives: &[(String, RewardMode)],
) -> SceneOracle {
    analyse(&config.name, &fork_scene(config, settings), settings.forks, objectives)
}

#[cfg(test)]
mod tests {
    use super::forks::ToyWorld;
    use super::*;
    use crate::place::SimEnvironment;
    use crate::record::collect;
    use hri_common::NUM_EVENTS;

    #[test]
    fn the_oracle_visits_the_states_the_environment_shows() {
        // The same scene and seed as a recorded (rendered) random-policy run:
        // the same actions, events and labels, state by state, across an episode's end.
        let mut config = SceneConfig::preset("reception").unwrap();
        config.episode.steps = 12;
        let settings = OracleSettings { steps: 30, forks: 2, seed: 4 };
        let forked = fork_scene(&config, &settings);
        let mut env = SimEnvironment::new(config, 100, 4);
        let (steps, _) = collect(&mut env, &mut RandomPolicy::new(4), 30).unwrap();
        assert_eq!(forked.len(), steps.len());
        for (f, s) in forked.iter().zip(&steps) {
            assert_eq!(
                (f.taken, f.events, f.label),
                (s.action, s.events, s.label),
                "step {} of episode {}",
                s.index,
                s.episode
            );
        }
    }

    /// The toy scene's rules (toy_scene.rs) in closed form, for states with a
    /// person with probability `f`: W gives eye contact with 1/2, LTH and H
    /// give eye contact and a smile with 1/2, HS all three; nobody, nothing.
    #[test]
    fn the_oracle_on_the_toy_scene_matches_the_closed_form() {
        let f = 0.7;
        let worlds: Vec<(ToyWorld, Option<Action>)> =
            (0..2000).map(|i| (ToyWorld { person: (i % 10) < 7 }, None)).collect();
        let settings = OracleSettings { steps: worlds.len(), forks: 64, seed: 5 };
        let states = fork_worlds(&worlds, &settings);
        let o = analyse("toy", &states, settings.forks, &objectives_to_print());
        let p = &o.predictability;
        let close = |what: &str, got: f64, want: f64| assert!((got - want).abs() < 0.01, "{what}: {got} vs {want}");
        // All three: nobody 1; a person: HS 1, W / LTH / H 1/2 each.
        close("best, all three", p.best.all, (1.0 - f) + f * (0.25 + 0.75 * 0.5));
        close("best, handshake", p.best.events[0], 1.0);
        close("best, eye contact", p.best.events[1], 1.0 - f * 0.25 * 0.5);
        close("best, smile", p.best.events[2], 1.0 - f * 0.5 * 0.5);
        // The most frequent triple is "nothing": nobody, or W without eye contact.
        close("majority, all three", p.majority.all, (1.0 - f) + f * 0.25 * 0.5);
        close("majority, handshake", p.majority.events[0], 1.0 - f * 0.25);
        close("confident states (HS is certain with a person, anything without)", p.confident_states, 1.0);
        close("random handshake ratio", o.random_handshake_ratio, f);
        let policy = |name: &str| o.policies.iter().find(|p| p.name == name).unwrap();
        // Neutral: with a person only HS predicts all three (reward 1); under
        // half rounding W / LTH / H get 1 half the time (0.5), under one-decimal
        // their 1/2 event is never right (#C = 2: 0). Nobody: all tie, W.
        for rounding in ["one-decimal", "half"] {
            let neutral = policy(&format!("neutral, {rounding}"));
            close("neutral's HS share", neutral.shares[3], f);
            close("neutral's W share", neutral.shares[0], 1.0 - f);
            close("HS's value", neutral.mean_value[3], 1.0);
        }
        close("W's neutral value, half", policy("neutral, half").mean_value[0], (1.0 - f) + f * 0.5);
        close("W's neutral value, one-decimal", policy("neutral, one-decimal").mean_value[0], 1.0 - f);
        // Kind, one-decimal: W with a person gets #C = 2 (0.9), HS 1.
        close("W's kind value, one-decimal", policy("kind, one-decimal").mean_value[0], (1.0 - f) + f * 0.9);
        // Direct: HS succeeds with every person (1), never without (-0.1).
        let direct = policy("direct");
        close("direct HS value", direct.mean_value[3], f - 0.1 * (1.0 - f));
        close("direct HS share", direct.shares[3], f);
        assert_eq!(direct.handshake_ratio, Some(1.0));
        assert!(direct.f1_micro().is_none(), "no labels in the toy scene");
    }

    /// The label-and-action predictor on the toy scene, in closed form. With
    /// no label it knows only the action; a person is there with f = 0.7:
    /// W brings eye contact with f/2; LTH and H eye contact with f and a
    /// smile with f/2 (the likeliest triple, eye contact with or without a
    /// smile, has f/2); HS all three with f. With a label that says whether
    /// a person is there it is the best predictor, which knows no more.
    #[test]
    fn the_label_and_action_predictor_knows_what_the_label_tells() {
        let f = 0.7;
        let person = |i: usize| (i % 10) < 7;
        let close = |what: &str, got: f64, want: f64| assert!((got - want).abs() < 0.01, "{what}: {got} vs {want}");
        let settings = OracleSettings { steps: 2000, forks: 64, seed: 5 };
        let unlabelled: Vec<(ToyWorld, Option<Action>)> =
            (0..2000).map(|i| (ToyWorld { person: person(i) }, None)).collect();
        let p = analyse("toy", &fork_worlds(&unlabelled, &settings), settings.forks, &[]).predictability;
        let l = p.label_and_action;
        close("all three", l.all, ((1.0 - f / 2.0) + 2.0 * f / 2.0 + f) / 4.0);
        close("handshake", l.events[0], (3.0 + f) / 4.0);
        close("eye contact", l.events[1], ((1.0 - f / 2.0) + 3.0 * f) / 4.0);
        close("smile", l.events[2], (1.0 + 2.0 * (1.0 - f / 2.0) + f) / 4.0);
        let labelled: Vec<(ToyWorld, Option<Action>)> = (0..2000)
            .map(|i| {
                (ToyWorld { person: person(i) }, Some(if person(i) { Action::LookTowardsHuman } else { Action::Wait }))
            })
            .collect();
        let o = analyse("toy", &fork_worlds(&labelled, &settings), settings.forks, &[]);
        let p = o.predictability;
        close("labelled, all three", p.label_and_action.all, p.best.all);
        // By label: nobody (W) is certain; a person (LTH) is HS's 1 and the others' 1/2.
        let [w, lth] = [o.by_label[0], o.by_label[1]];
        assert_eq!((w.label, w.states, lth.label, lth.states), (Action::Wait, 600, Action::LookTowardsHuman, 1400));
        close("W's best", w.best.all, 1.0);
        close("W's label and action", w.label_and_action.all, 1.0);
        close("LTH's best", lth.best.all, 0.25 + 0.75 * 0.5);
        close("LTH's label and action", lth.label_and_action.all, 0.25 + 0.75 * 0.5);
        for j in 0..NUM_EVENTS {
            close("labelled, one event", p.label_and_action.events[j], p.best.events[j]);
        }
    }

    #[test]
    fn a_preset_is_forked_in_seconds() {
        // Not a timing test: a smoke test that a realistic size runs and sums up.
        let config = SceneConfig::preset("cafeteria").unwrap();
        let o = scene_oracle(&config, &OracleSettings { steps: 60, forks: 16, seed: 1 }, &objectives_to_print());
        assert_eq!(o.states, 60);
        let p = &o.predictability;
        assert!(p.best.all >= p.majority.all - 0.05 && p.best.all <= 1.0, "{p:?}");
        assert!(o.policies.iter().all(|q| (q.shares.iter().sum::<f64>() - 1.0).abs() < 1e-9));
        assert_eq!(o.labels.len(), 60);
        // The labels' parts add up to the place: the pooled figures are their weighted means.
        assert_eq!(o.by_label.iter().map(|l| l.states).sum::<usize>(), 60);
        let mean = |f: &dyn Fn(&LabelPredictability) -> f64| {
            o.by_label.iter().map(|l| l.states as f64 * f(l)).sum::<f64>() / 60.0
        };
        assert!((mean(&|l| l.best.all) - p.best.all).abs() < 1e-9);
        assert!((mean(&|l| l.label_and_action.all) - p.label_and_action.all).abs() < 1e-9);
    }
}
