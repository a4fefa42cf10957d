//! The DeepRacer-on-AWS validator's five runtime inputs (DEEPRACER.md §7) for a track: what
//! `export --check` and the app's "Check for the validator" feed the Python worker's runtime
//! tests.

use glam::DVec2;

use crate::track::Track;

/// The validator's five inputs (DEEPRACER.md §7) for `track`, as JSON: waypoints are the
/// inner border (the harness makes them a numpy array when numpy is installed).
pub fn validator_inputs(track: &Track) -> serde_json::Value {
    let inner = track.inner_border_m();
    let outer = track.outer_border_m();
    let centre = track.waypoints_m();
    let n = inner.len();
    let width = outer[0].distance(inner[0]);
    let inner_length: f64 = inner.windows(2).map(|w| w[0].distance(w[1])).sum();
    let unit = (outer[0] - centre[0]).normalize_or_zero();
    let xy = |p: DVec2| [p.x, p.y];
    let cases = [
        (
            "valid",
            xy((centre[0] + inner[0]) * 0.5),
            true,
            0.0,
            0.0,
            0,
            1,
            0.5,
            6.0,
            [0, 1],
        ),
        (
            "start",
            xy(inner[0]),
            true,
            0.0,
            0.0,
            0,
            1,
            0.1,
            0.2,
            [0, 1],
        ),
        (
            "progress",
            xy(inner[n / 2]),
            true,
            0.0,
            359.9,
            50,
            100,
            1.0,
            6.0,
            [3, 4],
        ),
        (
            "off-track",
            xy(centre[0] + unit * width),
            false,
            width,
            359.9,
            0,
            1,
            1.0,
            15.0,
            [0, 1],
        ),
        (
            "finish",
            xy(inner[n - 1]),
            true,
            0.0,
            359.9,
            100,
            10000,
            5.0,
            0.0,
            [n - 2, n - 1],
        ),
    ];
    // The validator's six fixed objects, as its source rounds them (not π).
    #[expect(clippy::approx_constant, reason = "the validator's value, 3.14, not π")]
    let objects = [
        (4.51, 1.33, true, 2.72, 1.95),
        (6.54, 1.41, true, 2.37, 4.14),
        (4.75, 3.14, false, -1.93, 8.00),
        (3.10, 4.13, true, -1.36, 10.02),
        (0.71, 4.22, false, 0.00, 12.57),
        (1.60, 1.71, true, 0.56, 15.09),
    ];
    let list: Vec<serde_json::Value> = cases
        .iter()
        .map(
            |(label, p, on, dfc, heading, progress, steps, speed, steer, closest)| {
                serde_json::json!({
                    "label": label,
                    "params": {
                        "x": p[0], "y": p[1],
                        "all_wheels_on_track": on, "is_offtrack": !on,
                        "distance_from_center": dfc,
                        "heading": heading,
                        "progress": progress,
                        "steps": steps,
                        "speed": speed,
                        "steering_angle": steer,
                        "closest_waypoints": closest,
                        "track_width": width,
                        "track_length": inner_length,
                        "is_left_of_center": true,
                        "is_reversed": true,
                        "is_crashed": false,
                        "object_in_camera": true,
                        "closest_objects": [0, 1],
                        "objects_location": objects.iter().map(|o| [o.0, o.1]).collect::<Vec<_>>(),
                        "objects_left_of_center": objects.iter().map(|o| o.2).collect::<Vec<_>>(),
                        "objects_heading": objects.iter().map(|o| o.3).collect::<Vec<_>>(),
                        "objects_distance": objects.iter().map(|o| o.4).collect::<Vec<_>>(),
                        "objects_speed": [0.2, 0.2, 0.2, 0.2, 0.2, 0.2],
                    }
                })
            },
        )
        .collect();
    serde_json::json!({
        "waypoints": inner.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        "cases": list,
    })
}
