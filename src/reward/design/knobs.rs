//! The numeric parameters of a design ([`Knob`]): where each lives, its range, units and the
//! formula it enters. The validator and the app's sliders read the same table, and the app
//! names a knob by its constant (`knobs::CURVATURE_WINDOW`), so a wrong name does not compile.

use std::fmt;

use crate::reward::design::Design;

/// One numeric parameter of a design: where it lives, its range, units and the formula it
/// enters. The validator and the app's sliders read the same table.
#[derive(Clone, Copy)]
pub struct Knob {
    /// The JSON path, e.g. `progress.epsilon.fixed_m`.
    pub path: &'static str,
    pub label: &'static str,
    /// Unit for display ("m", "1/m", "m/s", "deg", "" for none).
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    /// Whether the value is a count (shown and stored as an integer).
    pub integer: bool,
    /// Whether a slider should be logarithmic (ranges over decades).
    pub logarithmic: bool,
    /// The formula the parameter enters, for a tooltip.
    pub formula: &'static str,
    pub get: fn(&Design) -> f64,
    pub set: fn(&mut Design, f64),
}

impl fmt::Debug for Knob {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Knob").field("path", &self.path).finish()
    }
}

impl Knob {
    /// The knob at a JSON path (for paths that come from outside: the web handle, tests).
    pub fn find(path: &str) -> Option<&'static Knob> {
        KNOBS.iter().find(|k| k.path == path)
    }
}

macro_rules! knob {
    ($path:literal, $label:literal, $unit:literal, $min:expr, $max:expr, $formula:literal,
     $($field:ident).+) => {
        knob!(@make $path, $label, $unit, $min, $max, $formula, false, $($field).+)
    };
    (@make $path:literal, $label:literal, $unit:literal, $min:expr, $max:expr,
     $formula:literal, $log:expr, $($field:ident).+) => {
        Knob {
            path: $path,
            label: $label,
            unit: $unit,
            min: $min,
            max: $max,
            integer: false,
            logarithmic: $log,
            formula: $formula,
            get: |d: &Design| d.$($field).+,
            set: |d: &mut Design, v: f64| d.$($field).+ = v,
        }
    };
}

/// A knob on a logarithmic slider.
macro_rules! log_knob {
    ($path:literal, $label:literal, $unit:literal, $min:expr, $max:expr, $formula:literal,
     $($field:ident).+) => {
        knob!(@make $path, $label, $unit, $min, $max, $formula, true, $($field).+)
    };
}

/// A knob over a count (stored as `u32`).
macro_rules! count_knob {
    ($path:literal, $label:literal, $unit:literal, $min:expr, $max:expr, $formula:literal,
     $($field:ident).+) => {
        Knob {
            path: $path,
            label: $label,
            unit: $unit,
            min: $min,
            max: $max,
            integer: true,
            logarithmic: false,
            formula: $formula,
            get: |d: &Design| f64::from(d.$($field).+),
            // Saturating float-to-int cast: NaN → 0, out of range → the limit.
            set: |d: &mut Design, v: f64| d.$($field).+ = v.round() as u32,
        }
    };
}

pub const CURVATURE_WINDOW: Knob = count_knob!(
    "curvature.window",
    "Curvature window",
    "waypoints",
    1.0,
    20.0,
    "κ = Menger curvature of the circle through waypoints next−w, next, next+w",
    curvature.window
);

// Progress.
pub const PROGRESS_WEIGHT: Knob = log_knob!(
    "progress.weight",
    "Progress weight w_p",
    "",
    0.0,
    100.0,
    "R = w_p·R_progress + w_s·R_steer + w_v·R_velocity + …",
    progress.weight
);

pub const PROGRESS_EPSILON_FIXED_M: Knob = log_knob!(
    "progress.epsilon.fixed_m",
    "ε (fixed)",
    "m",
    0.0,
    10.0,
    "R_progress = ΔProgress / (ΔL + ε)",
    progress.epsilon.fixed_m
);

pub const PROGRESS_EPSILON_ALPHA: Knob = log_knob!(
    "progress.epsilon.alpha",
    "α_ε (adaptive)",
    "",
    0.0,
    100.0,
    "ε = α_ε · mean(ΔL) over the last W steps",
    progress.epsilon.alpha
);

pub const PROGRESS_EPSILON_WINDOW: Knob = count_knob!(
    "progress.epsilon.window",
    "W (adaptive window)",
    "steps",
    1.0,
    1000.0,
    "ε = α_ε · mean(ΔL) over the last W steps",
    progress.epsilon.window
);

pub const PROGRESS_EPSILON_EPSILON0_M: Knob = log_knob!(
    "progress.epsilon.epsilon0_m",
    "ε0 (decaying, curvature)",
    "m",
    0.0,
    10.0,
    "ε_t = ε0 · e^(−β·t)  or  ε = ε0 · (1 + g·κ)",
    progress.epsilon.epsilon0_m
);

