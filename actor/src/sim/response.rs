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
/// can turn to them (LTH, H, HS track the nearest one), metres.
pub const SENSE_RANGE_M: f32 = 6.0;
/// The event detector finds faces (eye contact, smiles) up to this distance.
pub const FACE_RANGE_M: f32 = 4.5;
/// People respond less to the same action again and again (paper 6.4): each
/// repeat directed at a person multiplies their response by this.
pub const HABITUATION: f32 = 0.5;
/// After a handshake a person responds to a second one this much less.
pub const AFTER_GREETING: f32 = 0.3;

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

/// Probability that the person the robot turns to (the nearest one) pays it
/// attention (looks at it for a few seconds) during the step, by action and
/// zone, before receptiveness, engagement and habituation.
pub fn attention_gain(action: Action, zone: Zone) -> f32 {
    use Zone::*;
    match (action, zone) {
        (Action::Wait, _) => 0.0,
        (Action::LookTowardsHuman, Near) => 0.55,
        (Action::LookTowardsHuman, Mid) => 0.40,
        (Action::LookTowardsHuman, Far) => 0.10,
        (Action::WaveHand, Near) => 0.65,
        (Action::WaveHand, Mid) => 0.65,
        (Action::WaveHand, Far) => 0.50,
        (Action::Handshake, Near) => 0.55,
        (Action::Handshake, Mid) => 0.25,
        (Action::Handshake, Far) => 0.0,
    }
}

/// A wave is seen by everyone around, not only the person the robot turned to:
/// the gain for the others within sensing range.
pub fn bystander_gain(action: Action, zone: Zone) -> f32 {
    match (action, zone) {
        (Action::WaveHand, Zone::Near | Zone::Mid) => 0.30,
        (Action::WaveHand, Zone::Far) => 0.20,
        _ => 0.0,
    }
}

/// How open a person is to the robot given what they are doing: a busy person
/// mostly ignores it (DESIGN 8; paper Fig. 6(c), 6(d)).
pub fn receptiveness(p: &Person) -> f32 {
    let by_activity = match p.activity {
        Activity::Free => 1.0,
        Activity::Talking => 0.4,
        Activity::Phone => 0.15,
        Activity::Camera => 0.3,
    };
    let by_intent = if p.intent == Intent::Leaving { 0.3 } else { 1.0 };
    by_activity * by_intent
}

/// Engagement scales every response: from 0.4x (indifferent) to 1x (keen).
pub fn engagement_factor(engagement: f32) -> f32 {
    0.4 + 0.6 * engagement.clamp(0.0, 1.0)
}

/// How many times in a row, just before step `step`, the robot directed
/// `action` at `p`: the count goes on only over consecutive steps with the
/// same action; a step without it (another action, another person, a Wait)
/// starts it again.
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

/// Probability that an attentive person also smiles during the step.
pub fn smile_given_attention(engagement: f32) -> f32 {
    0.15 + 0.45 * engagement.clamp(0.0, 1.0)
}

/// Probability of a smile with a handshake.
pub const SMILE_WITH_HANDSHAKE: f32 = 0.8;

/// Probability that `p` takes the robot's offered hand (HS), if within reach:
/// high for a close person who looks at the robot and is engaged (paper 5.3:
/// HS when "people were not only standing in front of the robot but also
/// looking at it"), low otherwise, never for someone out of reach.
pub fn handshake_probability(p: &Person, looking: bool, step: u64) -> f32 {
    if !in_front_of_robot(p.x, p.y) {
        return 0.0;
    }
    let base = if looking { 0.9 } else { 0.3 };
    let greeted = if p.greeted { AFTER_GREETING } else { 1.0 };
    base * (0.3 + 0.7 * p.engagement.clamp(0.0, 1.0))
        * receptiveness(p)
        * habituation(p, Action::Handshake, step)
        * greeted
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

/// Spontaneous events, per second, by what a person is doing: a passer-by
/// glances at the robot; people in a group smile at each other.
pub fn glance_per_second(p: &Person) -> f32 {
    match (p.activity, p.intent) {
        (Activity::Camera, _) => 0.0,
        (Activity::Phone, _) => 0.01,
        (_, Intent::Leaving) => 0.01,
        (Activity::Talking, _) => 0.02,
        (Activity::Free, Intent::Passing) => 0.04,
        (Activity::Free, _) => 0.05,
    }
}

pub fn smile_per_second(p: &Person) -> f32 {
    match (p.activity, p.intent) {
        (_, Intent::Leaving) => 0.01,
        (Activity::Talking, _) => 0.06,
        _ => 0.01,
    }
}

/// Per second, the chance that a person's engaged gaze rests on the robot
/// without any action: people who came to it look at it.
pub fn gaze_per_second(p: &Person) -> f32 {
    if p.activity != Activity::Free {
        return 0.0;
    }
    let e = p.engagement.clamp(0.0, 1.0);
    match p.intent {
        Intent::InFront => 0.8 * e,
        Intent::Approaching => 0.3 + 0.4 * e,
        Intent::Lingering if p.group.is_none() => 0.15 * e,
        _ => 0.0,
    }
}

/// After attending to the robot, a passer-by or lingering person alone may
/// decide to walk up to it.
pub fn approach_after_attention(p: &Person) -> f32 {
    if p.activity != Activity::Free || !matches!(p.intent, Intent::Passing | Intent::Lingering) {
        return 0.0;
    }
    (p.engagement - 0.3).clamp(0.0, 0.7)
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

    #[test]
    fn waving_reaches_further_than_looking_and_waiting_reaches_nobody() {
        for z in [Zone::Near, Zone::Mid, Zone::Far] {
            assert_eq!(attention_gain(Action::Wait, z), 0.0);
            assert!(attention_gain(Action::WaveHand, z) >= attention_gain(Action::LookTowardsHuman, z));
        }
        assert_eq!(attention_gain(Action::Handshake, Zone::Far), 0.0);
        assert_eq!(zone(1.0), Zone::Near);
        assert_eq!(zone(2.0), Zone::Mid);
        assert_eq!(zone(5.0), Zone::Far);
    }
}
