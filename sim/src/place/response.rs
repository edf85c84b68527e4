//! The human response model: how likely people are to look at the robot, to
//! smile and to take its hand in the next step, given who they are, what they
//! are doing and what the robot did. `docs/simulator.md` has these numbers as
//! tables, each with the sentence of the paper it comes from; change them
//! there and here together.
//!
//! One model for every scene: a scene says who comes to a place, never how
//! people respond, so no scene can be tuned to make a result come out.

use super::person::{Activity, Intent, Person};
use hri_common::Action;

/// Within this distance a person stands in front of the robot (paper 5.3: "in
/// front of the robot"), metres.
pub const NEAR_M: f32 = 1.5;
/// Beyond this distance a person is distant (the wave-hand scenes of Fig. 8).
pub const FAR_M: f32 = 3.5;
/// "In front of the robot" (paper 5.3), where a person can take its hand
/// (stepping up to it): at most this far ahead, metres...
pub const REACH_M: f32 = 1.5;
/// ... and at most this far to either side, metres.
pub const REACH_HALF_WIDTH_M: f32 = 0.8;
/// The robot holds its hand out this long (paper 4.1: "waits at that position
/// for three seconds"); a person who takes it holds it as long.
pub const HANDSHAKE_S: u8 = 3;
/// A person shaking hands looks at the robot at least this long, seconds.
pub const HANDSHAKE_ATTENTION_S: u8 = 5;
/// The robot senses people (sound, motion; paper 4.1) within this distance and
/// can turn to them (LTH, H, HS track the person they address), metres.
pub const SENSE_RANGE_M: f32 = 6.0;
/// The event detector finds faces (eye contact, smiles) up to this distance.
pub const FACE_RANGE_M: f32 = 4.5;
/// People stop responding to the same action again and again (paper 6.4:
/// "after few seconds of interaction, the people stopped responding to the
/// robot actions"): each repeat directed at a person multiplies their
/// response by this. A step is 8 s, so one repeat is already "a few
/// seconds", and "stopped" is taken at its word: a repeated action is
/// answered as seldom as one that does not reach a person ([`IGNORES`]).
pub const HABITUATION: f32 = 0.01;
/// After a handshake a person responds to a second one this much less (6.4:
/// the person who "continues to stand in the same posture" after a
/// handshake): no more than to an offer that does not reach them.
pub const AFTER_GREETING: f32 = 0.01;
/// How many of the people who shook the robot's hand walk on at once (at the
/// start of the step they took it, so the frames of the next state show them
/// turning away); the others are 6.4's person who "continues to stand in the
/// same posture", whom the frames cannot tell from a fresh visitor. 6.4
/// calls it "some cases": most people walk on after a greeting. The author's
/// log has handshakes in 6.6% of its 13,931 steps (914), under a policy that
/// chose HS for most of its greedy steps: had the greeted mostly stayed in
/// front, most of those offers would have met a greeted person.
pub const LEAVES_AFTER_GREETING: f32 = 0.9;
/// How likely a person is to respond to an action that fits them. The
/// paper's premise (6.3): human behaviour is predictable, and Qnet "assigns
/// the highest q-value to the action through which it is most certain about
/// the future". Its Pnet predicted eye contact right 92.3% of the time and
/// smiles 91.9% (Table 1), from frames. An action fits a person when it is
/// the one the evaluators would choose for them ([`super::evaluator::person_label`]),
/// so the fitting action draws a near-certain response.
pub const RESPONDS: f32 = 0.99;
/// A free person puzzled by an action that does not fit them may glance at
/// the robot, may smile, may not: the response to a misfit is uncertain (the
/// premise's other half: the robot is less certain of the future after the
/// wrong action). Uncertain, not random: one in five glances. A predictor
/// that rounds to one decimal counts an event right only below 0.05 or from
/// 0.95, so 0.2 is as wrong to it as a coin's toss; and Table 1's Pnet
/// predicted all three events right 88.9% of the time on random-policy
/// states, three quarters of whose actions are misfits, which a coin's toss
/// on every misfit would not allow (all three right about 0.5 x 3/4 + 1/4 of
/// the time where someone free is in view).
pub const PUZZLED: f32 = 0.2;
/// The response of a busy person, or one going away, to an action that does
/// not fit them (Fig. 6), and the handshake of a person the offer does not
/// fit (within reach, not looking at the robot): a hand is not taken unnoticed.
pub const IGNORES: f32 = 0.01;
/// The Wait action's look around meets the eyes of a free person in view now
/// and then, as often as a misfit puzzles them: waiting fits a state in
/// which nobody free is in view.
pub const NOTICES_A_LOOK_AROUND: f32 = PUZZLED;
/// Engaged: at or above this engagement a person standing in front of the
/// robot keeps looking at it (5.3: "fully engaged ... not only standing in
/// front of the robot but also looking at it"; Fig. 7: "in front of the robot
/// but ... not looking at it" is only mildly engaged), and a party's member
/// who came to it stops talking to the others.
pub const ENGAGED: f32 = 0.4;
/// The height of the robot's offered hand, metres: the HS action pitches the
/// head between it and the person's face, so both are in the frame.
pub const OFFERED_HAND_HEIGHT_M: f32 = 0.95;

