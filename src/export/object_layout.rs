//! The standard layout the object-key checker runs a reward on (OBJECTS.md §10): DeepRacer-on-AWS's
//! default object-avoidance boxes (0.15 inside, 0.30 outside, 0.45 inside) on A to Z Speedway
//! clockwise, its default track, and on re:Invent 2018, with the car every 5 cm round the lap on
//! the centre line and 0.25 m either side of it, heading along the track at 1 m/s: the 2,061
//! positions at which OBJECTS.md found the AWS sample's avoid term silent.
//!
//! ```
//! let layout = reward_studio::export::object_layout::standard_layout().unwrap();
//! assert_eq!(layout.positions, 2061);
//! assert_eq!(layout.json["tracks"].as_array().unwrap().len(), 2);
//! ```

use std::sync::{Arc, OnceLock};

use glam::DVec2;

use crate::deepracer::objects::Obstacles;
use crate::deepracer::params::{Params, ParamsBuilder};
use crate::track::{Track, catalog};

/// The layout's tracks: DeepRacer-on-AWS's default training track, and re:Invent 2018.
pub const LAYOUT_TRACKS: [&str; 2] = ["reInvent2019_wide_cw", "reinvent_base"];

/// The car's positions along the centre line, m apart.
pub const STEP_M: f64 = 0.05;

/// The car's lateral offsets from the centre line (m, left positive).
pub const OFFSETS_M: [f64; 3] = [0.0, 0.25, -0.25];

/// The car's speed at every position (m/s).
pub const SPEED_MPS: f64 = 1.0;

/// What the checker's request carries of the layout.
#[derive(Clone, Debug)]
pub struct StandardLayout {
    /// `{"label", "tracks": [{"track", "waypoints", "cases": [{"at", "params"}]}]}`.
    pub json: serde_json::Value,
    /// The number of cases.
    pub positions: usize,
    /// A time trial's params on the first track (the object keys' defaults).
    pub time_trial: serde_json::Value,
}

/// The layout, built once its tracks can be loaded (natively always; in the browser once
/// they are fetched, which "Check for the validator" waits for): an error is not kept.
pub fn standard_layout() -> Result<&'static StandardLayout, String> {
    static LAYOUT: OnceLock<StandardLayout> = OnceLock::new();
    if let Some(layout) = LAYOUT.get() {
        return Ok(layout);
    }
    let built = build()?;
    Ok(LAYOUT.get_or_init(|| built))
}

fn build() -> Result<StandardLayout, String> {
    let mut tracks = Vec::new();
    let mut positions = 0;
    let mut time_trial = serde_json::Value::Null;
    for id in LAYOUT_TRACKS {
        let track = catalog::find(id)
            .ok_or_else(|| format!("the standard layout's track {id} is not in the catalogue"))?
            .load()
            .map_err(|e| format!("{id}: {e}"))?;
        let scene = Arc::new(Obstacles::default().scene(&track, 0));
        let mut cases = Vec::new();
        for offset_m in OFFSETS_M {
            let mut builder = ParamsBuilder::new(&track, 0.0).with_scene(Some(scene.clone()));
            for (k, s_m) in stations(&track).enumerate() {
                let (front_m, heading_deg) = car_at(&track, s_m, offset_m);
                let params = builder.params_at_front_point(
                    front_m,
                    heading_deg,
                    SPEED_MPS,
                    0.0,
                    (k + 2) as f64,
                    true,
                    false,
                );
                cases.push(serde_json::json!({
                    "at": format!("{s_m:.2} m along the centre line, {offset_m:+.2} m across"),
                    "params": bare(params),
                }));
            }
        }
        if time_trial.is_null() {
            let (front_m, heading_deg) = car_at(&track, 1.0, 0.0);
            let params = ParamsBuilder::new(&track, 0.0).params_at_front_point(
                front_m,
                heading_deg,
                SPEED_MPS,
                0.0,
                2.0,
                true,
                false,
            );
            time_trial = bare(params);
        }
        positions += cases.len();
        let waypoints: Vec<[f64; 2]> = track.waypoints_m().iter().map(|p| [p.x, p.y]).collect();
        tracks.push(serde_json::json!({"track": id, "waypoints": waypoints, "cases": cases}));
    }
    let label = "the standard layout (DeepRacer-on-AWS's default three boxes, at 15 % inside, \
                 30 % outside and 45 % inside, on A to Z Speedway clockwise and re:Invent 2018; \
                 the car every 5 cm on the centre line and 0.25 m either side)";
    Ok(StandardLayout {
        json: serde_json::json!({"label": label, "tracks": tracks}),
        positions,
        time_trial,
    })
}

/// Arc lengths 0, 5 cm, 10 cm, … short of the lap's length.
fn stations(track: &Track) -> impl Iterator<Item = f64> + use<> {
    let length_m = track.length_m();
    (0..)
        .map(|k| k as f64 * STEP_M)
        .take_while(move |s| *s < length_m)
}

/// The front point `offset_m` left of the centre line at `s_m`, and the track's heading there
/// (degrees, as `params` has it).
fn car_at(track: &Track, s_m: f64, offset_m: f64) -> (DVec2, f64) {
    let centre = track.centre_line();
    let length_m = track.length_m();
    let ahead = centre.interpolate((s_m + 0.01).rem_euclid(length_m));
    let behind = centre.interpolate((s_m - 0.01).rem_euclid(length_m));
    let along = (ahead - behind).normalize_or_zero();
    let left = DVec2::new(-along.y, along.x);
    let heading_deg = crate::util::math::atan2(along.y, along.x).to_degrees();
    (centre.interpolate(s_m) + left * offset_m, heading_deg)
}

/// The params as the worker takes them: `waypoints` are sent once per track.
fn bare(mut params: Params) -> serde_json::Value {
    params.waypoints = Arc::new([]);
    serde_json::to_value(&params).unwrap_or(serde_json::Value::Null)
}
