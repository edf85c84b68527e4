//! The simulated place, second by second: people arrive in parties, pass,
//! approach, linger and leave; the robot's head turns; the light changes. An
//! interaction step is `SECONDS_PER_STEP` seconds: the robot's action starts
//! it ([`World::begin_step`] draws how people respond), the seconds pass
//! ([`World::tick`]), and [`World::end_step`] lets people change their minds.

use super::camera::{pitch_towards, HeadPose, FIELD_OF_VIEW, HEAD_PITCH_DOWN, HEAD_YAW_LIMIT, WAIT_PITCH_UP};
use super::person::{Activity, Appearance, Facing, Intent, Person};
use super::render::FrameView;
use super::response::{self as model, zone};
use super::scene_config::SceneConfig;
use hri_common::{Action, FRAMES_PER_STATE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One frame per second, a state's 8 frames per step (docs/design.md §8).
pub const SECONDS_PER_STEP: usize = FRAMES_PER_STATE;

/// A counter for something that lasts `s` seconds from the step's first
/// frame: counters count down at the start of each second, before its frame.
fn for_seconds(s: u8) -> u8 {
    s + 1
}

/// What the robot's head does during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadGoal {
    /// Stay where it is.
    Hold,
    /// Turn to a fixed pose (the Wait action's random look).
    Look(HeadPose),
    /// Follow a person's face.
    Track(u32),
}

/// What an action set in motion for one step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepPlan {
    pub action: Action,
    /// The person the robot turned to (LTH, H, HS: the nearest one it senses).
    pub target: Option<u32>,
    pub head: HeadGoal,
    /// People who paid attention to the robot because of the action.
    pub attended: Vec<u32>,
    /// The person who took the robot's hand, if any.
    pub handshake_by: Option<u32>,
}

/// Cloning a world copies its random stream too: [`World::fork`] gives a copy
/// its own.
#[derive(Clone)]
pub struct World {
    config: SceneConfig,
    pub people: Vec<Person>,
    pub head: HeadPose,
    /// Seconds since the world was created.
    pub time_s: u64,
    step_count: u64,
    next_id: u32,
    next_group: u32,
    light_level: f32,
    light_phase: f32,
    rng: ChaCha8Rng,
}