/// Distance band of a person from the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Zone {
    Near,
    Mid,
    Far,
}

pub fn zone(distance: f32) -> Zone {
    if distance <= NEAR_M {
        Zone::Near
    } else if distance <= FAR_M {
        Zone::Mid
    } else {
        Zone::Far
    }
}

/// Probability that a person pays the robot attention (looks at it for a few
/// seconds) during a step, before habituation:
/// - the person the robot turned to (LTH, H, HS) answers an action that fits
///   them ([`RESPONDS`]); a free one is puzzled by one that does not
///   ([`PUZZLED`]), a busy one or one going away ignores it ([`IGNORES`];
///   Fig. 6: "people were busy in some activity or people were going away");
/// - a wave and its spoken hello (4.1) also reach everyone else within
///   sensing range: those whom a wave fits answer it (Fig. 8: "distant and
///   ... not looking"), the other free people are puzzled by it, the busy
///   ignore it;
/// - W addresses nobody, but its look around is noticed by free people in
///   view now and then ([`NOTICES_A_LOOK_AROUND`]);
/// - a person behind a camera sees nothing.
pub fn attention_probability(action: Action, role: Role, fits: bool, p: &Person) -> f32 {
    if p.activity == Activity::Camera {
        return 0.0;
    }
    match (action, role) {
        (Action::Wait, Role::InView) if p.activity == Activity::Free && p.intent != Intent::Leaving => {
            NOTICES_A_LOOK_AROUND
        }
        (Action::Wait, _) => 0.0,
        (_, Role::Unreached) => 0.0,
        // A look or an offered hand is meant for one person: nobody else answers it.
        (Action::LookTowardsHuman | Action::Handshake, Role::InView | Role::Sensed) => 0.0,
        (_, _) if fits => RESPONDS,
        (_, _) if p.activity == Activity::Free && p.intent != Intent::Leaving => PUZZLED,
        (_, Role::Addressed) => IGNORES,
        _ => 0.0,
    }
}

/// Who a person is to an action: the one the robot turned to, someone else in
/// the camera's view, or someone else it senses (within 6 m).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Addressed,
    InView,
    Sensed,
    Unreached,
}

/// How many times in a row, just before step `step`, `p` answered `action`
/// directed at them: the count goes on only over consecutive steps with the
/// same action answered; a step without it (another action, another person,
/// a Wait, an action they did not answer) starts it again.
pub fn repeats_before(p: &Person, action: Action, step: u64) -> u8 {
    match p.last_action {
        Some(a) if a == action && p.last_targeted_step + 1 == step => p.repeats.saturating_add(1),
        _ => 0,
    }
}

/// The habituation factor for directing `action` at `p` at step `step`.
pub fn habituation(p: &Person, action: Action, step: u64) -> f32 {
    HABITUATION.powi(repeats_before(p, action, step) as i32)
}

/// Probability that an attentive person also smiles during the step: the
/// fitting action's answer is a look and a smile together (6.3.1: an action
/// "that entices a human to do smile or perform a handshake" is a good
/// interaction), drawn once with [`RESPONDS`]; a puzzled person may smile or not.
pub fn smile_given_attention(fits: bool) -> f32 {
    if fits {
        1.0
    } else {
        SMILES_WHEN_PUZZLED
    }
}

/// Half of the puzzled people who glance at the robot smile at it.
pub const SMILES_WHEN_PUZZLED: f32 = 0.5;