pub const PROGRESS_EPSILON_BETA: Knob = log_knob!(
    "progress.epsilon.beta",
    "β (decay per call)",
    "1/call",
    0.0,
    1.0,
    "ε_t = ε0 · e^(−β·t), t = reward calls since the process started",
    progress.epsilon.beta
);

pub const PROGRESS_EPSILON_GAIN_M: Knob = log_knob!(
    "progress.epsilon.gain_m",
    "g (curvature gain)",
    "m",
    0.0,
    100.0,
    "ε = ε0 · (1 + g·κ)",
    progress.epsilon.gain_m
);

// Velocity.
pub const VELOCITY_WEIGHT: Knob = log_knob!(
    "velocity.weight",
    "Velocity weight w_v",
    "",
    0.0,
    100.0,
    "R = w_p·R_progress + w_s·R_steer + w_v·R_velocity + …",
    velocity.weight
);

pub const VELOCITY_ALPHA: Knob = log_knob!(
    "velocity.alpha",
    "α (velocity)",
    "s/m",
    0.0,
    100.0,
    "R_velocity = e^(−α·|v_target − v|)  or  max(0, 1 − α·(v_target − v)²)",
    velocity.alpha
);

pub const VELOCITY_TARGET_MPS: Knob = knob!(
    "velocity.target_mps",
    "v_target",
    "m/s",
    0.0,
    5.0,
    "R_velocity = e^(−α·|v_target − v|)",
    velocity.target_mps
);

// Steering.
pub const STEERING_WEIGHT: Knob = log_knob!(
    "steering.weight",
    "Steering weight w_s",
    "",
    0.0,
    100.0,
    "R = w_p·R_progress + w_s·R_steer + w_v·R_velocity + …",
    steering.weight
);

pub const STEERING_K_PER_DEG: Knob = log_knob!(
    "steering.k_per_deg",
    "k",
    "1/deg",
    0.0,
    10.0,
    "R_steer = −k · |Δθ_steer| · (1 − w_curve) · v_scale",
    steering.k_per_deg
);

pub const STEERING_GAMMA_VALUE: Knob = log_knob!(
    "steering.gamma.value",
    "γ (fixed)",
    "m or 1/m",
    0.0,
    1000.0,
    "w_curve = min(γ·κ, 1) (γ in m)  or  κ / (κ + γ) (γ in 1/m)",
    steering.gamma.value
);

pub const STEERING_GAMMA_ALPHA: Knob = log_knob!(
    "steering.gamma.alpha",
    "α_γ (adaptive)",
    "",
    0.0,
    1000.0,
    "γ = α_γ · mean(κ) over the track or a window of waypoints",
    steering.gamma.alpha
);

pub const STEERING_GAMMA_HALF_WINDOW: Knob = count_knob!(
    "steering.gamma.half_window",
    "γ window half-width",
    "waypoints",
    0.0,
    100.0,
    "mean(κ) over waypoints next−h … next+h",
    steering.gamma.half_window
);

pub const STEERING_REFERENCE_SPEED_MPS: Knob = knob!(
    "steering.reference_speed_mps",
    "v_ref (speed scale)",
    "m/s",
    0.1,
    5.0,
    "v_scale = v / v_ref",
    steering.reference_speed_mps
);

// Segments.
pub const SEGMENTS_THRESHOLD_PER_M: Knob = log_knob!(
    "segments.threshold_per_m",
    "Curve threshold κ_c",
    "1/m",
    0.0,
    100.0,
    "a curve where κ ≥ κ_c, else a straight",
    segments.threshold_per_m
);

pub const SEGMENTS_STRAIGHT_PROGRESS: Knob = knob!(
    "segments.straight.progress",
    "Straight ×w_p",
    "",
    0.0,
    10.0,
    "w_p on a straight = w_p · factor",
    segments.straight.progress
);

pub const SEGMENTS_STRAIGHT_STEERING: Knob = knob!(
    "segments.straight.steering",
    "Straight ×w_s",
    "",
    0.0,
    10.0,
    "w_s on a straight = w_s · factor",
    segments.straight.steering
);

pub const SEGMENTS_STRAIGHT_VELOCITY: Knob = knob!(
    "segments.straight.velocity",
    "Straight ×w_v",
    "",
    0.0,
    10.0,
    "w_v on a straight = w_v · factor",
    segments.straight.velocity
);

pub const SEGMENTS_CURVE_PROGRESS: Knob = knob!(
    "segments.curve.progress",
    "Curve ×w_p",
    "",
    0.0,
    10.0,
    "w_p in a curve = w_p · factor",
    segments.curve.progress
);

