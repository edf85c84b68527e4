//! The room behind the people, drawn once per scene as a panorama that covers
//! every head orientation: walls, floor, ceiling, windows and furniture, in
//! gray (albedo, before lighting) and depth. A frame's background is then a
//! window into it, so the per-frame cost is a copy.

use super::camera::{Camera, CAMERA_HEIGHT_M, FIELD_OF_VIEW, HEAD_PITCH_DOWN, HEAD_PITCH_UP, HEAD_YAW_LIMIT};
use super::scene_config::SceneConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const CEILING_M: f32 = 3.0;
/// Depth readings start here (the sensor's near limit), metres.
pub const DEPTH_NEAR_M: f32 = 0.3;

/// Depth in metres to the u8 code of the dataset: 0 nearest, 254 at the
/// sensor's range, 255 beyond it (no reading).
pub fn depth_code(d: f32, range_m: f32) -> u8 {
    if !(DEPTH_NEAR_M..=range_m).contains(&d) {
        return 255;
    }
    ((d - DEPTH_NEAR_M) / (range_m - DEPTH_NEAR_M) * 254.0).round() as u8
}

/// Metres to the centimetres of the renderer's depth buffer (saturating).
pub fn centimetres(d: f32) -> u16 {
    (d * 100.0).round().clamp(0.0, u16::MAX as f32) as u16
}

pub struct Panorama {
    pub width: usize,
    pub height: usize,
    pub gray: Vec<u8>,
    /// Distance of each pixel, centimetres: people are depth-tested against it
    /// before the distances are coded (so beyond the sensor's range too).
    pub dist_cm: Vec<u16>,
    /// Yaw (radians) seen at column 0.
    pub yaw0: f32,
    /// Row of the horizon.
    pub horizon: f32,
    pub focal: f32,
}

/// A piece of furniture or clutter: a box at a bearing and distance.
struct Clutter {
    bearing: f32,
    distance: f32,
    half_width_m: f32,
    z0: f32,
    z1: f32,
    shade: u8,
    /// Vertical stripes (shelves, plants) or flat.
    stripes: bool,
}

impl Panorama {
    pub fn new(config: &SceneConfig, camera: &Camera) -> Panorama {
        let layout = Layout::new(camera);
        let bg = &config.background;
        let mut rng = ChaCha8Rng::seed_from_u64(bg.layout_seed);
        let texture = Texture::random(&mut rng, layout.focal, bg.texture);
        let clutter = random_clutter(&mut rng, config, layout.yaw_span);
        let windows = random_windows(&mut rng, bg.windows, layout.yaw_span);
        let (mut gray, mut depth_m) = draw_room(&layout, config, &windows, &texture);
        draw_clutter(&layout, &clutter, &texture, &mut gray, &mut depth_m);
        let dist_cm = depth_m.iter().map(|&d| centimetres(d)).collect();
        let Layout { width, height, yaw0, horizon, focal, .. } = layout;
        Panorama { width, height, gray, dist_cm, yaw0, horizon, focal }
    }

    /// Top-left corner (column, row) of the frame window for a head pose.
    pub fn window(&self, frame_size: usize, yaw: f32, pitch: f32) -> (usize, usize) {
        let n = frame_size as f32;
        let col = ((yaw - self.yaw0) * self.focal - n / 2.0).round();
        let row = (self.horizon - n / 2.0 - self.focal * pitch.tan()).round();
        let max_col = (self.width - frame_size) as f32;
        let max_row = (self.height - frame_size) as f32;
        (col.clamp(0.0, max_col) as usize, row.clamp(0.0, max_row) as usize)
    }
}

/// The panorama's geometry: its size in pixels, the yaws it spans and where
/// the horizon lies.
struct Layout {
    width: usize,
    height: usize,
    /// Yaw (radians) either side of straight ahead that some frame shows.
    yaw_span: f32,
    /// Yaw (radians) seen at column 0.
    yaw0: f32,
    /// Row of the horizon.
    horizon: f32,
    focal: f32,
}

