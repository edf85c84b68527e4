//! The simulated place, second by second: people arrive in parties, pass,
//! approach, linger and leave; the robot's head turns; the light changes. An
//! interaction step is `SECONDS_PER_STEP` seconds: the robot's action starts
//! it ([`World::begin_step`] draws how people respond), the seconds pass
//! ([`World::tick`]), and [`World::end_step`] lets people change their minds.

use super::camera::{
    pitch_towards, Camera, HeadPose, CAMERA_HEIGHT_M, FIELD_OF_VIEW, HEAD_PITCH_DOWN, HEAD_PITCH_UP, HEAD_YAW_LIMIT,
    WAIT_PITCH_UP,
};
use super::evaluator;
use super::person::{Activity, Appearance, Intent, Person, Placed};
use super::render::FrameView;
use super::response::{self as model, Role};
use super::scene_config::SceneConfig;
use hri_common::{Action, FRAMES_PER_STATE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One frame per second, a state's 8 frames per step (docs/design.md §8).
pub const SECONDS_PER_STEP: usize = FRAMES_PER_STATE;

/// How far inside the frame's edge the HS action keeps the face, in the
/// camera's row units (height over distance; a head is about 0.23 m tall).
const FACE_MARGIN: f32 = 0.12;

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
    /// Follow a person, pitched between their face and the robot's offered
    /// hand (HS), so that the frames show both.
    Offer(u32),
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
    /// People whom the action fits (their own label is the action).
    pub fitted: Vec<u32>,
    /// The person who took the robot's hand, if any.
    pub handshake_by: Option<u32>,
}