/// Probability of a smile with a handshake ("nice to meet you", 4.1).
pub const SMILE_WITH_HANDSHAKE: f32 = RESPONDS;

/// Probability that `p`, the person the robot offers its hand to, takes it:
/// the offer fits a person standing in front who looks at the robot (paper
/// 5.3: HS when "people were not only standing in front of the robot but
/// also looking at it"), who takes it; one who does not look does not
/// ([`IGNORES`]); someone out of reach or behind a camera never does.
pub fn handshake_probability(p: &Person, fits: bool, step: u64) -> f32 {
    if !in_front_of_robot(p.x, p.y) || p.activity == Activity::Camera {
        return 0.0;
    }
    let base = if fits { RESPONDS } else { IGNORES };
    let greeted = if p.greeted { AFTER_GREETING } else { 1.0 };
    base * habituation(p, Action::Handshake, step) * greeted
}

/// Whether the floor point (x, y) is in front of the robot, within reach of its hand.
pub fn in_front_of_robot(x: f32, y: f32) -> bool {
    y > 0.0 && y <= REACH_M && x.abs() <= REACH_HALF_WIDTH_M
}

/// Engagement gained by paying attention to the robot's action.
pub fn engagement_gain(action: Action) -> f32 {
    match action {
        Action::Wait => 0.0,
        Action::LookTowardsHuman => 0.15,
        Action::WaveHand => 0.2,
        Action::Handshake => 0.1,
    }
}

/// Engagement kept per step by people the robot did not reach.
pub const ENGAGEMENT_DECAY: f32 = 0.95;

/// Spontaneous glances at the robot, per second, by what a person is doing.
/// Rare: a free person in view who glanced at 0.05 a second looked at the
/// robot on 1 - 0.95^8 = 34% of the steps whatever it did, and no predictor
/// could then have reached Table 1's 92.3% for eye contact (the oracle:
/// 0.67-0.89 before this change). Busy people and people going away do not
/// look up (Fig. 6: "busy in some activity", "going away"): whatever the
/// robot does, nothing comes of it, which is what makes waiting fit them.
/// People who came to the robot look at it ([`gaze_per_second`]); the
/// others look when it addresses them.
pub fn glance_per_second(p: &Person) -> f32 {
    // People on their way look where they go (as for the gaze below): only
    // those standing or sitting glance.
    match (p.activity, p.intent) {
        (Activity::Free, Intent::InFront) => 0.002,
        (Activity::Free, Intent::Lingering) if p.arrived => 0.002,
        _ => 0.0,
    }
}

pub fn smile_per_second(p: &Person) -> f32 {
    match (p.activity, p.intent) {
        (_, Intent::Leaving) => 0.01,
        (Activity::Talking, _) => 0.06,
        _ => 0.01,
    }
}

/// Per second, the chance that a person's gaze rests on the robot without any
/// action: an engaged person standing in front of it keeps looking at it
/// (5.3's "fully engaged ... not only standing in front of the robot but also
/// looking at it"); one who is not engaged does not (Fig. 7's "in front of the
/// robot but ... not looking"). People still walking up look where they go,
/// so a newcomer the state's frames could not show does not make eye contact
/// by themselves.
pub fn gaze_per_second(p: &Person) -> f32 {
    if p.activity == Activity::Free && p.intent == Intent::InFront && p.engagement >= ENGAGED {
        1.0
    } else {
        0.0
    }
}

/// After answering an action that fits them, a passer-by or lingering person
/// alone walks up to the robot (6.2, Figs. 7(a), 8(c): people "approaching
/// towards the robot" after it looked or waved at them): part of the answer,
/// as near-certain as the rest of it. A puzzled person hardly ever does.
pub fn approach_after_attention(p: &Person, fits: bool) -> f32 {
    if p.activity != Activity::Free || !matches!(p.intent, Intent::Passing | Intent::Lingering) {
        return 0.0;
    }
    if fits {
        RESPONDS
    } else {
        IGNORES
    }
}

/// Whether a member of a party that walked up to the robot stops talking to
/// the others once in front of it: the engaged do.
pub fn ends_conversation_in_front(p: &Person) -> bool {
    p.engagement >= ENGAGED
}

