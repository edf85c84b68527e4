//! What the robot's cameras see: one gray and one depth frame per second.
//!
//! A frame is the background panorama's window for the head pose, the people
//! drawn over it far to near (a body, legs in stride, arms, a head whose size
//! follows distance; eyes when the face looks at the robot, a mouth that
//! smiles; a phone or a camera when busy) with a depth test against the room,
//! then lighting and sensor noise. People's depth is their distance, coded as
//! in the dataset format.

use super::background::{centimetres, depth_code, Panorama, DEPTH_NEAR_M};
use super::camera::{Camera, HeadPose};
use super::person::{seated_drop, Activity, Facing, PersonPose, Placed, HIP, SHOULDER, TABLE_HEIGHT_M};
use super::response::OFFERED_HAND_HEIGHT_M;
use super::scene_config::{SceneConfig, SensorConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Everything one frame shows: the head pose, the light level and the people.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameView {
    pub head: HeadPose,
    /// Gain of the room's light for this second (before the frame's flicker).
    pub light: f32,
    pub people: Vec<PersonPose>,
}

impl FrameView {
    /// A state's frames in which nothing moves: the head at rest, full
    /// light, `people` as given in every frame (for tests).
    #[cfg(test)]
    pub fn still_state(people: Vec<PersonPose>) -> Vec<FrameView> {
        vec![FrameView { head: HeadPose::default(), light: 1.0, people }; crate::place::world::SECONDS_PER_STEP]
    }
}

/// Gray value of the pupils: darker than any hair or clothes a person is drawn with.
pub const EYE_SHADE: u8 = 10;
/// Gray value of a smiling mouth.
pub const SMILE_SHADE: u8 = 40;
/// Gray value of a mouth open in speech (talking, in profile).
pub const MOUTH_SHADE: u8 = 60;
/// Darkest hair and clothes (so the eyes stay the darkest thing on a person).
pub const MIN_HAIR_SHADE: u8 = 45;
/// A seated person's table (person.rs, `Person::seated`): a dark front
/// under a lit top edge, the two ends of the gray scale around the floor's
/// and the walls' shades, so that the table reads as furniture in front of
/// a person at any of the places' lightings.
pub const TABLE_SHADE: u8 = 55;
pub const TABLE_TOP_SHADE: u8 = 200;
/// The table's top edge as seen from the robot's height, metres.
const TABLE_TOP_M: f32 = 0.05;
/// Half the table's width, and how much nearer the robot its front is than the sitter, metres.
const TABLE_HALF_WIDTH_M: f32 = 0.45;
const TABLE_NEARER_M: f32 = 0.35;

const NOISE_TABLE: usize = 1 << 17;
const NOISE_OFFSET: usize = 64;

/// Geometry of a head in the frame, for drawing and for tests that read pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadLayout {
    pub u: f32,
    pub v: f32,
    pub rx: f32,
    pub ry: f32,
    /// Pixels per metre at the person's distance.
    pub scale: f32,
}

pub struct Renderer {
    camera: Camera,
    panorama: Panorama,
    sensor: SensorConfig,
    /// Gray noise, centred on `NOISE_OFFSET`.
    gray_noise: Vec<u8>,
    /// Unit normal draws times the depth noise fraction.
    depth_noise: Vec<f32>,
    rng: ChaCha8Rng,
    flicker: f32,
    /// The frame's distances, centimetres, while it is drawn.
    dist_cm: Vec<u16>,
    /// Centimetres to the dataset's depth code.
    depth_codes: Vec<u8>,
    /// Depth noise grows with distance: code + this is proportional to metres.
    code_offset: f32,
}

