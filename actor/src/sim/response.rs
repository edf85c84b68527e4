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
/// People stop responding to the same action again and again (paper 6.4:
/// "after few seconds of interaction, the people stopped responding to the
/// robot actions"): each repeat directed at a person multiplies their
/// response by this. A step is 8 s, so one repeat is already "a few seconds".
pub const HABITUATION: f32 = 0.1;
/// After a handshake a person responds to a second one this much less (6.4:
/// the person who "continues to stand in the same posture" after a handshake).
pub const AFTER_GREETING: f32 = 0.1;
/// How likely a person is to respond to an action that fits them, and to one
/// that does not. The paper's premise (6.3.1): human behaviour is
/// predictable, and Qnet "assigns the highest q-value to the action through
/// which it is most certain about the future". Its Pnet predicted eye contact
/// right 92.3% of the time and smiles 91.9% (Table 1), from frames: the
/// responses of its world were at least that certain. `docs/simulator.md`
/// gives the before and after.
pub const RESPONDS: f32 = 0.95;
pub const IGNORES: f32 = 0.05;
/// Engaged: at or above this engagement a person who came to the robot keeps
/// looking at it, smiles back when it addresses them, and comes over after
/// attending to it (5.3: "fully engaged ... not only standing in front of the
/// robot but also looking at it"; Fig. 7: "in front of the robot but ... not
/// looking at it" is only mildly engaged).
pub const ENGAGED: f32 = 0.4;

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
/// attention (looks at it for a few seconds) during the step, by action,
/// zone and whether they were `looking` at the robot when it began, before
/// receptiveness and habituation. An action that fits the person is answered
/// ([`RESPONDS`]), one that does not is mostly not ([`IGNORES`]):
/// - LTH fits people near the robot and people further away who already
///   look at it (6.2, Fig. 7: "people were gazing at the robot from distance
///   or people were in front of the robot"; "a softer way of gaining
///   people's attention");
/// - H fits everyone the robot senses, the distant too (Fig. 8: "distant and
///   ... not looking"; "a stronger way of getting the people's attention");
/// - HS, a raised arm, is noticed in front of the robot only;
/// - W addresses nobody.
pub fn attention_gain(action: Action, zone: Zone, looking: bool) -> f32 {
    use Zone::*;
    match (action, zone) {
        (Action::Wait, _) => 0.0,
        (Action::LookTowardsHuman, Near) => RESPONDS,
        (Action::LookTowardsHuman, Mid | Far) if looking => RESPONDS,
        (Action::LookTowardsHuman, Mid | Far) => IGNORES,
        (Action::WaveHand, _) => RESPONDS,
        (Action::Handshake, Near) => RESPONDS,
        (Action::Handshake, Mid) => IGNORES,
        (Action::Handshake, Far) => 0.0,
    }
}

/// A wave and a hello are seen and heard by everyone around, not only the
/// person the robot turned to: the gain for the others within sensing range.
pub fn bystander_gain(action: Action, _zone: Zone) -> f32 {
    match action {
        Action::WaveHand => RESPONDS,
        _ => 0.0,
    }
}

