//! The robot's head camera: where a point of the room lands in a frame.
//!
//! The projection is cylindrical (image column linear in bearing, image row
//! linear in height over distance, the tangent of the elevation), so the
//! background can be a precomputed panorama that the head's yaw and pitch
//! only shift: that is what makes rendering cheap. Within Pepper's 57 degree
//! field of view the difference from a pinhole camera is a few percent at the
//! edges.
//!
//! Whether something is in view is decided in frame-size-free coordinates
//! ([`Camera::view_coords`]), so the events and labels of a simulation do not
//! depend on the frame size; only the pixels do.

/// Horizontal (and, frames being square, vertical) field of view of Pepper's
/// forehead camera, radians (57.2 degrees).
pub const FIELD_OF_VIEW: f32 = 57.2 * std::f32::consts::PI / 180.0;
/// Height of the camera above the floor, metres (Pepper is 1.2 m tall).
pub const CAMERA_HEIGHT_M: f32 = 1.15;
/// The head turns at most this far left or right, radians (60 degrees).
pub const HEAD_YAW_LIMIT: f32 = std::f32::consts::FRAC_PI_3;
/// Head pitch limits, radians, + up: 10 degrees down to 35 degrees up (to see
/// the face of a person standing within reach).
pub const HEAD_PITCH_DOWN: f32 = -10.0 * std::f32::consts::PI / 180.0;
pub const HEAD_PITCH_UP: f32 = 35.0 * std::f32::consts::PI / 180.0;
/// The Wait action draws a random pitch in this range (looking around, not at the ceiling).
pub const WAIT_PITCH_UP: f32 = 15.0 * std::f32::consts::PI / 180.0;

/// Orientation of the robot's head: yaw + to the right, pitch + up, radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadPose {
    pub yaw: f32,
    pub pitch: f32,
}

/// The camera for one frame size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub frame_size: usize,
    /// Pixels per radian (and per metre of height at one metre's distance).
    pub focal: f32,
}

/// A point of the room in the frame: column, row (may be outside the frame) and
/// the distance it is seen at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    pub u: f32,
    pub v: f32,
    /// Pixels per metre at that distance.
    pub scale: f32,
}

impl Camera {
    pub fn new(frame_size: usize) -> Camera {
        Camera { frame_size, focal: frame_size as f32 / FIELD_OF_VIEW }
    }

    /// Row of the horizon (camera height) for a head pitch.
    pub fn horizon_row(&self, pitch: f32) -> f32 {
        self.frame_size as f32 / 2.0 + self.focal * pitch.tan()
    }

    /// Where the point (x, y, z) lands as fractions of the frame's width and
    /// height (0..1 inside the frame), independent of the frame size; None
    /// behind the camera.
    pub fn view_coords(head: HeadPose, x: f32, y: f32, z: f32) -> Option<(f32, f32)> {
        let d = x.hypot(y);
        let bearing = x.atan2(y) - head.yaw;
        if d < 0.2 || bearing.abs() > std::f32::consts::FRAC_PI_2 {
            return None;
        }
        Some((0.5 + bearing / FIELD_OF_VIEW, 0.5 + (head.pitch.tan() + (CAMERA_HEIGHT_M - z) / d) / FIELD_OF_VIEW))
    }

    /// Whether the point (x, y, z) is inside the frame, for any frame size.
    pub fn sees(head: HeadPose, x: f32, y: f32, z: f32) -> bool {
        Camera::view_coords(head, x, y, z).is_some_and(|(u, v)| (0.0..1.0).contains(&u) && (0.0..1.0).contains(&v))
    }

    /// Projects the floor point (x, y) at height z, or None when it is behind
    /// the camera or too close to draw.
    pub fn project(&self, head: HeadPose, x: f32, y: f32, z: f32) -> Option<Projected> {
        let d = x.hypot(y);
        let bearing = x.atan2(y) - head.yaw;
        if d < 0.2 || bearing.abs() > std::f32::consts::FRAC_PI_2 {
            return None;
        }
        let scale = self.focal / d;
        Some(Projected {
            u: self.frame_size as f32 / 2.0 + self.focal * bearing,
            v: self.horizon_row(head.pitch) + scale * (CAMERA_HEIGHT_M - z),
            scale,
        })
    }

    /// Whether something at bearing `bearing` (radians) is within the field of
    /// view of a head turned to `yaw`.
    pub fn in_view(bearing: f32, yaw: f32) -> bool {
        (bearing - yaw).abs() <= FIELD_OF_VIEW / 2.0
    }
}

/// Head pitch that centres a face at height `z` and distance `d`, within the limits.
pub fn pitch_towards(z: f32, d: f32) -> f32 {
    ((z - CAMERA_HEIGHT_M) / d.max(0.2)).atan().clamp(HEAD_PITCH_DOWN, HEAD_PITCH_UP)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_ahead_at_camera_height_is_the_frame_centre() {
        let cam = Camera::new(198);
        let p = cam.project(HeadPose::default(), 0.0, 3.0, CAMERA_HEIGHT_M).unwrap();
        assert!((p.u - 99.0).abs() < 1e-4 && (p.v - 99.0).abs() < 1e-4);
        // A point to the right is right of centre; higher is higher up; nearer is bigger.
        let right = cam.project(HeadPose::default(), 1.0, 3.0, 1.6).unwrap();
        assert!(right.u > 99.0 && right.v < 99.0);
        let near = cam.project(HeadPose::default(), 0.0, 1.5, 1.6).unwrap();
        assert!(near.scale > 1.9 * p.scale);
        // Turning the head toward the point brings it to the centre column.
        let head = HeadPose { yaw: 1.0f32.atan2(3.0), pitch: 0.0 };
        assert!((cam.project(head, 1.0, 3.0, 1.6).unwrap().u - 99.0).abs() < 1e-3);
        // Pitching up toward a face centres it vertically, near or far.
        for d in [0.7, 2.0] {
            let head = HeadPose { yaw: 0.0, pitch: pitch_towards(1.6, d) };
            let v = cam.project(head, 0.0, d, 1.6).unwrap().v;
            assert!((v - 99.0).abs() < 0.5, "{d}: {v}");
        }
    }

    #[test]
    fn behind_the_camera_is_not_projected() {
        let cam = Camera::new(100);
        assert!(cam.project(HeadPose::default(), 0.0, -2.0, 1.0).is_none());
        assert!(Camera::in_view(0.2, 0.0) && !Camera::in_view(0.6, 0.0) && Camera::in_view(0.6, 0.5));
    }

    #[test]
    fn view_coords_agree_with_the_pixels_at_every_frame_size() {
        let head = HeadPose { yaw: 0.3, pitch: 0.2 };
        for n in [100, 198, 1024] {
            let cam = Camera::new(n);
            for (x, y, z) in [(0.5, 2.0, 1.6), (-1.0, 3.0, 0.2), (2.0, 1.0, 1.7)] {
                let p = cam.project(head, x, y, z).unwrap();
                let (u, v) = Camera::view_coords(head, x, y, z).unwrap();
                assert!((p.u - u * n as f32).abs() < 1e-3 * n as f32 && (p.v - v * n as f32).abs() < 1e-3 * n as f32);
            }
        }
        assert!(Camera::sees(HeadPose::default(), 0.0, 3.0, 1.6));
        // A face right above the robot's head, looking level: above the frame.
        assert!(!Camera::sees(HeadPose::default(), 0.0, 0.6, 1.7));
        assert!(Camera::sees(HeadPose { yaw: 0.0, pitch: pitch_towards(1.7, 0.6) }, 0.0, 0.6, 1.7));
    }
}