impl Renderer {
    /// A renderer for `config`'s room at `frame_size`; `seed` drives the sensor noise.
    pub fn new(config: &SceneConfig, frame_size: usize, seed: u64) -> Renderer {
        let camera = Camera::new(frame_size);
        let panorama = Panorama::new(config, &camera);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0x7265_6e64_6572); // "render"
        let sd = config.sensor.gray_noise;
        let gray_noise = (0..NOISE_TABLE)
            .map(|_| (NOISE_OFFSET as f32 + sd * normal(&mut rng)).round().clamp(0.0, 127.0) as u8)
            .collect();
        let depth_noise = (0..NOISE_TABLE).map(|_| config.sensor.depth_noise * normal(&mut rng)).collect();
        let range = config.sensor.depth_range_m;
        Renderer {
            camera,
            panorama,
            sensor: config.sensor.clone(),
            gray_noise,
            depth_noise,
            rng,
            flicker: config.lighting.flicker,
            dist_cm: vec![0; frame_size * frame_size],
            depth_codes: (0..=u16::MAX).map(|cm| depth_code(cm as f32 / 100.0, range)).collect(),
            code_offset: DEPTH_NEAR_M * 254.0 / (range - DEPTH_NEAR_M),
        }
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Draws `view` into one gray and one depth frame (`frame_size`² bytes each).
    pub fn render_frame(&mut self, view: &FrameView, gray: &mut [u8], depth: &mut [u8]) {
        let n = self.camera.frame_size;
        assert_eq!((gray.len(), depth.len()), (n * n, n * n));
        let (c0, r0) = self.panorama.window(n, view.head.yaw, view.head.pitch);
        let mut dist = std::mem::take(&mut self.dist_cm);
        for row in 0..n {
            let src = (r0 + row) * self.panorama.width + c0;
            gray[row * n..(row + 1) * n].copy_from_slice(&self.panorama.gray[src..src + n]);
            dist[row * n..(row + 1) * n].copy_from_slice(&self.panorama.dist_cm[src..src + n]);
        }
        let mut order: Vec<&PersonPose> = view.people.iter().collect();
        order.sort_by(|a, b| b.distance().total_cmp(&a.distance()));
        for p in order {
            self.draw_person(view.head, p, gray, &mut dist);
        }
        for (code, &cm) in depth.iter_mut().zip(&dist) {
            *code = self.depth_codes[cm as usize];
        }
        self.dist_cm = dist;
        self.apply_light_and_noise(view.light, gray, depth);
    }

    /// Where `p`'s head is drawn for `head`, or None when it is not in front of the camera.
    pub fn head_layout(&self, head: HeadPose, p: &PersonPose) -> Option<HeadLayout> {
        let z = p.face_height();
        let at = self.camera.project(head, p.x, p.y, z)?;
        Some(HeadLayout { u: at.u, v: at.v, rx: 0.085 * at.scale, ry: 0.115 * at.scale, scale: at.scale })
    }