impl World {
    pub fn new(config: SceneConfig, seed: u64) -> World {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0x0077_6f72_6c64); // "world"
        let light_phase = rng.random_range(0.0..std::f32::consts::TAU);
        World {
            config,
            people: Vec::new(),
            head: HeadPose::default(),
            time_s: 0,
            step_count: 0,
            next_id: 0,
            next_group: 0,
            light_level: 1.0,
            light_phase,
            rng,
        }
    }

    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// A copy of this instant of the world that draws from its own random
    /// stream `fork`: what could happen next, one of many ways (the oracle).
    /// Forks with different numbers differ in every later draw; the world
    /// itself is untouched.
    pub fn fork(&self, fork: u64) -> World {
        let mut copy = self.clone();
        copy.rng = ChaCha8Rng::seed_from_u64(fork);
        copy.rng.set_stream(0x666f_726b); // "fork"
        copy
    }

    /// Empties the place and lets it fill for the configured warm-up, head straight ahead.
    pub fn reset(&mut self) {
        self.people.clear();
        self.head = HeadPose::default();
        // The place lives as it does between the robot's steps: people also
        // leave the robot, finish their calls.
        let idle =
            StepPlan { action: Action::Wait, target: None, head: HeadGoal::Hold, attended: vec![], handshake_by: None };
        for s in 1..=self.config.episode.warmup_s {
            self.tick(HeadGoal::Hold);
            if s % SECONDS_PER_STEP == 0 {
                self.end_step(&idle);
            }
        }
    }

    /// The frame of this second.
    pub fn view(&self) -> FrameView {
        let l = &self.config.lighting;
        let t = self.time_s as f32;
        let drift = 1.0 + l.drift * (std::f32::consts::TAU * t / l.drift_period_s + self.light_phase).sin();
        FrameView {
            head: self.head,
            light: l.brightness * drift * self.light_level,
            people: self.people.iter().map(Person::pose).collect(),
        }
    }

    /// Starts a step with `action`: where the head goes, and who responds how.
    pub fn begin_step(&mut self, action: Action) -> StepPlan {
        self.step_count += 1;
        let step = self.step_count;
        let target = match action {
            Action::Wait => None,
            _ => self.nearest_sensed(),
        };
        let head = match (action, target) {
            (Action::Wait, _) => HeadGoal::Look(HeadPose {
                yaw: self.rng.random_range(-HEAD_YAW_LIMIT..=HEAD_YAW_LIMIT),
                pitch: self.rng.random_range(HEAD_PITCH_DOWN..=WAIT_PITCH_UP),
            }),
            (_, Some(id)) => HeadGoal::Track(id),
            (_, None) => HeadGoal::Hold,
        };
        let mut plan = StepPlan { action, target, head, attended: Vec::new(), handshake_by: None };
        for i in 0..self.people.len() {
            let p = &self.people[i];
            let targeted = Some(p.id) == target;
            let d = p.distance();
            let looking = p.facing() == Facing::Robot;
            let gain = if targeted {
                model::attention_gain(action, zone(d), looking)
            } else if d <= model::SENSE_RANGE_M {
                model::bystander_gain(action, zone(d))
            } else {
                0.0
            };
            let habit = if targeted { model::habituation(p, action, step) } else { 1.0 };
            let attend = gain * model::receptiveness(p, action) * habit;
            let hand = if targeted && action == Action::Handshake {
                model::handshake_probability(p, looking, step)
            } else {
                0.0
            };
            let (u_attend, u_smile, u_hand, u_hand_smile) = (
                self.rng.random::<f32>(),
                self.rng.random::<f32>(),
                self.rng.random::<f32>(),
                self.rng.random::<f32>(),
            );
            let (dur, smile_dur) =
                (for_seconds(self.rng.random_range(3..=6u8)), for_seconds(self.rng.random_range(2..=4u8)));
            let p = &mut self.people[i];
            if u_attend < attend {
                p.attention_ticks = p.attention_ticks.max(dur);
                p.engagement = (p.engagement + model::engagement_gain(action)).min(1.0);
                if u_smile < model::smile_given_attention(p.engagement) {
                    p.smile_ticks = p.smile_ticks.max(smile_dur);
                }
                plan.attended.push(p.id);
            } else {
                p.engagement *= model::ENGAGEMENT_DECAY;
            }
            if u_hand < hand {
                // The robot holds its arm up for three seconds (paper 4.1).
                p.hand_ticks = for_seconds(model::HANDSHAKE_S);
                p.attention_ticks = p.attention_ticks.max(for_seconds(model::HANDSHAKE_ATTENTION_S));
                if u_hand_smile < model::SMILE_WITH_HANDSHAKE {
                    p.smile_ticks = p.smile_ticks.max(smile_dur);
                }
                plan.handshake_by = Some(p.id);
            }
            if targeted {
                p.repeats = model::repeats_before(p, action, step);
                p.last_action = Some(action);
                p.last_targeted_step = step;
            }
        }
        plan
    }

    /// After the step's seconds: people decide to come over, to leave, to put the phone away.
    pub fn end_step(&mut self, plan: &StepPlan) {
        for i in 0..self.people.len() {
            let (u_approach, u_leave, u_busy) =
                (self.rng.random::<f32>(), self.rng.random::<f32>(), self.rng.random::<f32>());
            let spot = self.front_spot(0);
            let exit = self.exit_for(i);
            let p = &mut self.people[i];
            if plan.handshake_by == Some(p.id) {
                p.greeted = true;
            }
            if plan.attended.contains(&p.id) && u_approach < model::approach_after_attention(p) {
                p.intent = Intent::Approaching;
                p.goal = spot;
                p.group = None;
            }
            if p.intent == Intent::InFront && u_leave < model::leave_in_front(p) {
                p.intent = Intent::Leaving;
                p.goal = exit;
            }
            if matches!(p.activity, Activity::Phone | Activity::Camera) && u_busy < model::BUSY_ENDS {
                p.activity = Activity::Free;
            }
        }
    }

    /// One second passes.
    pub fn tick(&mut self, goal: HeadGoal) {
        self.time_s += 1;
        let l = &self.config.lighting;
        if self.rng.random::<f32>() < l.changes_per_hour / 3600.0 {
            self.light_level = self.rng.random_range(0.75..1.25);
        }
        if self.rng.random::<f32>() < self.config.arrivals.parties_per_minute / 60.0 {
            self.spawn_party();
        }
        let (half_w, depth) = (self.config.area.width_m / 2.0, self.config.area.depth_m);
        let now = self.time_s;
        for i in 0..self.people.len() {
            let exit = self.exit_for(i);
            let draws: [f32; 5] = std::array::from_fn(|_| self.rng.random());
            let (glance, smile) = (self.rng.random_range(1..=2u8), self.rng.random_range(1..=3u8));
            let p = &mut self.people[i];
            for t in [&mut p.attention_ticks, &mut p.glance_ticks, &mut p.smile_ticks, &mut p.hand_ticks] {
                *t = t.saturating_sub(1);
            }
            if p.glance_ticks == 0 && draws[0] < model::glance_per_second(p) {
                p.glance_ticks = glance;
            }
            if p.smile_ticks == 0 && draws[1] < model::smile_per_second(p) {
                p.smile_ticks = smile;
            }
            p.gazing = draws[2] < model::gaze_per_second(p);
            if p.walking() {
                p.stride_phase += 2.1 + draws[3];
            }
            match p.intent {
                Intent::Passing => {
                    p.x += p.velocity.0;
                    p.y = (p.y + p.velocity.1).clamp(0.8, depth);
                }
                Intent::InFront => {}
                Intent::Lingering if p.arrived => {
                    if now >= p.leave_at {
                        p.intent = Intent::Leaving;
                        p.goal = exit;
                    }
                }
                Intent::Approaching | Intent::Lingering | Intent::Leaving => {
                    let (dx, dy) = (p.goal.0 - p.x, p.goal.1 - p.y);
                    let dist = dx.hypot(dy);
                    if dist <= p.speed {
                        (p.x, p.y) = p.goal;
                        match p.intent {
                            Intent::Approaching => {
                                p.intent = Intent::InFront;
                                // A party came to see the robot: its engaged members
                                // end their conversation and turn to it; the others
                                // keep talking (Fig. 6(c): "a discussion between two
                                // people, standing in front of the robot").
                                if p.activity == Activity::Talking && model::ends_conversation_in_front(p) {
                                    p.activity = Activity::Free;
                                }
                            }
                            Intent::Lingering => {
                                p.arrived = true;
                                if let Some((cx, _)) = p.party_centre {
                                    // Turn to the others of the party.
                                    p.side_sign = if cx >= p.x { 1.0 } else { -1.0 };
                                }
                            }
                            _ => {}
                        }
                    } else {
                        p.x += dx / dist * p.speed;
                        p.y += dy / dist * p.speed;
                        if p.intent != Intent::Leaving && dx.abs() > 0.05 {
                            p.side_sign = dx.signum();
                        }
                    }
                }
            }
        }
        self.people.retain(|p| {
            p.x.abs() <= half_w + 1.5 && p.y <= depth + 1.5 && !(p.intent == Intent::Leaving && (p.x, p.y) == p.goal)
        });
        match goal {
            HeadGoal::Hold => {}
            HeadGoal::Look(h) => self.head = h,
            HeadGoal::Track(id) => {
                if let Some(p) = self.people.iter().find(|p| p.id == id) {
                    self.head = HeadPose {
                        yaw: p.bearing().clamp(-HEAD_YAW_LIMIT, HEAD_YAW_LIMIT),
                        pitch: pitch_towards(p.face_height(), p.distance()),
                    };
                }
            }
        }
    }

    /// The nearest person the robot can sense and turn to.
    fn nearest_sensed(&self) -> Option<u32> {
        self.people
            .iter()
            .filter(|p| {
                p.distance() <= model::SENSE_RANGE_M && p.bearing().abs() <= HEAD_YAW_LIMIT + FIELD_OF_VIEW / 2.0
            })
            .min_by(|a, b| a.distance().total_cmp(&b.distance()))
            .map(|p| p.id)
    }

    /// Where someone coming to the robot stops: in front of it, within reach.
    fn front_spot(&mut self, k: usize) -> (f32, f32) {
        let x = self.rng.random_range(-0.25..0.25) + 0.55 * k as f32 * if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        (x.clamp(-1.2, 1.2), self.rng.random_range(0.7..1.0) + 0.15 * k as f32)
    }

    /// Where person `i` walks out: to the nearer side, or away to the back when
    /// straight ahead. A party decides from its centre, so it leaves together.
    fn exit_for(&self, i: usize) -> (f32, f32) {
        let p = &self.people[i];
        let (half_w, depth) = (self.config.area.width_m / 2.0, self.config.area.depth_m);
        let (cx, _) = p.party_centre.unwrap_or((p.x, p.y));
        if cx.abs() >= 0.5 {
            (cx.signum() * (half_w + 2.0), p.y)
        } else {
            (p.x, depth + 2.0)
        }
    }

    fn appearance(&mut self) -> Appearance {
        Appearance {
            height: self.rng.random_range(1.55..1.90),
            clothes: self.rng.random_range(45..=220),
            skin: self.rng.random_range(140..=215),
            hair: self.rng.random_range(45..=120),
        }
    }

    /// A person at (x, y) with the given intent and activity, engagement drawn from the scene.
    pub fn new_person(&mut self, x: f32, y: f32, intent: Intent, activity: Activity) -> Person {
        let pc = &self.config.people;
        let engagement =
            (pc.engagement_mean + self.rng.random_range(-1.0..=1.0) * pc.engagement_spread).clamp(0.0, 1.0);
        let speed = self.rng.random_range(pc.walking_speed[0]..=pc.walking_speed[1]);
        let look = self.appearance();
        let side_sign = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let id = self.next_id;
        self.next_id += 1;
        Person {
            id,
            group: None,
            x,
            y,
            goal: (x, y),
            speed,
            velocity: (0.0, 0.0),
            intent,
            activity,
            engagement,
            attention_ticks: 0,
            glance_ticks: 0,
            smile_ticks: 0,
            hand_ticks: 0,
            gazing: false,
            greeted: false,
            last_action: None,
            last_targeted_step: 0,
            repeats: 0,
            party_centre: None,
            leave_at: u64::MAX,
            arrived: false,
            stride_phase: self.rng.random_range(0.0..std::f32::consts::TAU),
            side_sign,
            look,
        }
    }

    fn spawn_party(&mut self) {
        let a = &self.config.arrivals;
        let size = 1 + weighted(&mut self.rng, &a.party_size_weights);
        if self.people.len() + size > a.max_people {
            return;
        }
        let pc = self.config.people.clone();
        let intent = [Intent::Passing, Intent::Approaching, Intent::Lingering]
            [weighted(&mut self.rng, &[pc.pass_weight, pc.approach_weight, pc.linger_weight])];
        let (half_w, depth) = (self.config.area.width_m / 2.0, self.config.area.depth_m);
        let group = (size > 1).then(|| {
            self.next_group += 1;
            self.next_group
        });
        let side = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let speed = self.rng.random_range(pc.walking_speed[0]..=pc.walking_speed[1]);
        let leave_at = self.time_s + (self.rng.random_range(pc.linger_minutes[0]..=pc.linger_minutes[1]) * 60.0) as u64;
        let (y_lane, x_entry) = (self.rng.random_range(1.0..depth), self.rng.random_range(-half_w..half_w));
        let spot = (
            self.rng.random_range(-0.6..0.6) * (half_w - 1.0),
            self.rng.random_range(1.6..(depth - 0.5).clamp(1.7, 5.0)),
        );
        let drift = self.rng.random_range(-0.1..0.1);
        for k in 0..size {
            let activity = if size > 1 {
                Activity::Talking
            } else {
                let u: f32 = self.rng.random();
                if u < pc.phone_share {
                    Activity::Phone
                } else if u < pc.phone_share + pc.camera_share {
                    Activity::Camera
                } else {
                    Activity::Free
                }
            };
            let offset = 0.6 * k as f32;
            let (x, y) = match intent {
                Intent::Passing => (-side * (half_w + 0.5 + offset * 0.3), (y_lane + offset).min(depth)),
                Intent::Approaching => ((x_entry + offset).clamp(-half_w, half_w), depth),
                _ => (side * (half_w + 0.5), (spot.1 + offset * 0.3).min(depth)),
            };
            let front = self.front_spot(k);
            let mut p = self.new_person(x, y, intent, activity);
            p.group = group;
            p.speed = speed;
            p.leave_at = leave_at;
            match intent {
                Intent::Passing => {
                    p.velocity = (side * speed, drift);
                    p.side_sign = side;
                }
                Intent::Approaching => p.goal = front,
                _ => {
                    // A party stands in a small circle around the spot.
                    let (angle, r) = (std::f32::consts::TAU * k as f32 / size as f32, if size > 1 { 1.0 } else { 0.0 });
                    p.goal = (spot.0 + 0.5 * r * angle.cos(), spot.1 + 0.4 * r * angle.sin());
                    if size > 1 {
                        p.party_centre = Some(spot);
                    }
                }
            }
            self.people.push(p);
        }
    }
}

