//! A public place described as a TOML file: who comes, how they move, what the
//! room looks like, how noisy the sensors are. The presets in `sim/scenes/`
//! are such files; a user copies one to describe their own place.
//!
//! The human response model (how people react to the robot) is not part of a
//! scene: it is one documented model for every place (`docs/simulator.md`),
//! so that a scene cannot be tuned to make a result come out.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The presets shipped in `sim/scenes/`, by name.
pub const PRESETS: [(&str, &str); 3] = [
    ("cafeteria", include_str!("../../scenes/cafeteria.toml")),
    ("reception", include_str!("../../scenes/reception.toml")),
    ("common-room", include_str!("../../scenes/common-room.toml")),
];

#[derive(Debug, thiserror::Error)]
pub enum SceneConfigError {
    #[error("cannot read scene file {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("scene {origin} is not valid TOML for a scene: {message}")]
    Parse { origin: String, message: String },
    #[error("scene {origin}: `{key}` {reason}")]
    Invalid { origin: String, key: &'static str, reason: String },
    #[error(
        "unknown scene preset {0:?}: expected one of cafeteria, reception, common-room, or a path to a .toml file"
    )]
    UnknownPreset(String),
}

/// One public place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Short name, used in dataset descriptions and logs.
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub area: AreaConfig,
    pub arrivals: ArrivalConfig,
    pub people: PeopleConfig,
    pub lighting: LightingConfig,
    pub background: BackgroundConfig,
    pub sensor: SensorConfig,
    pub episode: EpisodeConfig,
}

