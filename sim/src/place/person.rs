//! A person in the simulated place: where they are and where they go, what
//! they are doing, where they look, and the hidden engagement with the robot
//! that the robot's actions change.

use hri_common::Action;

/// What a person came to do; it changes with the robot's actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Intent {
    /// Walking through the area, across the robot's view.
    Passing,
    /// Walking up to the robot, to stand in front of it.
    Approaching,
    /// Standing in front of the robot, within reach of its hand.
    InFront,
    /// Going to a spot in the room (a table, a sofa) and staying there a while.
    Lingering,
    /// Walking out of the area.
    Leaving,
}

/// What keeps a person busy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activity {
    /// Nothing: free to look at the robot.
    Free,
    /// Looking down at a phone.
    Phone,
    /// Holding a camera up in front of the face (taking pictures, of the robot or not).
    Camera,
    /// Talking with the others of their party.
    Talking,
}

/// Where a person's face points, as the robot's camera sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Facing {
    /// Looking at the robot: both eyes visible.
    Robot,
    /// Turned aside (to a companion, along the way): a profile, no eyes.
    Side,
    /// The back of the head.
    Away,
    /// Looking down (at a phone): hair and chin, no eyes.
    Down,
    /// The face hidden behind a camera.
    Covered,
}

/// How a person looks: fixed for their visit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Appearance {
    /// Body height, metres.
    pub height: f32,
    /// Gray values (albedo) of clothes, skin and hair.
    pub clothes: u8,
    pub skin: u8,
    pub hair: u8,
}

/// Everything the renderer, the event detector and the evaluator need to know
/// about a person at one instant (one frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonPose {
    pub id: u32,
    /// Position on the floor, metres: x across (robot at 0, + to its right), y ahead.
    pub x: f32,
    pub y: f32,
    pub facing: Facing,
    /// For a profile: +1 when the face turns toward +x in the image, -1 otherwise.
    pub side_sign: f32,
    pub smiling: bool,
    /// Legs apart in a walking stride: the phase in radians, or None standing still.
    pub stride: Option<f32>,
    /// The right hand held out (taking the robot's hand).
    pub hand_out: bool,
    /// Talking this second (the mouth open, in profile to the party).
    pub speaking: bool,
    /// Sitting at a table at their spot ([`Person::seated`]).
    pub seated: bool,
    pub activity: Activity,
    pub intent: Intent,
    pub look: Appearance,
}

/// Someone on the floor as the robot sees them: where they stand and how
/// tall they are give their distance, bearing and face height, for the
/// person of the hidden world and their pose in a frame alike.
pub trait Placed {
    /// Position on the floor, metres: x across (robot at 0, + to its right), y ahead.
    fn floor(&self) -> (f32, f32);
    fn look(&self) -> &Appearance;
    /// Sitting at a table ([`Person::seated`]): the head is lower.
    fn seated(&self) -> bool;

    /// Distance from the robot on the floor, metres.
    fn distance(&self) -> f32 {
        let (x, y) = self.floor();
        x.hypot(y)
    }

    /// Bearing from the robot's body axis, radians, + to the right.
    fn bearing(&self) -> f32 {
        let (x, y) = self.floor();
        x.atan2(y)
    }

    /// Height of the centre of the face, metres.
    fn face_height(&self) -> f32 {
        let h = self.look().height;
        h - FACE_BELOW_TOP_M - if self.seated() { seated_drop(h) } else { 0.0 }
    }
}

/// Where on a person's body a part sits standing (heights as fractions of body height).
pub const HIP: f32 = 0.48;
pub const SHOULDER: f32 = 0.82;

/// The height of a seat, metres: a seated person's hips are here.
pub const SEAT_HEIGHT_M: f32 = 0.45;

/// The height of the table a seated person sits at, metres.
pub const TABLE_HEIGHT_M: f32 = 0.75;

/// How much lower a person of `height` carries hips, torso and head seated
/// than standing: the hips come down from [`HIP`] of their height to the seat.
pub fn seated_drop(height: f32) -> f32 {
    (HIP * height - SEAT_HEIGHT_M).max(0.0)
}

impl Placed for PersonPose {
    fn floor(&self) -> (f32, f32) {
        (self.x, self.y)
    }

    fn look(&self) -> &Appearance {
        &self.look
    }

    fn seated(&self) -> bool {
        self.seated
    }
}

impl Placed for Person {
    fn floor(&self) -> (f32, f32) {
        (self.x, self.y)
    }

    fn look(&self) -> &Appearance {
        &self.look
    }

    fn seated(&self) -> bool {
        Person::seated(self)
    }
}

/// The centre of the face is this far below the top of the head, metres.
pub const FACE_BELOW_TOP_M: f32 = 0.11;