    fn draw_person(&self, head: HeadPose, p: &PersonPose, gray: &mut [u8], dist: &mut [u16]) {
        let Some(feet) = self.camera.project(head, p.x, p.y, 0.0) else { return };
        let n = self.camera.frame_size as f32;
        let s = feet.scale;
        // Entirely outside the frame left or right.
        if feet.u + 0.6 * s < 0.0 || feet.u - 0.6 * s > n {
            return;
        }
        let d = p.distance();
        let (q_body, q_head, q_hand) = (centimetres(d), centimetres(d - 0.05), centimetres((d - 0.3).max(0.25)));
        let mut canvas = Canvas { n: self.camera.frame_size, gray, dist };
        let h = p.look.height;
        let row = |z: f32| feet.v - (z * s);
        // Seated, hips, torso and head come down to the seat; the table hides the legs.
        let drop = if p.seated { seated_drop(h) } else { 0.0 };
        let body = |z: f32| row(z - drop);
        let (u, clothes) = (feet.u, p.look.clothes);
        let limb = clothes.saturating_sub(18).max(MIN_HAIR_SHADE);
        // Legs: apart in a stride while walking.
        let spread = p.stride.map_or(0.07, |ph| 0.05 + 0.07 * ph.sin().abs());
        if !p.seated {
            for side in [-1.0, 1.0] {
                let x = u + side * spread * s;
                canvas.rect(x - 0.065 * s, row(HIP * h), x + 0.065 * s, feet.v, limb, q_body);
            }
        }
        // Torso and arms.
        canvas.rect(u - 0.2 * s, body(SHOULDER * h - 0.04), u + 0.2 * s, body(HIP * h) + 1.0, clothes, q_body);
        canvas.ellipse(u, body(SHOULDER * h - 0.04), 0.2 * s, 0.05 * s, clothes, q_body);
        for side in [-1.0, 1.0] {
            let x = u + side * 0.25 * s;
            canvas.rect(x - 0.05 * s, body(SHOULDER * h - 0.03), x + 0.05 * s, body(HIP * h + 0.02), limb, q_body);
        }
        canvas.rect(u - 0.04 * s, body(h - 0.2), u + 0.04 * s, body(SHOULDER * h) + 1.0, p.look.skin, q_body);
        let Some(hl) = self.head_layout(head, p) else { return };
        let (hu, hv, rx, ry) = (hl.u, hl.v, hl.rx, hl.ry);
        let (skin, hair) = (p.look.skin, p.look.hair.max(MIN_HAIR_SHADE));
        match p.facing {
            Facing::Robot | Facing::Covered => {
                canvas.ellipse(hu, hv - 0.2 * ry, rx, 0.85 * ry, hair, q_head);
                canvas.ellipse(hu, hv + 0.12 * ry, 0.9 * rx, 0.85 * ry, skin, q_head);
                if p.facing == Facing::Robot {
                    // Eyes and brows large enough to read at the face detector's
                    // 4.5 m in a 198-pixel frame (a pixel or two each): the
                    // attention that decides a response must be visible.
                    for side in [-1.0, 1.0] {
                        let r = (0.018 * s).max(0.8);
                        let eu = hu + side * 0.035 * s;
                        canvas.rect(
                            eu - 1.4 * r,
                            hv - 0.3 * ry - 0.5 * r,
                            eu + 1.4 * r,
                            hv - 0.3 * ry + 0.5 * r,
                            hair,
                            q_head,
                        );
                        canvas.ellipse(eu, hv + 0.05 * ry, r, r, EYE_SHADE, q_head);
                    }
                    let mouth_v = hv + 0.55 * ry;
                    if p.smiling {
                        canvas.lower_half_ellipse(hu, mouth_v - 0.1 * ry, 0.4 * rx, 0.22 * ry, SMILE_SHADE, q_head);
                    } else {
                        canvas.rect(
                            hu - 0.2 * rx,
                            mouth_v,
                            hu + 0.2 * rx,
                            mouth_v + (0.06 * ry).max(1.0),
                            skin.saturating_sub(45),
                            q_head,
                        );
                    }
                }
            }
            Facing::Side => {
                canvas.ellipse(hu, hv, rx, ry, hair, q_head);
                let face_u = hu + p.side_sign * 0.35 * rx;
                canvas.ellipse(face_u, hv + 0.15 * ry, 0.6 * rx, 0.8 * ry, skin, q_head);
                let mu = hu + p.side_sign * 0.6 * rx;
                if p.smiling {
                    canvas.lower_half_ellipse(mu, hv + 0.45 * ry, 0.25 * rx, 0.2 * ry, SMILE_SHADE, q_head);
                } else if p.speaking {
                    // Talking to the party, face to face: the mouth opens and closes.
                    canvas.ellipse(mu, hv + 0.5 * ry, 0.16 * rx, 0.14 * ry, MOUTH_SHADE, q_head);
                }
            }
            Facing::Away => canvas.ellipse(hu, hv, rx, ry, hair, q_head),
            Facing::Down => {
                canvas.ellipse(hu, hv - 0.1 * ry, rx, 0.9 * ry, hair, q_head);
                canvas.ellipse(hu, hv + 0.55 * ry, 0.7 * rx, 0.4 * ry, skin, q_head);
            }
        }
        // What the hands hold, in front of the body.
        match p.activity {
            Activity::Phone => {
                let v = body(h - 0.45);
                canvas.rect(u - 0.05 * s, v - 0.04 * s, u + 0.05 * s, v + 0.05 * s, 25, q_hand);
                canvas.rect(u - 0.035 * s, v - 0.03 * s, u + 0.035 * s, v + 0.035 * s, 200, q_hand);
            }
            Activity::Camera => {
                canvas.rect(hu - 1.1 * rx, hv - 0.5 * ry, hu + 1.1 * rx, hv + 0.5 * ry, 28, q_hand);
                canvas.ellipse(hu, hv, 0.45 * rx, 0.35 * ry, 90, q_hand);
            }
            Activity::Free | Activity::Talking => {}
        }
        if p.hand_out {
            // The right arm reaching to the robot's hand, low and toward the
            // camera; HS pitches the head so that it is in the frame.
            let v = row(OFFERED_HAND_HEIGHT_M);
            canvas.rect(u - 0.25 * s, v - 0.05 * s, u + 0.05 * s, v + 0.05 * s, limb, q_hand);
            canvas.ellipse(u + 0.08 * s, v, 0.05 * s, 0.05 * s, p.look.skin, q_hand);
        }
        if p.seated {
            // The table in front of the sitter, nearer than they are: its
            // top's edge catches the light, its front hides them from the
            // waist down.
            let q_table = centimetres((d - TABLE_NEARER_M).max(0.25));
            let (l, r) = (u - TABLE_HALF_WIDTH_M * s, u + TABLE_HALF_WIDTH_M * s);
            canvas.rect(l, row(TABLE_HEIGHT_M), r, feet.v, TABLE_SHADE, q_table);
            canvas.rect(l, row(TABLE_HEIGHT_M), r, row(TABLE_HEIGHT_M - TABLE_TOP_M), TABLE_TOP_SHADE, q_table);
        }
    }