/// The floor in front of the robot: x across (robot at x = 0), y ahead.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaConfig {
    /// Width of the walkable floor, metres, centred on the robot.
    pub width_m: f32,
    /// How far the floor reaches ahead of the robot, metres.
    pub depth_m: f32,
    /// Distance from the robot to the wall it faces, metres (at least `depth_m`).
    pub wall_distance_m: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArrivalConfig {
    /// Mean arrivals of a party (one person or a group) per minute.
    pub parties_per_minute: f32,
    /// Relative weights of party sizes 1, 2, 3, 4.
    pub party_size_weights: [f32; 4],
    /// No new party enters while this many people are in the area.
    pub max_people: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeopleConfig {
    /// Relative weights of what an arriving party came to do: pass through,
    /// come to the robot, or stay a while at a spot in the room.
    pub pass_weight: f32,
    pub approach_weight: f32,
    pub linger_weight: f32,
    /// Share of people on their own busy with a phone, or with a camera.
    pub phone_share: f32,
    pub camera_share: f32,
    /// Mean and spread (half-width of a uniform draw) of the hidden engagement,
    /// in [0, 1], that people bring with them.
    pub engagement_mean: f32,
    pub engagement_spread: f32,
    /// How long lingering parties stay, minutes: drawn uniformly in this range.
    pub linger_minutes: [f32; 2],
    /// Walking speed, m/s, drawn uniformly in this range.
    pub walking_speed: [f32; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightingConfig {
    /// Overall gain on the room's gray values (1 = as drawn).
    pub brightness: f32,
    /// Amplitude of the slow drift of the gain (daylight, clouds), as a fraction.
    pub drift: f32,
    /// Period of that drift, seconds.
    pub drift_period_s: f32,
    /// Frame-to-frame flicker of the gain, as a fraction (standard deviation).
    pub flicker: f32,
    /// Sudden changes of the light level (a lamp, the sun), per hour.
    pub changes_per_hour: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackgroundConfig {
    /// Seed of the room's layout: the same seed draws the same room.
    pub layout_seed: u64,
    /// Gray value of the walls, 0-255.
    pub wall_shade: u8,
    /// Gray value of the floor, 0-255.
    pub floor_shade: u8,
    /// Amplitude of the low-frequency texture of walls and floor, gray levels.
    pub texture: u8,
    /// Number of pieces of furniture and clutter (tables, chairs, plants, shelves).
    pub clutter: usize,
    /// Number of windows (bright panels high on the walls).
    pub windows: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Standard deviation of the gray camera's noise, gray levels.
    pub gray_noise: f32,
    /// Standard deviation of the depth noise as a fraction of the distance.
    pub depth_noise: f32,
    /// Share of depth pixels with no reading (255).
    pub depth_dropout: f32,
    /// Beyond this distance the depth sensor reads nothing (255), metres.
    pub depth_range_m: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Interaction steps per episode (the last one is terminal).
    pub steps: usize,
    /// Seconds simulated before the first state, so an episode starts with
    /// the room already populated.
    pub warmup_s: usize,
}

impl SceneConfig {
    /// A preset by name, or a TOML file when `name_or_path` is not one.
    pub fn load(name_or_path: &str) -> Result<SceneConfig, SceneConfigError> {
        if let Some((_, text)) = PRESETS.iter().find(|(n, _)| *n == name_or_path) {
            return SceneConfig::from_toml(text, &format!("preset {name_or_path}"));
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            return SceneConfig::from_file(path);
        }
        Err(SceneConfigError::UnknownPreset(name_or_path.to_string()))
    }

    pub fn preset(name: &str) -> Result<SceneConfig, SceneConfigError> {
        match PRESETS.iter().find(|(n, _)| *n == name) {
            Some((_, text)) => SceneConfig::from_toml(text, &format!("preset {name}")),
            None => Err(SceneConfigError::UnknownPreset(name.to_string())),
        }
    }

    pub fn from_file(path: &Path) -> Result<SceneConfig, SceneConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneConfigError::Io { path: path.display().to_string(), source })?;
        SceneConfig::from_toml(&text, &path.display().to_string())
    }

    /// Parses and validates; `origin` names the source in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<SceneConfig, SceneConfigError> {
        let config: SceneConfig = toml::from_str(text)
            .map_err(|e| SceneConfigError::Parse { origin: origin.to_string(), message: e.to_string() })?;
        config.validate(origin)?;
        Ok(config)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene config always serialises")
    }

    /// Checks every value a simulation depends on; the error names the key.
    pub fn validate(&self, origin: &str) -> Result<(), SceneConfigError> {
        let bad = |key: &'static str, reason: String| {
            Err(SceneConfigError::Invalid { origin: origin.to_string(), key, reason })
        };
        let range = |key: &'static str, v: f32, lo: f32, hi: f32| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                bad(key, format!("must be in [{lo}, {hi}], got {v}"))
            }
        };
        // The name becomes a folder name (`hri-sim test-set`): keep it to one path component.
        if self.name.is_empty()
            || self.name.len() > 64
            || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return bad("name", format!("must be 1-64 letters, digits, '-' or '_', got {:?}", self.name));
        }
        let a = &self.area;
        range("area.width_m", a.width_m, 2.0, 40.0)?;
        range("area.depth_m", a.depth_m, 2.0, 30.0)?;
        range("area.wall_distance_m", a.wall_distance_m, 2.0, 50.0)?;
        if a.wall_distance_m < a.depth_m {
            return bad("area.wall_distance_m", format!("must be at least area.depth_m ({})", a.depth_m));
        }
        let r = &self.arrivals;
        range("arrivals.parties_per_minute", r.parties_per_minute, 0.0, 60.0)?;
        if r.party_size_weights.iter().any(|w| !w.is_finite() || !(0.0..=1e6).contains(w))
            || r.party_size_weights.iter().sum::<f32>() <= 0.0
        {
            return bad("arrivals.party_size_weights", "must be four weights in [0, 1e6], not all zero".into());
        }
        if !(1..=32).contains(&r.max_people) {
            return bad("arrivals.max_people", format!("must be in [1, 32], got {}", r.max_people));
        }
        if r.parties_per_minute > 0.0 && !(0..r.max_people.min(4)).any(|k| r.party_size_weights[k] > 0.0) {
            return bad(
                "arrivals.max_people",
                format!(
                    "is {}: smaller than every party size with a weight, so nobody could ever arrive",
                    r.max_people
                ),
            );
        }
        let p = &self.people;
        range("people.pass_weight", p.pass_weight, 0.0, 1e6)?;
        range("people.approach_weight", p.approach_weight, 0.0, 1e6)?;
        range("people.linger_weight", p.linger_weight, 0.0, 1e6)?;
        if p.pass_weight + p.approach_weight + p.linger_weight <= 0.0 {
            return bad("people.pass_weight", "pass, approach and linger weights must not all be zero".into());
        }
        range("people.phone_share", p.phone_share, 0.0, 1.0)?;
        range("people.camera_share", p.camera_share, 0.0, 1.0)?;
        if p.phone_share + p.camera_share > 1.0 {
            return bad("people.camera_share", "phone_share + camera_share must be at most 1".into());
        }
        range("people.engagement_mean", p.engagement_mean, 0.0, 1.0)?;
        range("people.engagement_spread", p.engagement_spread, 0.0, 1.0)?;
        let pair = |key: &'static str, v: [f32; 2], lo: f32, hi: f32| {
            if v.iter().all(|x| x.is_finite() && (lo..=hi).contains(x)) && v[0] <= v[1] {
                Ok(())
            } else {
                bad(key, format!("must be [low, high] with {lo} <= low <= high <= {hi}, got {v:?}"))
            }
        };
        pair("people.linger_minutes", p.linger_minutes, 0.1, 240.0)?;
        pair("people.walking_speed", p.walking_speed, 0.2, 3.0)?;
        let l = &self.lighting;
        range("lighting.brightness", l.brightness, 0.1, 3.0)?;
        range("lighting.drift", l.drift, 0.0, 0.9)?;
        range("lighting.drift_period_s", l.drift_period_s, 1.0, 1e6)?;
        range("lighting.flicker", l.flicker, 0.0, 0.5)?;
        range("lighting.changes_per_hour", l.changes_per_hour, 0.0, 3600.0)?;
        let b = &self.background;
        if b.clutter > 200 {
            return bad("background.clutter", format!("must be at most 200, got {}", b.clutter));
        }
        if b.windows > 50 {
            return bad("background.windows", format!("must be at most 50, got {}", b.windows));
        }
        if b.texture > 100 {
            return bad("background.texture", format!("must be at most 100, got {}", b.texture));
        }
        let s = &self.sensor;
        range("sensor.gray_noise", s.gray_noise, 0.0, 30.0)?;
        range("sensor.depth_noise", s.depth_noise, 0.0, 0.3)?;
        range("sensor.depth_dropout", s.depth_dropout, 0.0, 0.5)?;
        range("sensor.depth_range_m", s.depth_range_m, 1.0, 20.0)?;
        let e = &self.episode;
        if !(1..=1_000_000).contains(&e.steps) {
            return bad("episode.steps", format!("must be in [1, 1000000], got {}", e.steps));
        }
        if e.warmup_s > 36_000 {
            return bad("episode.warmup_s", format!("must be at most 36000, got {}", e.warmup_s));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_validates_and_round_trips() {
        for (name, _) in PRESETS {
            let c = SceneConfig::preset(name).unwrap();
            assert_eq!(c.name, name);
            assert_eq!(SceneConfig::from_toml(&c.to_toml(), "round trip").unwrap(), c);
        }
    }

    #[test]
    fn presets_differ_where_the_places_differ() {
        let cafe = SceneConfig::preset("cafeteria").unwrap();
        let reception = SceneConfig::preset("reception").unwrap();
        let common = SceneConfig::preset("common-room").unwrap();
        assert!(cafe.arrivals.parties_per_minute > 2.0 * reception.arrivals.parties_per_minute);
        assert!(cafe.people.pass_weight > cafe.people.approach_weight);
        assert!(reception.people.approach_weight > reception.people.pass_weight);
        assert!(common.people.linger_weight > common.people.pass_weight);
    }

    #[test]
    fn a_bad_value_is_refused_with_its_key_and_reason() {
        let text = SceneConfig::preset("cafeteria").unwrap().to_toml().replace("max_people = 10", "max_people = 0");
        let err = SceneConfig::from_toml(&text, "my.toml").unwrap_err().to_string();
        assert!(err.contains("my.toml") && err.contains("`arrivals.max_people`") && err.contains("got 0"), "{err}");

        let mut c = SceneConfig::preset("reception").unwrap();
        c.people.phone_share = 0.8;
        c.people.camera_share = 0.5;
        let err = c.validate("x").unwrap_err().to_string();
        assert!(err.contains("people.camera_share"), "{err}");
        c = SceneConfig::preset("reception").unwrap();
        c.people.walking_speed = [1.5, 1.0];
        assert!(c.validate("x").unwrap_err().to_string().contains("people.walking_speed"));
        c = SceneConfig::preset("reception").unwrap();
        c.sensor.gray_noise = f32::NAN;
        assert!(c.validate("x").unwrap_err().to_string().contains("sensor.gray_noise"));
        c = SceneConfig::preset("reception").unwrap();
        c.arrivals.max_people = 1;
        c.arrivals.party_size_weights = [0.0, 1.0, 1.0, 0.0];
        assert!(c.validate("x").unwrap_err().to_string().contains("nobody could ever arrive"));
        c.arrivals.party_size_weights = [1e30, 1.0, 1.0, 0.0];
        assert!(c.validate("x").unwrap_err().to_string().contains("party_size_weights"));
        c = SceneConfig::preset("reception").unwrap();
        c.name = "../elsewhere".into();
        assert!(c.validate("x").unwrap_err().to_string().contains("`name`"));
    }

    #[test]
    fn unknown_and_missing_keys_are_refused_by_name() {
        let text = SceneConfig::preset("cafeteria").unwrap().to_toml();
        let err = SceneConfig::from_toml(&text.replace("[lighting]", "[lighting]\nglare = 1"), "f").unwrap_err();
        assert!(err.to_string().contains("glare"), "{err}");
        let err = SceneConfig::from_toml(&text.replace("clutter =", "clutterr ="), "f").unwrap_err();
        assert!(err.to_string().contains("clutter"), "{err}");
        assert!(matches!(SceneConfig::load("atrium"), Err(SceneConfigError::UnknownPreset(_))));
        assert!(matches!(SceneConfig::load("/nonexistent/atrium.toml"), Err(SceneConfigError::Io { .. })));
    }
}