/// The person HS would be offered to, as the hidden world knows them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandshakeContext {
    /// In the camera's view at the state's last frame.
    pub in_view: bool,
    /// Standing within reach of the robot's hand.
    pub in_reach: bool,
    pub leaving: bool,
    pub greeted: bool,
    /// HS offered to them in the steps just before.
    pub repeats: u8,
    /// Looking at the robot when the step begins.
    pub looking: bool,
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
    /// The views of the last `SECONDS_PER_STEP` seconds, oldest first: the
    /// state the robot decides on, which people's response reads (who is seen
    /// looking, whom the robot addresses) as the evaluator does.
    recent: Vec<FrameView>,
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
            recent: Vec::with_capacity(SECONDS_PER_STEP),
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
        self.recent.clear();
        self.head = HeadPose::default();
        // The place lives as it does between the robot's steps: people also
        // leave the robot, finish their calls.
        let idle = StepPlan {
            action: Action::Wait,
            target: None,
            head: HeadGoal::Hold,
            attended: vec![],
            fitted: vec![],
            handshake_by: None,
        };
        for s in 1..=self.config.episode.warmup_s {
            if s % SECONDS_PER_STEP == 1 {
                self.change_minds(&idle);
            }
            self.tick(HeadGoal::Hold);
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

    /// The views of the last seconds (the state's frames), oldest first.
    pub fn recent(&self) -> &[FrameView] {
        &self.recent
    }

    /// Each person's label as the evaluator reads it from the state's frames
    /// (W for anyone the last frame does not show), by index into `people`.
    fn labels(&self) -> Vec<Action> {
        let Some(last) = self.recent.last() else { return vec![Action::Wait; self.people.len()] };
        self.people
            .iter()
            .map(|p| match last.people.iter().find(|q| q.id == p.id) {
                Some(q) => evaluator::person_label(last, q, evaluator::looking(&self.recent, p.id)),
                None => Action::Wait,
            })
            .collect()
    }

    /// Whether `p` can be sensed and turned to.
    fn sensed(p: &Person) -> bool {
        p.distance() <= model::SENSE_RANGE_M && p.bearing().abs() <= HEAD_YAW_LIMIT + FIELD_OF_VIEW / 2.0
    }

    /// The person the robot turns to for `action` (LTH, H, HS; nobody for W):
    /// the one the evaluators' label of the state is about, the most engaging
    /// person in its frames (the nearest labelled HS, else LTH, else H among
    /// those it senses: HS goes to the one in front who looks, not to whoever
    /// stands nearest), else the nearest person it senses.
    pub fn addressed(&self, action: Action) -> Option<u32> {
        self.addressed_with(action, &self.labels())
    }

    fn addressed_with(&self, action: Action, labels: &[Action]) -> Option<u32> {
        if action == Action::Wait {
            return None;
        }
        let nearest = |wanted: &dyn Fn(Action) -> bool| {
            self.people
                .iter()
                .zip(labels)
                .filter(|(p, l)| Self::sensed(p) && wanted(**l))
                .min_by(|(a, _), (b, _)| a.distance().total_cmp(&b.distance()))
                .map(|(p, _)| p.id)
        };
        // The person the state's label is about: the most engaging one.
        let most = [Action::Handshake, Action::LookTowardsHuman, Action::WaveHand]
            .into_iter()
            .find_map(|l| nearest(&|x| x == l));
        most.or_else(|| nearest(&|_| true))
    }

    /// Starts a step with `action`: where the head goes, who responds how,
    /// then who changes their mind. Both are drawn before the step's seconds,
    /// so whatever people decide shows in the frames of the next state.
    pub fn begin_step(&mut self, action: Action) -> StepPlan {
        self.step_count += 1;
        let step = self.step_count;
        let labels = self.labels();
        let target = self.addressed_with(action, &labels);
        let head = match (action, target) {
            (Action::Wait, _) => HeadGoal::Look(HeadPose {
                yaw: self.rng.random_range(-HEAD_YAW_LIMIT..=HEAD_YAW_LIMIT),
                pitch: self.rng.random_range(HEAD_PITCH_DOWN..=WAIT_PITCH_UP),
            }),
            (Action::Handshake, Some(id)) => HeadGoal::Offer(id),
            (_, Some(id)) => HeadGoal::Track(id),
            // Nobody to turn to: the head goes back to its rest pose, straight
            // ahead, where newcomers walk in.
            (_, None) => HeadGoal::Look(HeadPose::default()),
        };
        let in_view: Vec<bool> = self
            .people
            .iter()
            .map(|p| p.distance() <= model::SENSE_RANGE_M && Camera::in_view(p.bearing(), self.head.yaw))
            .collect();
        let mut plan = StepPlan { action, target, head, attended: Vec::new(), fitted: Vec::new(), handshake_by: None };
        for i in 0..self.people.len() {
            let p = &self.people[i];
            let fits = labels[i] == action;
            let role = if Some(p.id) == target {
                Role::Addressed
            } else if in_view[i] {
                Role::InView
            } else if p.distance() <= model::SENSE_RANGE_M {
                Role::Sensed
            } else {
                Role::Unreached
            };
            let targeted = role == Role::Addressed;
            let habit = if targeted { model::habituation(p, action, step) } else { 1.0 };
            let attend = model::attention_probability(action, role, fits, p) * habit;
            let hand =
                if targeted && action == Action::Handshake { model::handshake_probability(p, fits, step) } else { 0.0 };
            let (u_attend, u_smile, u_hand, u_hand_smile) = (
                self.rng.random::<f32>(),
                self.rng.random::<f32>(),
                self.rng.random::<f32>(),
                self.rng.random::<f32>(),
            );
            let (dur, smile_dur) =
                (for_seconds(self.rng.random_range(3..=6u8)), for_seconds(self.rng.random_range(2..=4u8)));
            let p = &mut self.people[i];
            let answered = u_attend < attend || u_hand < hand;
            if fits {
                plan.fitted.push(p.id);
            }
            if u_attend < attend {
                p.attention_ticks = p.attention_ticks.max(dur);
                p.engagement = (p.engagement + model::engagement_gain(action)).min(1.0);
                // A look around is not meant for anyone: whoever notices it is puzzled.
                if u_smile < model::smile_given_attention(fits && action != Action::Wait) {
                    p.smile_ticks = p.smile_ticks.max(smile_dur);
                }
                plan.attended.push(p.id);
            } else if p.intent != Intent::InFront {
                // Someone who came to the robot stays as engaged until they go
                // (a decision the frames show); interest elsewhere fades.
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
            // Habituation counts the interactions in a row (6.4: "after few
            // seconds of interaction"): an action the person did not answer
            // starts the count again.
            if targeted && answered {
                p.repeats = model::repeats_before(p, action, step);
                p.last_action = Some(action);
                p.last_targeted_step = step;
            } else if targeted {
                (p.last_action, p.repeats) = (None, 0);
            }
        }
        self.change_minds(&plan);
        plan
    }

    /// People decide to come over, to leave, to put the phone away: at the
    /// start of a step, after they responded to its action, so that the
    /// frames of the next state show the change before it changes how they
    /// respond (a person who decided to leave turns away inside them, and
    /// answers the next action as someone leaving).
    fn change_minds(&mut self, plan: &StepPlan) {
        for i in 0..self.people.len() {
            let (u_approach, u_leave, u_busy) =
                (self.rng.random::<f32>(), self.rng.random::<f32>(), self.rng.random::<f32>());
            let spot = self.front_spot(0);
            let exit = self.exit_for(i);
            let p = &mut self.people[i];
            let just_greeted = plan.handshake_by == Some(p.id);
            let fitted = plan.attended.contains(&p.id) && plan.fitted.contains(&p.id);
            if plan.attended.contains(&p.id) && u_approach < model::approach_after_attention(p, fitted) {
                p.intent = Intent::Approaching;
                p.goal = spot;
                p.group = None;
            }
            let leaves = if just_greeted { model::LEAVES_AFTER_GREETING } else { model::leave_in_front(p) };
            if (p.intent == Intent::InFront || just_greeted) && u_leave < leaves {
                p.intent = Intent::Leaving;
                p.goal = exit;
            }
            if just_greeted {
                p.greeted = true;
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
            let draws = SecondDraws::draw(&mut self.rng);
            let p = &mut self.people[i];
            draws.express(p);
            move_person(p, exit, now, depth);
        }
        self.people.retain(|p| {
            p.x.abs() <= half_w + 1.5 && p.y <= depth + 1.5 && !(p.intent == Intent::Leaving && (p.x, p.y) == p.goal)
        });
        self.turn_head(goal);
        if self.recent.len() == SECONDS_PER_STEP {
            self.recent.remove(0);
        }
        let view = self.view();
        self.recent.push(view);
    }

    /// Turns the head as `goal` says, this second (a person it follows who
    /// has left leaves it where it is).
    fn turn_head(&mut self, goal: HeadGoal) {
        match goal {
            HeadGoal::Hold => {}
            HeadGoal::Look(h) => self.head = h,
            HeadGoal::Track(id) | HeadGoal::Offer(id) => {
                if let Some(p) = self.people.iter().find(|p| p.id == id) {
                    let d = p.distance();
                    let pitch = match goal {
                        HeadGoal::Offer(_) => offer_pitch(p, d),
                        _ => pitch_towards(p.face_height(), d),
                    };
                    self.head = HeadPose { yaw: p.bearing().clamp(-HEAD_YAW_LIMIT, HEAD_YAW_LIMIT), pitch };
                }
            }
        }
    }

    /// What decides a handshake offered now: the person HS would go to, in
    /// the state the robot decides on (the oracle's split of refusals).
    pub fn handshake_context(&self) -> Option<HandshakeContext> {
        let id = self.addressed(Action::Handshake)?;
        let p = self.people.iter().find(|p| p.id == id)?;
        Some(HandshakeContext {
            in_view: Camera::in_view(p.bearing(), self.head.yaw),
            in_reach: !p.walking() && model::in_front_of_robot(p.x, p.y),
            leaving: p.intent == Intent::Leaving,
            greeted: p.greeted,
            repeats: model::repeats_before(p, Action::Handshake, self.step_count + 1),
            looking: evaluator::looking(&self.recent, p.id),
        })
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

    /// How a person lingering at (x, y), standing still with `activity`
    /// and `facing`, is seen in one frame (for tests).
    #[cfg(test)]
    pub fn standing_pose(
        &mut self,
        x: f32,
        y: f32,
        activity: Activity,
        facing: super::person::Facing,
    ) -> super::person::PersonPose {
        let mut p = self.new_person(x, y, Intent::Lingering, activity).pose();
        (p.facing, p.stride) = (facing, None);
        p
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
        let mut p = Person::at(id, x, y, intent, activity, look);
        p.engagement = engagement;
        p.speed = speed;
        p.side_sign = side_sign;
        p.stride_phase = self.rng.random_range(0.0..std::f32::consts::TAU);
        p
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

/// The head's pitch while offering the hand to `p`, `d` metres away: halfway
/// between the face and the hand, both in the frame for anyone within reach
/// (57 degrees of view).
fn offer_pitch(p: &Person, d: f32) -> f32 {
    // Rows are linear in height over distance (camera.rs), and
    // the frame spans the field of view in those units.
    let rise = |z: f32| (z - CAMERA_HEIGHT_M) / d.max(0.2);
    let face = rise(p.face_height());
    let halfway = (face + rise(model::OFFERED_HAND_HEIGHT_M)) / 2.0;
    // The face first: kept inside the frame, a head's height from its edge.
    let t = halfway.max(face - (FIELD_OF_VIEW / 2.0 - FACE_MARGIN));
    t.atan().clamp(HEAD_PITCH_DOWN, HEAD_PITCH_UP)
}

/// What one person's second draws, drawn before anything of theirs changes.
struct SecondDraws {
    /// Uniform draws: glance, smile, gaze, stride, speaking.
    uniform: [f32; 5],
    /// How long a glance that starts lasts, seconds.
    glance: u8,
    /// How long a smile that starts lasts, seconds.
    smile: u8,
}

impl SecondDraws {
    /// Draws one person's second from `rng`.
    fn draw(rng: &mut ChaCha8Rng) -> SecondDraws {
        let uniform: [f32; 5] = std::array::from_fn(|_| rng.random());
        let (glance, smile) = (rng.random_range(1..=2u8), rng.random_range(1..=3u8));
        SecondDraws { uniform, glance, smile }
    }

    /// The person's face and body this second: counters count down, glances,
    /// smiles, gaze and speech start or stop, a walker's stride moves on.
    fn express(&self, p: &mut Person) {
        let draws = &self.uniform;
        for t in [&mut p.attention_ticks, &mut p.glance_ticks, &mut p.smile_ticks, &mut p.hand_ticks] {
            *t = t.saturating_sub(1);
        }
        if p.glance_ticks == 0 && draws[0] < model::glance_per_second(p) {
            p.glance_ticks = self.glance;
        }
        if p.smile_ticks == 0 && draws[1] < model::smile_per_second(p) {
            p.smile_ticks = self.smile;
        }
        p.gazing = draws[2] < model::gaze_per_second(p);
        // Talkers take turns: each second, each speaks or listens.
        p.speaking = draws[4] < 0.5;
        if p.walking() {
            p.stride_phase += 2.1 + draws[3];
        }
    }
}

/// Moves `p` for one second as their intent says, at `now`; `exit` is where
/// they walk out, `depth` the depth of the place.
fn move_person(p: &mut Person, exit: (f32, f32), now: u64, depth: f32) {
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
        // Whoever answers the robot (a look, a handshake) stays for
        // it, even if they then walk on.
        Intent::Leaving if p.hand_ticks > 0 || p.attention_ticks > 0 => {}
        Intent::Approaching | Intent::Lingering | Intent::Leaving => walk_to_goal(p),
    }
}

/// One second's walk of `p` towards their goal, arriving there if it is
/// within a stride.
fn walk_to_goal(p: &mut Person) {
    let (dx, dy) = (p.goal.0 - p.x, p.goal.1 - p.y);
    let dist = dx.hypot(dy);
    if dist <= p.speed {
        (p.x, p.y) = p.goal;
        arrive(p);
    } else {
        p.x += dx / dist * p.speed;
        p.y += dy / dist * p.speed;
        if p.intent != Intent::Leaving && dx.abs() > 0.05 {
            p.side_sign = dx.signum();
        }
    }
}

/// What `p` does on reaching their goal: someone approaching now stands in
/// front of the robot, someone lingering turns to their party.
fn arrive(p: &mut Person) {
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

    /// One engaged, free person standing in front of the robot, too tall for
    /// a level camera to see their face (so the evaluators' label is LTH, and
    /// stays LTH when they look at the robot); the state's frames recorded.
    fn visitor(world: &mut World) -> u32 {
        // Sitting there a while (not standing in front, who may leave at any step).
        let mut p = world.new_person(0.0, 1.0, Intent::Lingering, Activity::Free);
        (p.engagement, p.look.height, p.arrived) = (0.8, 1.9, true);
        let id = p.id;
        world.people.push(p);
        for _ in 0..SECONDS_PER_STEP {
            world.tick(HeadGoal::Hold);
        }
        id
    }

    /// Who sits at their spot: a party talking and someone on the phone, once
    /// there; not a free person or a photographer, nor anyone on the way,
    /// going or coming over, nor someone who put the phone away. Seated,
    /// the face is lower by the seated drop, in the frames' poses too.
    #[test]
    fn a_party_and_a_phone_sit_at_their_spot_and_get_up_to_go() {
        use super::super::person::{seated_drop, PersonPose, Placed};
        let mut w = quiet_world(3);
        let mut at_spot = |activity| {
            let mut p = w.new_person(1.0, 3.0, Intent::Lingering, activity);
            p.arrived = true;
            p
        };
        let sits: Vec<bool> =
            [Activity::Talking, Activity::Phone, Activity::Free, Activity::Camera].map(|a| at_spot(a).seated()).into();
        assert_eq!(sits, [true, true, false, false]);
        let talker = at_spot(Activity::Talking);
        let pose = talker.pose();
        assert!(pose.seated);
        let standing_face = PersonPose { seated: false, ..pose }.face_height();
        assert!((standing_face - pose.face_height() - seated_drop(talker.look.height)).abs() < 1e-6);
        assert!((pose.face_height() - talker.face_height()).abs() < 1e-6);
        for intent in [Intent::Leaving, Intent::Approaching, Intent::Passing] {
            assert!(!Person { intent, ..talker.clone() }.seated(), "{intent:?}");
        }
        assert!(!Person { arrived: false, ..talker.clone() }.seated(), "on the way to the spot");
        let phone = at_spot(Activity::Phone);
        assert!(!Person { activity: Activity::Free, ..phone }.seated(), "the phone put away");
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
                // Keep the visitor as they were (engaged, sitting there): only habituation varies.
                let p = &mut w.people[0];
                (p.engagement, p.intent, p.x, p.y, p.goal) = (0.8, Intent::Lingering, 0.0, 1.0, (0.0, 1.0));
                plan.attended.contains(&id)
            };
            first += attended(&mut w, Action::LookTowardsHuman) as usize;
            attended(&mut w, Action::LookTowardsHuman);
            attended(&mut w, Action::LookTowardsHuman);
            fourth += attended(&mut w, Action::LookTowardsHuman) as usize;
            attended(&mut w, Action::WaveHand);
            after_break += attended(&mut w, Action::LookTowardsHuman) as usize;
        }
        // Expected: 0.99 at first (LTH fits a person in front who is not seen
        // looking), 0.01^3 of that at the 4th in a row, back after the break.
        assert!((380..=400).contains(&first), "{first}");
        assert!(fourth * 4 < first, "{fourth} vs {first}");
        assert!(after_break * 10 > first * 7, "{after_break} vs {first}");
    }

    /// A person standing at (x, y), `height` tall, with `engagement`: in
    /// front of the robot (`Intent::InFront`, who may decide to leave at any
    /// step) or, with `stays`, for a while (lingering there).
    fn standing(world: &mut World, x: f32, y: f32, height: f32, engagement: f32, activity: Activity) -> u32 {
        standing_as(world, x, y, height, engagement, activity, false)
    }

    fn standing_as(
        w: &mut World,
        x: f32,
        y: f32,
        height: f32,
        engagement: f32,
        activity: Activity,
        stays: bool,
    ) -> u32 {
        let mut p = w.new_person(x, y, if stays { Intent::Lingering } else { Intent::InFront }, activity);
        (p.look.height, p.engagement, p.arrived) = (height, engagement, stays);
        let id = p.id;
        w.people.push(p);
        id
    }

    fn run_step(w: &mut World, a: Action) -> StepPlan {
        let plan = w.begin_step(a);
        for _ in 0..SECONDS_PER_STEP {
            w.tick(plan.head);
        }
        plan
    }

    fn label_of(w: &World, id: u32) -> Action {
        let last = w.recent().last().unwrap();
        let pose = last.people.iter().find(|q| q.id == id).unwrap();
        evaluator::person_label(last, pose, evaluator::looking(w.recent(), id))
    }

    #[test]
    fn hs_goes_to_the_person_the_label_is_about() {
        let mut w = quiet_world(1);
        // Nearer: busy with a phone, not looking. Further: engaged, looking.
        let busy = standing(&mut w, 0.3, 0.8, 1.7, 0.1, Activity::Phone);
        let looking = standing(&mut w, -0.3, 1.15, 1.7, 0.8, Activity::Free);
        for _ in 0..SECONDS_PER_STEP {
            w.tick(HeadGoal::Hold);
        }
        assert_eq!(evaluator::evaluator_label(w.recent()), Action::Handshake);
        assert_eq!((label_of(&w, busy), label_of(&w, looking)), (Action::Wait, Action::Handshake));
        for a in [Action::Handshake, Action::LookTowardsHuman, Action::WaveHand] {
            assert_eq!(w.addressed(a), Some(looking), "{a:?}");
        }
        assert_eq!(w.handshake_context().map(|c| (c.in_reach, c.looking)), Some((true, true)));
        assert_eq!(w.begin_step(Action::Handshake).target, Some(looking));
    }

    #[test]
    fn lth_h_and_hs_bring_the_addressed_face_into_the_frame() {
        for (x, y, height) in [(0.0, 0.7, 1.9), (0.4, 1.0, 1.6), (-2.0, 3.0, 1.75), (3.0, 3.5, 1.7), (0.6, 0.75, 1.85)]
        {
            for a in [Action::LookTowardsHuman, Action::WaveHand, Action::Handshake] {
                let mut w = quiet_world(2);
                w.head = HeadPose { yaw: -0.9, pitch: -0.15 };
                let id = standing_as(&mut w, x, y, height, 0.1, Activity::Free, true);
                for _ in 0..SECONDS_PER_STEP {
                    w.tick(HeadGoal::Hold);
                }
                let plan = run_step(&mut w, a);
                assert_eq!(plan.target, Some(id));
                let last = w.recent().last().unwrap();
                let p = last.people.iter().find(|q| q.id == id).unwrap();
                assert!(
                    crate::place::detector::face_in_frame(last, p),
                    "{a:?} at ({x}, {y}), {height} m: {:?}",
                    last.head
                );
                if a == Action::Handshake && model::in_front_of_robot(x, y) && height < 1.8 {
                    // The offered hand too, where the face leaves room for it.
                    assert!(Camera::sees(last.head, x, y, model::OFFERED_HAND_HEIGHT_M), "hand at ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn a_decision_to_leave_shows_in_the_frames_before_it_changes_the_response() {
        let mut seen = 0;
        for seed in 0..60 {
            let mut w = quiet_world(seed);
            let id = standing(&mut w, 0.0, 1.1, 1.7, 0.8, Activity::Free);
            for _ in 0..SECONDS_PER_STEP {
                w.tick(HeadGoal::Hold);
            }
            assert_eq!(label_of(&w, id), Action::Handshake, "looking, in front");
            let plan = w.begin_step(Action::Handshake);
            let p = w.people.iter().find(|p| p.id == id).unwrap();
            if plan.handshake_by != Some(id) || p.intent != Intent::Leaving {
                continue;
            }
            seen += 1;
            // The decision is taken with the handshake, before the step's
            // seconds: its frames (the next state) show the person turning
            // away and walking, and the evaluators label them W.
            for _ in 0..SECONDS_PER_STEP {
                w.tick(plan.head);
            }
            // (They may be out of the room by the last frame.)
            let shown: Vec<_> =
                w.recent().iter().filter_map(|v| v.people.iter().find(|q| q.id == id).copied()).collect();
            let last = shown.last().unwrap();
            assert_eq!(last.facing, crate::place::person::Facing::Away);
            assert!(last.stride.is_some());
            assert_eq!(evaluator::evaluator_label(w.recent()), Action::Wait);
            // Only then does it change the response: the next action meets someone going away.
            if let Some(p) = w.people.iter().find(|p| p.id == id) {
                for a in [Action::LookTowardsHuman, Action::WaveHand, Action::Handshake] {
                    assert!(model::attention_probability(a, Role::Addressed, false, p) <= model::IGNORES);
                }
            }
        }
        // 0.99 take the hand and 0.9 of them walk on: most seeds show it.
        assert!(seen >= 40, "{seen} of 60");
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