/// Per step, the chance that a person standing in front of the robot leaves:
/// soon when indifferent, sooner once greeted.
pub fn leave_in_front(p: &Person) -> f32 {
    0.05 + 0.25 * (1.0 - p.engagement.clamp(0.0, 1.0)) + if p.greeted { 0.25 } else { 0.0 }
}

/// Per step, the chance that a phone call or a photo ends.
pub const BUSY_ENDS: f32 = 0.05;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::place::person::{Appearance, Person};

    fn toy_person(activity: Activity, intent: Intent) -> Person {
        let look = Appearance { height: 1.7, clothes: 100, skin: 180, hair: 60 };
        let mut p = Person::at(0, 0.0, 1.0, intent, activity, look);
        p.engagement = 0.8;
        p
    }

    /// The premise (6.3) in closed form: the fitting action is answered with
    /// near certainty, a misfit with a coin's toss, and a repeated or a
    /// second handshake hardly at all.
    #[test]
    fn a_fitting_action_is_answered_with_certainty_and_a_misfit_is_not() {
        let free = toy_person(Activity::Free, Intent::InFront);
        for a in [Action::LookTowardsHuman, Action::WaveHand, Action::Handshake] {
            let fit = attention_probability(a, Role::Addressed, true, &free);
            let misfit = attention_probability(a, Role::Addressed, false, &free);
            assert_eq!((fit, misfit), (RESPONDS, PUZZLED));
            // Certain: within 0.05 of 0 or 1; uncertain: far from both.
            assert!(fit >= 0.95 && fit * smile_given_attention(true) >= 0.95);
            assert!((0.15..=0.85).contains(&misfit) && misfit * smile_given_attention(false) >= 0.05);
            // Busy or going away: a misfit is ignored, with certainty.
            for busy in [toy_person(Activity::Phone, Intent::InFront), toy_person(Activity::Free, Intent::Leaving)] {
                assert!(attention_probability(a, Role::Addressed, false, &busy) < 0.05);
                assert_eq!(attention_probability(a, Role::Addressed, true, &busy), RESPONDS);
            }
        }
        assert_eq!(handshake_probability(&free, true, 1), RESPONDS);
        assert_eq!(handshake_probability(&free, false, 1), IGNORES);
        let mut greeted = free.clone();
        greeted.greeted = true;
        assert!(handshake_probability(&greeted, true, 1) < 0.05);
        let mut offered = free.clone();
        (offered.last_action, offered.last_targeted_step) = (Some(Action::Handshake), 1);
        assert!(handshake_probability(&offered, true, 2) < 0.05, "habituated");
        assert_eq!(handshake_probability(&offered, true, 3), RESPONDS, "a step without it starts the count again");
        let mut far = free.clone();
        far.y = 2.5;
        assert_eq!(handshake_probability(&far, true, 1), 0.0, "out of reach");
    }

    #[test]
    fn a_wave_reaches_the_bystanders_it_fits_and_waiting_reaches_free_people_in_view_now_and_then() {
        let free = toy_person(Activity::Free, Intent::Passing);
        assert_eq!(attention_probability(Action::WaveHand, Role::Sensed, true, &free), RESPONDS);
        assert_eq!(attention_probability(Action::WaveHand, Role::Sensed, false, &free), PUZZLED);
        assert_eq!(attention_probability(Action::WaveHand, Role::Unreached, true, &free), 0.0);
        assert_eq!(attention_probability(Action::LookTowardsHuman, Role::InView, true, &free), 0.0);
        assert_eq!(attention_probability(Action::Wait, Role::InView, false, &free), NOTICES_A_LOOK_AROUND);
        assert_eq!(attention_probability(Action::Wait, Role::Sensed, false, &free), 0.0);
        let talking = toy_person(Activity::Talking, Intent::Lingering);
        assert_eq!(attention_probability(Action::Wait, Role::InView, false, &talking), 0.0);
        let leaving = toy_person(Activity::Free, Intent::Leaving);
        assert_eq!(attention_probability(Action::Wait, Role::InView, false, &leaving), 0.0);
        let camera = toy_person(Activity::Camera, Intent::Lingering);
        assert_eq!(attention_probability(Action::WaveHand, Role::Addressed, false, &camera), 0.0);
        assert_eq!(zone(1.0), Zone::Near);
        assert_eq!(zone(2.0), Zone::Mid);
        assert_eq!(zone(5.0), Zone::Far);
    }
}