/// Index drawn with probability proportional to `weights` (not all zero).
fn weighted(rng: &mut ChaCha8Rng, weights: &[f32]) -> usize {
    let total: f32 = weights.iter().sum();
    let mut u = rng.random::<f32>() * total;
    for (i, w) in weights.iter().enumerate() {
        if u < *w {
            return i;
        }
        u -= w;
    }
    weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet_world(seed: u64) -> World {
        let mut c = SceneConfig::preset("reception").unwrap();
        c.arrivals.parties_per_minute = 0.0;
        World::new(c, seed)
    }

    /// One engaged, free person standing in front of the robot.
    fn visitor(world: &mut World) -> u32 {
        let mut p = world.new_person(0.0, 1.0, Intent::InFront, Activity::Free);
        p.engagement = 0.8;
        let id = p.id;
        world.people.push(p);
        id
    }

    #[test]
    fn people_respond_less_to_the_same_action_again_and_again() {
        // Over many seeded worlds: how often the visitor attends to the 1st and
        // to the 4th LTH in a row, and to an LTH after a wave (no longer in a row).
        let (mut first, mut fourth, mut after_break) = (0, 0, 0);
        for seed in 0..400 {
            let mut w = quiet_world(seed);
            let id = visitor(&mut w);
            let attended = |w: &mut World, a: Action| {
                let plan = w.begin_step(a);
                for _ in 0..SECONDS_PER_STEP {
                    w.tick(plan.head);
                }
                w.people[0].engagement = 0.8; // keep engagement fixed: only habituation varies
                plan.attended.contains(&id)
            };
            first += attended(&mut w, Action::LookTowardsHuman) as usize;
            attended(&mut w, Action::LookTowardsHuman);
            attended(&mut w, Action::LookTowardsHuman);
            fourth += attended(&mut w, Action::LookTowardsHuman) as usize;
            attended(&mut w, Action::WaveHand);
            after_break += attended(&mut w, Action::LookTowardsHuman) as usize;
        }
        // Expected: 0.95 at first (LTH fits a person in front), 0.1^3 of that
        // at the 4th in a row, back after the break.
        assert!((360..=395).contains(&first), "{first}");
        assert!(fourth * 4 < first, "{fourth} vs {first}");
        assert!(after_break * 10 > first * 7, "{after_break} vs {first}");
    }

    #[test]
    fn a_party_gathers_faces_its_centre_and_leaves_together() {
        let mut c = SceneConfig::preset("common-room").unwrap();
        c.arrivals.parties_per_minute = 60.0;
        c.arrivals.party_size_weights = [0.0, 0.0, 1.0, 0.0];
        c.people.pass_weight = 0.0;
        c.people.approach_weight = 0.0;
        c.people.linger_weight = 1.0;
        c.people.linger_minutes = [1.0, 1.0];
        c.arrivals.max_people = 3;
        let mut w = World::new(c, 4);
        while w.people.len() < 3 {
            w.tick(HeadGoal::Hold);
        }
        w.config.arrivals.parties_per_minute = 0.0;
        let group = w.people[0].group;
        assert!(group.is_some() && w.people.iter().all(|p| p.group == group));
        for _ in 0..30 {
            w.tick(HeadGoal::Hold);
        }
        let centre = w.people[0].party_centre.unwrap();
        for p in &w.people {
            assert!(p.arrived && p.activity == Activity::Talking);
            assert_eq!(p.side_sign, if centre.0 >= p.x { 1.0 } else { -1.0 });
        }
        while w.time_s < 62 {
            w.tick(HeadGoal::Hold);
        }
        let goals: Vec<f32> = w.people.iter().map(|p| p.goal.0.signum()).collect();
        assert!(w.people.len() == 3 && w.people.iter().all(|p| p.intent == Intent::Leaving));
        assert!(goals.windows(2).all(|g| g[0] == g[1]) || w.people.iter().all(|p| p.goal.1 > 7.0), "{goals:?}");
    }
}
