//! The numeric parameters of a design ([`Knob`]): where each lives, its range, units and the
//! formula it enters. The validator and the app's sliders read the same table, and the app
//! names a knob by its constant (`knobs::CURVATURE_WINDOW`), so a wrong name does not compile.

use std::fmt;

use crate::reward::design::Design;
use crate::reward::term::Term;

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
    ($path:literal, $label:literal, $unit:literal, $min:expr, $max:expr, $formula:expr,
     $($field:ident).+) => {
        knob!(@make $path, $label, $unit, $min, $max, $formula, false, $($field).+)
    };
    (@make $path:literal, $label:literal, $unit:literal, $min:expr, $max:expr,
     $formula:expr, $log:expr, $($field:ident).+) => {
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
    ($path:literal, $label:literal, $unit:literal, $min:expr, $max:expr, $formula:expr,
     $($field:ident).+) => {
        knob!(@make $path, $label, $unit, $min, $max, $formula, true, $($field).+)
    };
}

/// A knob over a count (stored as `u32`).
macro_rules! count_knob {
    ($path:literal, $label:literal, $unit:literal, $min:expr, $max:expr, $formula:expr,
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
    Term::Progress.formula(),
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
    Term::Velocity.formula(),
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
    Term::Steering.formula(),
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

// The racing line and its terms.
pub const LINE_MARGIN_M: Knob = knob!(
    "line.margin_m",
    "Line margin",
    "m",
    crate::raceline::MARGIN_RANGE_M.0,
    crate::raceline::MARGIN_RANGE_M.1,
    "the line keeps this far from both borders (0.1155 m: all four wheels on at any heading)",
    line.margin_m
);

pub const LINE_GRIP_SHARE: Knob = knob!(
    "line.grip_share",
    "Line speed grip share",
    "",
    0.05,
    1.0,
    "v_line: the line's speed profile with a_lateral ≤ share · a_max (grip)",
    line.grip_share
);

pub const LINE_DISTANCE_WEIGHT: Knob = log_knob!(
    "line_distance.weight",
    "Line distance weight",
    "",
    0.0,
    100.0,
    "d = distance from (x, y) to the racing line",
    line_distance.weight
);

pub const LINE_DISTANCE_WIDTH_M: Knob = log_knob!(
    "line_distance.width_m",
    "Line distance width w",
    "m",
    0.01,
    2.0,
    "e^(−d²/(2w²))  or  max(0, 1 − d/w)  or  1 if d ≤ w",
    line_distance.width_m
);

pub const LINE_DISTANCE_OUTSIDE_VALUE: Knob = knob!(
    "line_distance.outside_value",
    "Line band outside value",
    "",
    0.0,
    1.0,
    "band: the value when d > w",
    line_distance.outside_value
);

pub const LINE_SPEED_WEIGHT: Knob = log_knob!(
    "line_speed.weight",
    "Line speed weight",
    "",
    0.0,
    100.0,
    "v_line = the line's speed command where the car is on it",
    line_speed.weight
);

pub const LINE_SPEED_ALPHA: Knob = log_knob!(
    "line_speed.alpha",
    "α (line speed)",
    "s/m",
    0.0,
    100.0,
    "e^(−α·|v_line − v|)  or  max(0, 1 − α·(v_line − v)²)",
    line_speed.alpha
);

pub const LINE_HEADING_WEIGHT: Knob = log_knob!(
    "line_heading.weight",
    "Line heading weight",
    "",
    0.0,
    100.0,
    "error = |direction from (x, y) to the line L ahead − heading|",
    line_heading.weight
);

pub const LINE_HEADING_LOOKAHEAD_M: Knob = knob!(
    "line_heading.lookahead_m",
    "Line look-ahead L",
    "m",
    0.0,
    5.0,
    "the target: the line point L metres along from where the car is on it",
    line_heading.lookahead_m
);

pub const LINE_HEADING_THRESHOLD_DEG: Knob = knob!(
    "line_heading.threshold_deg",
    "Line heading threshold",
    "deg",
    0.0,
    180.0,
    "threshold: 1 if error ≤ threshold, else the outside value (cosine: max(0, cos error))",
    line_heading.threshold_deg
);

pub const LINE_HEADING_OUTSIDE_VALUE: Knob = knob!(
    "line_heading.outside_value",
    "Line heading outside value",
    "",
    0.0,
    1.0,
    "threshold: the value when error > threshold",
    line_heading.outside_value
);

pub const PACE_WEIGHT: Knob = log_knob!(
    "pace.weight",
    "Pace weight",
    "",
    0.0,
    100.0,
    "N = steps · 100 / progress: the lap's projected steps",
    pace.weight
);

pub const PACE_FAST_SHARE: Knob = knob!(
    "pace.fast_share",
    "Pace: full marks at",
    "× line lap",
    0.5,
    10.0,
    "N_fast = share · T_line · 15;  value = clamp((N_slow − N)/(N_slow − N_fast), 0, 1)",
    pace.fast_share
);

pub const PACE_SLOW_SHARE: Knob = knob!(
    "pace.slow_share",
    "Pace: nothing at",
    "× line lap",
    0.5,
    20.0,
    "N_slow = share · T_line · 15;  value = clamp((N_slow − N)/(N_slow − N_fast), 0, 1)",
    pace.slow_share
);

pub const PACE_MIN_PROGRESS_PCT: Knob = knob!(
    "pace.min_progress_pct",
    "Pace from progress",
    "%",
    0.1,
    100.0,
    "the pace term is 0 until progress ≥ this (N is noise early in the lap)",
    pace.min_progress_pct
);

pub const PACE_FINISH_BONUS_PER_STEP: Knob = log_knob!(
    "pace.finish_bonus_per_step",
    "Finish bonus b",
    "per line step",
    0.0,
    1000.0,
    "on the call with progress = 100: value × (1 + b·N_line), N_line = T_line·15 steps",
    pace.finish_bonus_per_step
);

// Objects.
pub const OBJECT_CLEARANCE_WEIGHT: Knob = log_knob!(
    "object_clearance.weight",
    "Object clearance weight",
    "",
    0.0,
    100.0,
    "−max_i near(g_i)·max(0, 1 − l_i/c) over the objects bracketing the car",
    object_clearance.weight
);

pub const OBJECT_CLEARANCE_AHEAD_M: Knob = knob!(
    "object_clearance.ahead_m",
    "Object look-ahead",
    "m",
    0.1,
    10.0,
    "near(g) = 1 − g/ahead for 0 < g < ahead: g the gap along the centre line, \
     ((objects_distance − projection_distance) mod track_length)",
    object_clearance.ahead_m
);

pub const OBJECT_CLEARANCE_BEHIND_M: Knob = knob!(
    "object_clearance.behind_m",
    "Object alongside",
    "m",
    0.0,
    2.0,
    "near(g) = 1 for −behind ≤ g ≤ 0: the object is beside the car's body",
    object_clearance.behind_m
);

pub const OBJECT_CLEARANCE_CLEAR_M: Knob = knob!(
    "object_clearance.clear_m",
    "Lateral clearance",
    "m",
    0.05,
    2.0,
    "overlap(l) = max(0, 1 − l/clear), l = |car offset − object offset| from the centre line",
    object_clearance.clear_m
);

pub const SAMPLE_AVOID_WEIGHT: Knob = log_knob!(
    "sample_avoid.weight",
    "Avoid weight (AWS sample)",
    "",
    0.0,
    100.0,
    "weight × (1, or 0.5 / 0.2 / 0.001 with the next object in the car's lane and \
     objects_distance[next] < 0.8 / 0.5 / 0.3 m — a place along the track, not a gap)",
    sample_avoid.weight
);

pub const BASE_REWARD: Knob = knob!(
    "base_reward",
    "Base reward",
    "",
    -10.0,
    10.0,
    "R = base + Σ weight·term: every call starts from it (the AWS samples start from 0.001)",
    base_reward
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
    LINE_MARGIN_M,
    LINE_GRIP_SHARE,
    LINE_DISTANCE_WEIGHT,
    LINE_DISTANCE_WIDTH_M,
    LINE_DISTANCE_OUTSIDE_VALUE,
    LINE_SPEED_WEIGHT,
    LINE_SPEED_ALPHA,
    LINE_HEADING_WEIGHT,
    LINE_HEADING_LOOKAHEAD_M,
    LINE_HEADING_THRESHOLD_DEG,
    LINE_HEADING_OUTSIDE_VALUE,
    PACE_WEIGHT,
    PACE_FAST_SHARE,
    PACE_SLOW_SHARE,
    PACE_MIN_PROGRESS_PCT,
    PACE_FINISH_BONUS_PER_STEP,
    OBJECT_CLEARANCE_WEIGHT,
    OBJECT_CLEARANCE_AHEAD_M,
    OBJECT_CLEARANCE_BEHIND_M,
    OBJECT_CLEARANCE_CLEAR_M,
    SAMPLE_AVOID_WEIGHT,
    BASE_REWARD,
    ZIGZAG_THRESHOLD_DEG,
    ZIGZAG_FACTOR,
    OFFTRACK_REWARD,
];