pub const SEGMENTS_CURVE_STEERING: Knob = knob!(
    "segments.curve.steering",
    "Curve ×w_s",
    "",
    0.0,
    10.0,
    "w_s in a curve = w_s · factor",
    segments.curve.steering
);

pub const SEGMENTS_CURVE_VELOCITY: Knob = knob!(
    "segments.curve.velocity",
    "Curve ×w_v",
    "",
    0.0,
    10.0,
    "w_v in a curve = w_v · factor",
    segments.curve.velocity
);

// AWS samples and rules.
pub const CENTERLINE_WEIGHT: Knob = log_knob!(
    "centerline.weight",
    "Centre-line weight",
    "",
    0.0,
    100.0,
    "1 / 0.5 / 0.1 / 0.001 within 0.1 / 0.25 / 0.5 / beyond of track_width",
    centerline.weight
);

pub const BORDERS_WEIGHT: Knob = log_knob!(
    "borders.weight",
    "Borders weight",
    "",
    0.0,
    100.0,
    "1 if all wheels on and track_width/2 − distance_from_center ≥ margin, else 0.001",
    borders.weight
);

pub const BORDERS_MARGIN_M: Knob = knob!(
    "borders.margin_m",
    "Border margin",
    "m",
    0.0,
    1.0,
    "1 if track_width/2 − distance_from_center ≥ margin",
    borders.margin_m
);

pub const HEADING_WEIGHT: Knob = log_knob!(
    "heading.weight",
    "Heading weight",
    "",
    0.0,
    100.0,
    "error = |direction(waypoints prev → next) − heading|",
    heading.weight
);

pub const HEADING_THRESHOLD_DEG: Knob = knob!(
    "heading.threshold_deg",
    "Heading threshold",
    "deg",
    0.0,
    180.0,
    "1 if error ≤ threshold, else the outside value",
    heading.threshold_deg
);

pub const HEADING_OUTSIDE_VALUE: Knob = knob!(
    "heading.outside_value",
    "Heading outside value",
    "",
    0.0,
    1.0,
    "the heading term beyond the threshold",
    heading.outside_value
);

pub const STEP_COST_COST: Knob = log_knob!(
    "step_cost.cost",
    "Cost per step",
    "",
    0.0,
    100.0,
    "R ← R − cost on every call",
    step_cost.cost
);

pub const ZIGZAG_THRESHOLD_DEG: Knob = knob!(
    "zigzag.threshold_deg",
    "Zig-zag threshold",
    "deg",
    0.0,
    30.0,
    "if |steering_angle| > threshold: R ← R − (1 − f)·|R|",
    zigzag.threshold_deg
);

pub const ZIGZAG_FACTOR: Knob = knob!(
    "zigzag.factor",
    "Zig-zag factor f",
    "",
    0.0,
    1.0,
    "if |steering_angle| > threshold: R ← R − (1 − f)·|R|",
    zigzag.factor
);

pub const OFFTRACK_REWARD: Knob = knob!(
    "offtrack.reward",
    "Off-track reward",
    "",
    -100.0,
    100.0,
    "R = this value when off track",
    offtrack.reward
);

/// Every numeric parameter, in the order the designer panel shows them.
pub static KNOBS: &[Knob] = &[
    CURVATURE_WINDOW,
    PROGRESS_WEIGHT,
    PROGRESS_EPSILON_FIXED_M,
    PROGRESS_EPSILON_ALPHA,
    PROGRESS_EPSILON_WINDOW,
    PROGRESS_EPSILON_EPSILON0_M,
    PROGRESS_EPSILON_BETA,
    PROGRESS_EPSILON_GAIN_M,
    VELOCITY_WEIGHT,
    VELOCITY_ALPHA,
    VELOCITY_TARGET_MPS,
    STEERING_WEIGHT,
    STEERING_K_PER_DEG,
    STEERING_GAMMA_VALUE,
    STEERING_GAMMA_ALPHA,
    STEERING_GAMMA_HALF_WINDOW,
    STEERING_REFERENCE_SPEED_MPS,
    SEGMENTS_THRESHOLD_PER_M,
    SEGMENTS_STRAIGHT_PROGRESS,
    SEGMENTS_STRAIGHT_STEERING,
    SEGMENTS_STRAIGHT_VELOCITY,
    SEGMENTS_CURVE_PROGRESS,
    SEGMENTS_CURVE_STEERING,
    SEGMENTS_CURVE_VELOCITY,
    CENTERLINE_WEIGHT,
    BORDERS_WEIGHT,
    BORDERS_MARGIN_M,
    HEADING_WEIGHT,
    HEADING_THRESHOLD_DEG,
    HEADING_OUTSIDE_VALUE,
    STEP_COST_COST,
    ZIGZAG_THRESHOLD_DEG,
    ZIGZAG_FACTOR,
    OFFTRACK_REWARD,
];