    fn apply_light_and_noise(&mut self, light: f32, gray: &mut [u8], depth: &mut [u8]) {
        let gain = (light * (1.0 + self.flicker * normal(&mut self.rng))).max(0.0);
        let mut lut = [0u8; 256 + 2 * NOISE_OFFSET];
        for (k, v) in lut.iter_mut().enumerate() {
            *v = ((k as f32 - NOISE_OFFSET as f32) * gain).round().clamp(0.0, 255.0) as u8;
        }
        let len = gray.len();
        let mut start = 0;
        while start < len {
            let chunk = (len - start).min(NOISE_TABLE / 2);
            let off = self.rng.random_range(0..NOISE_TABLE - chunk);
            let noise = &self.gray_noise[off..off + chunk];
            for (g, &z) in gray[start..start + chunk].iter_mut().zip(noise) {
                *g = lut[*g as usize + z as usize];
            }
            let off = self.rng.random_range(0..NOISE_TABLE - chunk);
            let noise = &self.depth_noise[off..off + chunk];
            for (d, &z) in depth[start..start + chunk].iter_mut().zip(noise) {
                if *d < 255 {
                    let v = *d as f32 + z * (*d as f32 + self.code_offset);
                    *d = v.round().clamp(0.0, 254.0) as u8;
                }
            }
            start += chunk;
        }
        let holes = (self.sensor.depth_dropout * len as f32).round() as usize;
        for _ in 0..holes {
            let i = self.rng.random_range(0..len);
            depth[i] = 255;
        }
    }
}

/// A standard normal draw.
fn normal(rng: &mut ChaCha8Rng) -> f32 {
    rng.sample(rand_distr::StandardNormal)
}

/// One frame being drawn: shapes are written where they are nearer than what
/// is there (the depth test, in centimetres), so furniture in front of a
/// person hides them.
struct Canvas<'a> {
    n: usize,
    gray: &'a mut [u8],
    dist: &'a mut [u16],
}