/// How open a person is to the robot given what they are doing: busy people
/// and people going away do not respond (paper Fig. 6: "people were busy in
/// some activity or people were going away from the robot", the scenes in
/// which waiting is right; Fig. 6(c): "a discussion between two people ...
/// the agent decides to wait").
pub fn receptiveness(p: &Person, action: Action) -> f32 {
    let by_activity = match p.activity {
        Activity::Free => 1.0,
        // The wave comes with a spoken hello (4.1: "wave hand and says
        // Hello", "a stronger way of getting the people's attention", 6.2):
        // a conversation hears it; a silent look or a raised arm it ignores.
        Activity::Talking if action == Action::WaveHand => 1.0,
        Activity::Talking | Activity::Phone => 0.03,
        // The face is behind the camera: nothing to see, whatever they do.
        Activity::Camera => 0.0,
    };
    let by_intent = if p.intent == Intent::Leaving { 0.03 } else { 1.0 };
    by_activity * by_intent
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

/// Probability that an attentive person also smiles during the step: an
/// engaged person smiles back (6.3.1: an action "that entices a human to do
/// smile or perform a handshake" is a good interaction), an indifferent one
/// rarely does.
pub fn smile_given_attention(engagement: f32) -> f32 {
    if engagement >= ENGAGED {
        RESPONDS
    } else {
        IGNORES
    }
}

/// Probability of a smile with a handshake ("nice to meet you", 4.1).
pub const SMILE_WITH_HANDSHAKE: f32 = RESPONDS;

/// Probability that `p` takes the robot's offered hand (HS), if within reach:
/// a person standing in front who looks at the robot when it raises its arm
/// takes it (paper 5.3: HS when "people were not only standing in front of
/// the robot but also looking at it"; the premise of 6.3), one who does not
/// look mostly does not, someone out of reach never.
pub fn handshake_probability(p: &Person, looking: bool, step: u64) -> f32 {
    if !in_front_of_robot(p.x, p.y) {
        return 0.0;
    }
    let base = if looking { RESPONDS } else { IGNORES };
    let greeted = if p.greeted { AFTER_GREETING } else { 1.0 };
    base * receptiveness(p, Action::Handshake) * habituation(p, Action::Handshake, step) * greeted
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
/// 0.67-0.89 before this change). People who came to the robot look at it
/// ([`gaze_per_second`]); the others look when it addresses them.
pub fn glance_per_second(p: &Person) -> f32 {
    match (p.activity, p.intent) {
        (Activity::Camera, _) => 0.0,
        (Activity::Phone | Activity::Talking, _) | (_, Intent::Leaving) => 0.001,
        (Activity::Free, _) => 0.002,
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
/// action: an engaged person who came to it (approaching it, or standing in
/// front of it) keeps looking at it (5.3's "fully engaged"); one who is not
/// engaged does not (Fig. 7's "in front of the robot but ... not looking").
pub fn gaze_per_second(p: &Person) -> f32 {
    let came = matches!(p.intent, Intent::InFront | Intent::Approaching);
    if p.activity == Activity::Free && came && p.engagement >= ENGAGED {
        1.0
    } else {
        0.0
    }
}

/// After attending to the robot, a passer-by or lingering person alone
/// walks up to it when engaged (6.2, Figs. 7(a), 8(c): people "approaching
/// towards the robot" after it looked or waved at them), and rarely otherwise.
pub fn approach_after_attention(p: &Person) -> f32 {
    if p.activity != Activity::Free || !matches!(p.intent, Intent::Passing | Intent::Lingering) {
        return 0.0;
    }
    if p.engagement >= ENGAGED {
        0.9
    } else {
        0.1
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

    #[test]
    fn waving_reaches_further_than_looking_and_waiting_reaches_nobody() {
        for z in [Zone::Near, Zone::Mid, Zone::Far] {
            for looking in [false, true] {
                assert_eq!(attention_gain(Action::Wait, z, looking), 0.0);
                let (wave, look) = (
                    attention_gain(Action::WaveHand, z, looking),
                    attention_gain(Action::LookTowardsHuman, z, looking),
                );
                assert!(wave >= look);
            }
        }
        // LTH fits the near and those who already look; a distant person who does not look ignores it.
        assert_eq!(attention_gain(Action::LookTowardsHuman, Zone::Mid, true), RESPONDS);
        assert_eq!(attention_gain(Action::LookTowardsHuman, Zone::Mid, false), IGNORES);
        assert_eq!(attention_gain(Action::Handshake, Zone::Far, true), 0.0);
        assert_eq!(zone(1.0), Zone::Near);
        assert_eq!(zone(2.0), Zone::Mid);
        assert_eq!(zone(5.0), Zone::Far);
    }
}