impl Layout {
    /// The panorama that covers every head pose of `camera`.
    fn new(camera: &Camera) -> Layout {
        let n = camera.frame_size;
        let f = camera.focal;
        let yaw_span = HEAD_YAW_LIMIT + FIELD_OF_VIEW / 2.0;
        let width = (2.0 * yaw_span * f).ceil() as usize + n + 2;
        let height = n + ((HEAD_PITCH_UP.tan() - HEAD_PITCH_DOWN.tan()) * f).ceil() as usize + 2;
        let yaw0 = -yaw_span - (n as f32 / 2.0 + 1.0) / f;
        // Row of the horizon: at the highest pitch the frame's top row is row 0.
        let horizon = n as f32 / 2.0 + HEAD_PITCH_UP.tan() * f + 1.0;
        Layout { width, height, yaw_span, yaw0, horizon, focal: f }
    }
}

/// Low-frequency texture: a few sinusoids across and down.
struct Texture {
    /// Each wave's frequency across and down, phase and amplitude.
    waves: Vec<(f32, f32, f32, f32)>,
    focal: f32,
    /// Amplitude in gray levels.
    strength: f32,
}

impl Texture {
    /// Draws the texture's waves from `rng`.
    fn random(rng: &mut ChaCha8Rng, focal: f32, strength: u8) -> Texture {
        let waves = (0..6)
            .map(|_| {
                (
                    rng.random_range(0.5..6.0),
                    rng.random_range(0.0..0.3),
                    rng.random_range(0.0..6.3),
                    rng.random_range(0.3..1.0),
                )
            })
            .collect();
        Texture { waves, focal, strength: strength as f32 }
    }

    /// The texture's gray offset at a column and row.
    fn at(&self, col: f32, row: f32) -> f32 {
        let f = self.focal;
        let (mut t, mut norm) = (0.0, 0.0);
        for &(fx, fy, ph, a) in &self.waves {
            t += a * (fx * col / f + fy * row / f * 10.0 + ph).sin();
            norm += a;
        }
        t / norm * self.strength
    }
}

/// Draws the scene's furniture and clutter from `rng`, farthest first so
/// that nearer pieces are drawn over it.
fn random_clutter(rng: &mut ChaCha8Rng, config: &SceneConfig, yaw_span: f32) -> Vec<Clutter> {
    let wall = config.area.wall_distance_m;
    let mut clutter: Vec<Clutter> = (0..config.background.clutter)
        .map(|_| {
            let kind = rng.random_range(0..4);
            let (half_width_m, z0, z1, stripes) = match kind {
                0 => (rng.random_range(0.4..0.8), 0.0, 0.75, false), // table
                1 => (rng.random_range(0.2..0.3), 0.0, rng.random_range(0.8..1.0), true), // chair
                2 => (rng.random_range(0.25..0.45), 0.0, rng.random_range(1.2..1.9), true), // plant
                _ => (rng.random_range(0.5..1.2), 0.0, rng.random_range(1.0..2.2), true), // shelf, counter
            };
            // The floor in front of the robot is kept clear (people walk up
            // to it there); tall things stand back by the walls.
            let far = wall.min(config.area.depth_m + 1.0).max(3.0);
            let near = if kind == 3 { (0.8 * far).max(2.5) } else { 2.5 };
            Clutter {
                bearing: rng.random_range(-yaw_span..yaw_span),
                distance: rng.random_range(near..far.max(near + 0.1)),
                half_width_m,
                z0,
                z1,
                shade: rng.random_range(30..200),
                stripes,
            }
        })
        .collect();
    clutter.sort_by(|a, b| b.distance.total_cmp(&a.distance));
    clutter
}

/// Draws `count` windows from `rng`: each one's bearing and half width, radians.
fn random_windows(rng: &mut ChaCha8Rng, count: usize, yaw_span: f32) -> Vec<(f32, f32)> {
    (0..count)
        .map(|_| {
            let b = rng.random_range(-yaw_span..yaw_span);
            (b, rng.random_range(0.06..0.2))
        })
        .collect()
}