/// A person and their hidden state.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    pub id: u32,
    /// Members of one party share a group id (None: alone).
    pub group: Option<u32>,
    pub x: f32,
    pub y: f32,
    /// Where they walk to (Approaching, Lingering, Leaving) and at what speed.
    pub goal: (f32, f32),
    pub speed: f32,
    /// Velocity while passing, m/s.
    pub velocity: (f32, f32),
    pub intent: Intent,
    pub activity: Activity,
    /// Hidden engagement with the robot, in [0, 1].
    pub engagement: f32,
    /// Seconds (ticks) left of attention paid to the robot because of its action.
    pub attention_ticks: u8,
    /// Seconds left of a spontaneous glance at the robot.
    pub glance_ticks: u8,
    /// Seconds left of a smile.
    pub smile_ticks: u8,
    /// Seconds left of a hand held out to the robot.
    pub hand_ticks: u8,
    /// This second's engaged gaze at the robot (drawn each second from engagement).
    pub gazing: bool,
    /// This second's turn to speak, for a person talking with their party.
    pub speaking: bool,
    /// Set once the person has shaken the robot's hand.
    pub greeted: bool,
    /// The last action the robot directed at this person, at which step, and
    /// how many steps in a row before that it did so (habituation: paper 6.4).
    pub last_action: Option<Action>,
    pub last_targeted_step: u64,
    pub repeats: u8,
    /// The middle of the spot a lingering party gathers around: talkers face
    /// it, and the party leaves by one exit chosen from it.
    pub party_centre: Option<(f32, f32)>,
    /// Simulation time (s) at which a lingering person leaves.
    pub leave_at: u64,
    /// Arrived at the goal (Lingering).
    pub arrived: bool,
    pub stride_phase: f32,
    /// +1/-1: which way the face turns in profile (to the companions, or along the way).
    pub side_sign: f32,
    pub look: Appearance,
}

impl Person {
    /// A person standing at (x, y) with nothing in mind yet: engagement 0, no
    /// gaze, smile or history, facing +x in profile.
    pub fn at(id: u32, x: f32, y: f32, intent: Intent, activity: Activity, look: Appearance) -> Person {
        Person {
            id,
            group: None,
            x,
            y,
            goal: (x, y),
            speed: 1.0,
            velocity: (0.0, 0.0),
            intent,
            activity,
            engagement: 0.0,
            attention_ticks: 0,
            glance_ticks: 0,
            smile_ticks: 0,
            hand_ticks: 0,
            gazing: false,
            speaking: false,
            greeted: false,
            last_action: None,
            last_targeted_step: 0,
            repeats: 0,
            party_centre: None,
            leave_at: u64::MAX,
            arrived: false,
            stride_phase: 0.0,
            side_sign: 1.0,
            look,
        }
    }

    pub fn walking(&self) -> bool {
        match self.intent {
            Intent::Passing => true,
            Intent::InFront => false,
            Intent::Lingering => !self.arrived,
            Intent::Approaching => true,
            // A person answering the robot (looking at it, shaking its hand)
            // stands for it, even if they then walk on.
            Intent::Leaving => self.hand_ticks == 0 && self.attention_ticks == 0,
        }
    }

    /// Sitting down at their spot: a party that stops to talk and someone
    /// who stops to use the phone sit at a table there (the cafeteria's
    /// tables, the common room's sofas, the reception's waiting seats); a
    /// person who stops with nothing to do stands, looking around, and so
    /// does someone taking pictures. Whoever gets up (to come over, to go,
    /// or because the phone is put away) stands at once. A stylisation: the
    /// paper's evaluators saw a conversation or a phone in the whole person;
    /// at 198x198 a profile, a mouth or a handset is a few pixels that the
    /// paper's net does not read (docs/simulator.md), a seated body behind a
    /// table is most of the person.
    pub fn seated(&self) -> bool {
        self.intent == Intent::Lingering && self.arrived && matches!(self.activity, Activity::Talking | Activity::Phone)
    }

    /// Where the face points this second.
    pub fn facing(&self) -> Facing {
        if self.activity == Activity::Camera {
            return Facing::Covered;
        }
        // The response to this step's action first (a look, a handshake)...
        if self.hand_ticks > 0 || self.attention_ticks > 0 {
            return Facing::Robot;
        }
        // ... then someone who decided to go turns away: the frames show the
        // decision before it changes how they respond to the next action.
        if self.intent == Intent::Leaving {
            return Facing::Away;
        }
        if self.glance_ticks > 0 || self.gazing {
            return Facing::Robot;
        }
        match self.activity {
            Activity::Phone => Facing::Down,
            _ => Facing::Side,
        }
    }

    pub fn pose(&self) -> PersonPose {
        PersonPose {
            id: self.id,
            x: self.x,
            y: self.y,
            facing: self.facing(),
            side_sign: self.side_sign,
            smiling: self.smile_ticks > 0,
            stride: self.walking().then_some(self.stride_phase),
            hand_out: self.hand_ticks > 0,
            speaking: self.speaking && self.activity == Activity::Talking && self.facing() == Facing::Side,
            seated: self.seated(),
            activity: self.activity,
            intent: self.intent,
            look: self.look,
        }
    }
}