impl Canvas<'_> {
    fn put(&mut self, x: usize, y: usize, shade: u8, q: u16) {
        let i = y * self.n + x;
        if q <= self.dist[i] {
            self.gray[i] = shade;
            self.dist[i] = q;
        }
    }

    fn clip(&self, lo: f32, hi: f32) -> (usize, usize) {
        let n = self.n as f32;
        (lo.round().clamp(0.0, n) as usize, hi.round().clamp(0.0, n) as usize)
    }

    fn rect(&mut self, x0: f32, y0: f32, x1: f32, y1: f32, shade: u8, q: u16) {
        let (c0, c1) = self.clip(x0, x1.max(x0 + 1.0));
        let (r0, r1) = self.clip(y0, y1.max(y0 + 1.0));
        for y in r0..r1 {
            for x in c0..c1 {
                self.put(x, y, shade, q);
            }
        }
    }

    /// A filled ellipse; at least its centre pixel, however small.
    fn ellipse(&mut self, cx: f32, cy: f32, rx: f32, ry: f32, shade: u8, q: u16) {
        self.ellipse_rows(cx, cy, rx, ry, cy - ry, cy + ry, shade, q);
    }

    /// The lower half of an ellipse: a smile.
    fn lower_half_ellipse(&mut self, cx: f32, cy: f32, rx: f32, ry: f32, shade: u8, q: u16) {
        self.ellipse_rows(cx, cy, rx, ry, cy, cy + ry, shade, q);
    }

    #[allow(clippy::too_many_arguments)]
    fn ellipse_rows(&mut self, cx: f32, cy: f32, rx: f32, ry: f32, top: f32, bottom: f32, shade: u8, q: u16) {
        let (rx, ry) = (rx.max(0.5), ry.max(0.5));
        let (r0, r1) = self.clip(top.floor(), bottom.ceil() + 1.0);
        let mut drew = false;
        for y in r0..r1 {
            let dy = (y as f32 + 0.5 - cy) / ry;
            if dy.abs() > 1.0 {
                continue;
            }
            let half = rx * (1.0 - dy * dy).sqrt();
            let (c0, c1) = self.clip(cx - half, cx + half);
            for x in c0..c1 {
                self.put(x, y, shade, q);
                drew = true;
            }
        }
        let (x, y) = (cx.floor(), cy.floor());
        if !drew && (0.0..self.n as f32).contains(&x) && (0.0..self.n as f32).contains(&y) {
            self.put(x as usize, y as usize, shade, q);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::place::person::{Intent, SEAT_HEIGHT_M as SEAT_HEIGHT};
    use crate::place::world::{HeadGoal, World};

    /// A preset without noise, flicker or drift, and nobody arriving: pixels are exact.
    pub(crate) fn quiet_config() -> SceneConfig {
        let mut c = SceneConfig::preset("reception").unwrap();
        c.sensor.gray_noise = 0.0;
        c.sensor.depth_noise = 0.0;
        c.sensor.depth_dropout = 0.0;
        c.lighting.flicker = 0.0;
        c.lighting.drift = 0.0;
        c.lighting.brightness = 1.0;
        c.arrivals.parties_per_minute = 0.0;
        c
    }

    fn person(world: &mut World, x: f32, y: f32, facing: Facing) -> PersonPose {
        let mut p = world.new_person(x, y, Intent::InFront, Activity::Free).pose();
        p.facing = facing;
        p.look.height = 1.75;
        p
    }

    fn render(r: &mut Renderer, people: Vec<PersonPose>) -> (Vec<u8>, Vec<u8>) {
        let n = r.camera().frame_size;
        let (mut g, mut d) = (vec![0; n * n], vec![0; n * n]);
        r.render_frame(&FrameView { head: HeadPose::default(), light: 1.0, people }, &mut g, &mut d);
        (g, d)
    }

    /// Pixels where a frame differs from the empty room: the person.
    fn person_pixels(frame: &(Vec<u8>, Vec<u8>), empty: &(Vec<u8>, Vec<u8>)) -> Vec<usize> {
        (0..frame.0.len()).filter(|&i| frame.0[i] != empty.0[i] || frame.1[i] != empty.1[i]).collect()
    }

    /// A seated person (a talker at their party's table): the head and
    /// torso lower by the seated drop, the table's lit edge and dark front
    /// across the whole width of a sitter, nearer than they are; most of the
    /// person's pixels change against the same person standing.
    #[test]
    fn a_seated_person_sits_lower_behind_a_lit_table() {
        let config = quiet_config();
        let mut world = World::new(config.clone(), 1);
        let mut r = Renderer::new(&config, 198, 1);
        let empty = render(&mut r, vec![]);
        let mut talker = world.new_person(0.3, 4.0, Intent::Lingering, Activity::Talking);
        talker.arrived = true;
        talker.look.height = 1.75;
        let seated = talker.pose();
        assert!(seated.seated, "a talker at their spot sits");
        let standing = PersonPose { seated: false, ..seated };
        let (sit, stand) = (render(&mut r, vec![seated]), render(&mut r, vec![standing]));
        let rows = |f: &(Vec<u8>, Vec<u8>)| -> (usize, usize) {
            let px = person_pixels(f, &empty);
            (px.iter().map(|i| i / 198).min().unwrap(), px.iter().map(|i| i / 198).max().unwrap())
        };
        let at = r.camera().project(HeadPose::default(), 0.3, 4.0, 0.0).unwrap();
        let (u, scale, feet) = (at.u, at.scale, at.v);
        let drop_px = seated_drop(1.75) * scale;
        let ((sit_top, sit_bottom), (stand_top, _)) = (rows(&sit), rows(&stand));
        assert!(((sit_top - stand_top) as f32 - drop_px).abs() <= 2.0, "{sit_top} {stand_top} {drop_px}");
        assert!((sit_bottom as f32 - feet).abs() <= 1.5, "the table stands on the floor");
        // The table: its lit edge and its front span the sitter's shoulders and more.
        let edge = (feet - (TABLE_HEIGHT_M - 0.02) * scale).round() as usize;
        let front = (feet - 0.4 * scale).round() as usize;
        let across = ((u - 0.4 * scale).round() as usize)..((u + 0.4 * scale).round() as usize);
        assert!(across.len() >= 30, "{across:?}");
        assert!(across.clone().all(|x| sit.0[edge * 198 + x] == TABLE_TOP_SHADE), "the lit edge at row {edge}");
        assert!(across.clone().all(|x| sit.0[front * 198 + x] == TABLE_SHADE), "the front at row {front}");
        // Nearer than the sitter in depth.
        let torso = (feet - (SEAT_HEIGHT + 0.4) * scale).round() as usize * 198 + u.round() as usize;
        assert!(sit.1[front * 198 + u.round() as usize] < sit.1[torso], "the table reads nearer");
        // Most of what the camera sees of the person changes.
        let stand_px = person_pixels(&stand, &empty);
        let changed = stand_px.iter().filter(|&&i| sit.0[i] != stand.0[i]).count();
        assert!(changed * 10 >= stand_px.len() * 6, "{changed} of {}", stand_px.len());
    }

    #[test]
    fn a_nearer_person_covers_more_pixels_and_reads_nearer_in_depth() {
        let config = quiet_config();
        let mut world = World::new(config.clone(), 1);
        let mut r = Renderer::new(&config, 100, 1);
        let empty = render(&mut r, vec![]);
        let near_p = person(&mut world, 0.0, 1.5, Facing::Robot);
        let far_p = person(&mut world, 0.0, 3.0, Facing::Robot);
        let (near, far) = (render(&mut r, vec![near_p]), render(&mut r, vec![far_p]));
        let (near_px, far_px) = (person_pixels(&near, &empty), person_pixels(&far, &empty));
        assert!(near_px.len() > 2 * far_px.len() && far_px.len() > 50, "{} vs {}", near_px.len(), far_px.len());
        let median = |px: &[usize], d: &[u8]| {
            let mut v: Vec<u8> = px.iter().map(|&i| d[i]).collect();
            v.sort();
            v[v.len() / 2]
        };
        let (dn, df) = (median(&near_px, &near.1), median(&far_px, &far.1));
        assert!(dn < df, "near {dn} far {df}");
        assert!(dn.abs_diff(depth_code(1.5, 6.0)) <= 3 && df.abs_diff(depth_code(3.0, 6.0)) <= 3, "{dn} {df}");
    }

    #[test]
    fn a_face_that_looks_at_the_robot_shows_eyes_and_a_smile_shows() {
        let config = quiet_config();
        let mut world = World::new(config.clone(), 2);
        let mut r = Renderer::new(&config, 100, 2);
        let darkest_in_head = |r: &mut Renderer, p: PersonPose, lower_half: bool| {
            let hl = r.head_layout(HeadPose::default(), &p).unwrap();
            let (g, _) = render(r, vec![p]);
            let n = 100;
            let mut dark = Vec::new();
            let top = if lower_half { hl.v } else { hl.v - hl.ry };
            for y in top.max(0.0) as usize..((hl.v + hl.ry) as usize).min(n) {
                for x in (hl.u - hl.rx).max(0.0) as usize..((hl.u + hl.rx) as usize + 1).min(n) {
                    dark.push((g[y * n + x], x));
                }
            }
            (dark, hl)
        };
        let looking = person(&mut world, 0.2, 1.6, Facing::Robot);
        let (px, hl) = darkest_in_head(&mut r, looking, false);
        let eyes: Vec<usize> = px.iter().filter(|(v, _)| *v <= EYE_SHADE + 2).map(|(_, x)| *x).collect();
        assert!(eyes.iter().any(|&x| (x as f32) < hl.u) && eyes.iter().any(|&x| (x as f32) > hl.u), "{eyes:?} {hl:?}");
        for facing in [Facing::Side, Facing::Away, Facing::Down] {
            let (px, _) = darkest_in_head(&mut r, PersonPose { facing, ..looking }, false);
            assert!(px.iter().all(|(v, _)| *v >= MIN_HAIR_SHADE), "{facing:?} shows eyes");
        }
        let mouth = |r: &mut Renderer, smiling: bool| {
            let (px, _) = darkest_in_head(r, PersonPose { smiling, ..looking }, true);
            px.iter().filter(|(v, _)| *v == SMILE_SHADE).count()
        };
        assert!(mouth(&mut r, true) >= 2 && mouth(&mut r, false) == 0);
    }

    #[test]
    fn an_approaching_person_grows_over_the_frames_and_a_leaving_one_shrinks() {
        let config = quiet_config();
        for (intent, from, goal) in [(Intent::Approaching, 5.0, 0.9), (Intent::Leaving, 1.2, 9.0)] {
            let mut world = World::new(config.clone(), 3);
            let mut r = Renderer::new(&config, 100, 3);
            let empty = render(&mut r, vec![]);
            let mut p = world.new_person(0.1, from, intent, Activity::Free);
            p.goal = (0.1, goal);
            p.speed = 0.5;
            world.people.push(p);
            let mut sizes = Vec::new();
            for _ in 0..8 {
                world.tick(HeadGoal::Hold);
                let view = world.view();
                let frame = render(&mut r, view.people);
                sizes.push(person_pixels(&frame, &empty).len());
            }
            let growing = sizes.windows(2).all(|w| w[1] > w[0]);
            let shrinking = sizes.windows(2).all(|w| w[1] < w[0]);
            match intent {
                Intent::Approaching => assert!(growing && sizes[7] > 2 * sizes[0], "{sizes:?}"),
                _ => assert!(shrinking && sizes[0] > 2 * sizes[7], "{sizes:?}"),
            }
        }
    }
}