/// The empty room: floor, walls, ceiling and windows, as gray values and
/// distances in metres, row by row.
fn draw_room(layout: &Layout, config: &SceneConfig, windows: &[(f32, f32)], texture: &Texture) -> (Vec<u8>, Vec<f32>) {
    let bg = &config.background;
    let (width, height, f, horizon) = (layout.width, layout.height, layout.focal, layout.horizon);
    let half_w = config.area.width_m / 2.0 + 1.0;
    let wall = config.area.wall_distance_m;
    let mut gray = vec![0u8; width * height];
    let mut depth_m = vec![f32::INFINITY; width * height];
    for col in 0..width {
        let yaw = layout.yaw0 + col as f32 / f;
        let d_front = if yaw.cos() > 1e-3 { wall / yaw.cos() } else { f32::INFINITY };
        let d_side = if yaw.sin().abs() > 1e-3 { half_w / yaw.sin().abs() } else { f32::INFINITY };
        let d_wall = d_front.min(d_side);
        let in_window = windows.iter().any(|&(b, w)| (yaw - b).abs() < w);
        for row in 0..height {
            let below = row as f32 - horizon; // + below the horizon
            let z_wall = CAMERA_HEIGHT_M - below * d_wall / f;
            let (d, shade) = if below > 0.0 && CAMERA_HEIGHT_M * f / below < d_wall {
                let d_floor = CAMERA_HEIGHT_M * f / below;
                (d_floor, bg.floor_shade as f32 + texture.at(col as f32, row as f32 * 3.0))
            } else if z_wall > CEILING_M {
                let d_ceil = (CEILING_M - CAMERA_HEIGHT_M) * f / (-below).max(1e-3);
                (d_ceil.min(d_wall), bg.wall_shade as f32 * 0.8)
            } else if in_window && (1.2..2.6).contains(&z_wall) {
                (d_wall, 235.0)
            } else {
                (d_wall, bg.wall_shade as f32 + texture.at(col as f32, row as f32))
            };
            gray[row * width + col] = shade.clamp(0.0, 255.0) as u8;
            depth_m[row * width + col] = d;
        }
    }
    (gray, depth_m)
}

/// Draws the furniture into the room's gray values and distances, each
/// piece where it is nearer than what is there.
fn draw_clutter(layout: &Layout, clutter: &[Clutter], texture: &Texture, gray: &mut [u8], depth_m: &mut [f32]) {
    let (width, height, f, horizon) = (layout.width, layout.height, layout.focal, layout.horizon);
    for c in clutter {
        let centre = (c.bearing - layout.yaw0) * f;
        let half = c.half_width_m / c.distance * f;
        let top = horizon + (CAMERA_HEIGHT_M - c.z1) * f / c.distance;
        let bottom = horizon + (CAMERA_HEIGHT_M - c.z0) * f / c.distance;
        let (c0, c1) = ((centre - half).max(0.0) as usize, ((centre + half).max(0.0) as usize).min(width));
        let (r0, r1) = (top.max(0.0) as usize, (bottom.max(0.0) as usize).min(height));
        for row in r0..r1 {
            for col in c0..c1 {
                let i = row * width + col;
                if c.distance < depth_m[i] {
                    let stripe =
                        if c.stripes && ((col as f32 - centre) / half.max(1.0) * 4.0).sin() > 0.3 { 25.0 } else { 0.0 };
                    gray[i] =
                        (c.shade as f32 - stripe + texture.at(col as f32 * 2.0, row as f32)).clamp(0.0, 255.0) as u8;
                    depth_m[i] = c.distance;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_codes_are_monotone_and_255_beyond_range() {
        assert_eq!(depth_code(DEPTH_NEAR_M, 6.0), 0);
        assert_eq!(depth_code(6.0, 6.0), 254);
        assert_eq!(depth_code(6.1, 6.0), 255);
        assert_eq!(depth_code(0.1, 6.0), 255);
        assert!(depth_code(1.0, 6.0) < depth_code(2.0, 6.0));
    }

    #[test]
    fn every_head_pose_has_its_window_inside_the_panorama() {
        let config = SceneConfig::preset("cafeteria").unwrap();
        for n in [100, 198] {
            let cam = Camera::new(n);
            let pano = Panorama::new(&config, &cam);
            for yaw in [-HEAD_YAW_LIMIT, 0.0, HEAD_YAW_LIMIT] {
                for pitch in [HEAD_PITCH_DOWN, 0.0, HEAD_PITCH_UP] {
                    let (c, r) = pano.window(n, yaw, pitch);
                    assert!(c + n <= pano.width && r + n <= pano.height);
                    // Unclamped: the window centre is the head's direction.
                    let centre = pano.yaw0 + (c as f32 + n as f32 / 2.0) / pano.focal;
                    assert!((centre - yaw).abs() < 1.5 / pano.focal, "n {n} yaw {yaw}: {centre}");
                }
            }
            // The floor is nearer at the bottom of the panorama than at the horizon.
            let col = pano.width / 2;
            let below = pano.dist_cm[(pano.height - 1) * pano.width + col];
            let horizon = pano.dist_cm[pano.horizon as usize * pano.width + col];
            assert!(below < 200 && horizon > 250, "{below} {horizon}");
        }
    }
}
