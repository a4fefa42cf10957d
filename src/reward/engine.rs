//! The composite reward: a [`Design`] evaluated on a sequence of `params` dicts.
//!
//! The engine sees nothing but what DeepRacer passes to `reward_function(params)`, plus the
//! state a Python module would keep in globals between calls ([`RewardState`]), so the export
//! reproduces it exactly. Per call:
//!
//! 1. **New episode?** Yes on the first call of the process, when `steps ≤ 2` (the simulator's
//!    first call sees 2), when `steps` did not grow since the previous call, or when `progress`
//!    jumped by more than 50 points. On a new episode nothing is measured against the previous
//!    call: ΔL = ΔProgress = Δθ = 0 and the progress term is 0.
//! 2. **Measured:** ΔL = |(x, y) − (x, y)_prev| (the front point), ΔProgress = progress −
//!    progress_prev (× track_length/100 in metres), Δθ = |steering_angle −
//!    steering_angle_prev| in degrees; ΔL joins the window of the last W step lengths (kept
//!    across episodes, like a module-level list). t = the number of earlier calls of the process.
//! 3. **κ** = the windowed Menger curvature at waypoint `closest_waypoints[1]`
//!    ([`crate::reward::curvature`]).
//! 4. **Terms**, each its weight × value when enabled: progress, velocity, steering (the
//!    paper's three, with the segment factors), centre line, borders, heading, step cost, and
//!    the racing-line terms — distance to the line, speed against the line's, heading to the
//!    line ahead, lap pace — against the engine's [`LineTable`] (0 without one) — and the
//!    object clearance ([`crate::reward::objects`]).
//! 5. **Total** = the sum in that order; then the zig-zag rule, then the off-track rule; a
//!    non-finite total becomes 0, and the result is clamped to ±1e5 (DeepRacer's limit).
//!
//! ```
//! use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, track::catalog};
//! use reward_studio::reward::{engine::RewardEngine, presets};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let mut builder = ParamsBuilder::new(&track, 0.0);
//! let mut engine = RewardEngine::new(presets::preset("centerline").unwrap());
//! let params = builder.params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
//! assert_eq!(engine.reward(&params).total, 1.0); // on the centre line
//! ```

use crate::util::math;
use std::collections::VecDeque;
use std::sync::Arc;

use glam::DVec2;
use serde::Serialize;
use serde::ser::SerializeMap as _;

use crate::deepracer::STEPS_PER_SEC;
use crate::deepracer::params::Params;
use crate::reward::curvature::CurvatureCache;
use crate::reward::design::{
    Design, EpsilonMode, EpsilonSettings, GammaMode, HeadingShape, HeadingTerm, OffTrackCondition,
    ProgressUnits, SegmentMode, SegmentWeights, SpeedScale, SteeringTerm, VelocityShape,
};
use crate::reward::design::{LineDistanceShape, LineHeadingTerm, PaceTerm};
use crate::reward::formulas::{
    ZeroDistanceRule, adaptive_epsilon, curvature_epsilon, curve_weight, decaying_epsilon,
    finite_or_zero, progress_per_distance, steering_penalty, velocity_exponential,
    velocity_quadratic,
};
use crate::reward::line::{LineProjection, LineTable};
use crate::reward::objects::{self, ObjectMeasures};
use crate::reward::samples;
use crate::reward::term::Term;

/// DeepRacer fails the job for |reward| > 1e5 (DEEPRACER.md §6).
pub const REWARD_LIMIT: f64 = 1e5;

/// A jump of `progress` by more than this many points between calls starts a new episode.
pub const PROGRESS_JUMP_PCT: f64 = 50.0;

/// One term's part of a reward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TermValue {
    pub enabled: bool,
    /// The term before weighting (R_progress, R_velocity, …).
    pub value: f64,
    /// The weight in effect (segment factors included).
    pub weight: f64,
    /// weight × value: what the term adds to the total.
    pub contribution: f64,
}

/// A reward and everything that went into it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Breakdown {
    /// What `reward_function` returns.
    pub total: f64,
    /// The sum of the contributions, before the zig-zag and off-track rules and the clamp.
    pub weighted_sum: f64,
    #[serde(serialize_with = "serialize_enabled_terms")]
    pub terms: [TermValue; Term::COUNT],
    /// t: reward calls of this process before this one.
    pub call: u64,
    pub new_episode: bool,
    pub delta_distance_m: f64,
    /// ΔProgress in the progress term's units.
    pub delta_progress: f64,
    pub delta_steering_deg: f64,
    pub curvature_per_m: f64,
    pub epsilon_m: f64,
    pub gamma: f64,
    pub curve_weight: f64,
    /// 0 on a straight, 1 in a curve, between when blending.
    pub curve_share: f64,
    pub heading_error_deg: f64,
    /// The racing-line measurements (0 without a line).
    pub line: LineMeasures,
    /// The objects bracketing the car (0 without objects).
    pub objects: ObjectMeasures,
    pub zigzag_applied: bool,
    pub offtrack_applied: bool,
}

/// Where the car is against the racing line, and its lap's pace.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct LineMeasures {
    /// From (x, y) to the nearest point of the line.
    pub distance_m: f64,
    /// The line's speed command there.
    pub speed_mps: f64,
    /// |direction from (x, y) to the line ahead − heading|, degrees in [0, 180].
    pub heading_error_deg: f64,
    /// `steps · 100 / progress` (0 before the pace term's minimum progress).
    pub projected_steps: f64,
}

impl Breakdown {
    pub fn term(&self, term: Term) -> &TermValue {
        &self.terms[term.index()]
    }

    /// A reward known only by its total (what a Python reward returns): no terms, nothing
    /// measured; `call` is t, the calls of the run before this one.
    pub fn total_only(total: f64, call: u64) -> Self {
        Self {
            total,
            weighted_sum: total,
            terms: [TermValue::default(); Term::COUNT],
            call,
            new_episode: false,
            delta_distance_m: 0.0,
            delta_progress: 0.0,
            delta_steering_deg: 0.0,
            curvature_per_m: 0.0,
            epsilon_m: 0.0,
            gamma: 0.0,
            curve_weight: 0.0,
            curve_share: 0.0,
            heading_error_deg: 0.0,
            line: LineMeasures::default(),
            objects: ObjectMeasures::default(),
            zigzag_applied: false,
            offtrack_applied: false,
        }
    }
}

fn serialize_enabled_terms<S: serde::Serializer>(
    terms: &[TermValue; Term::COUNT],
    s: S,
) -> Result<S::Ok, S::Error> {
    let mut map = s.serialize_map(None)?;
    for term in Term::ALL {
        let value = &terms[term.index()];
        if value.enabled {
            map.serialize_entry(term.key(), value)?;
        }
    }
    map.end()
}

/// What the reward function remembers between calls (module-level globals in the export).
#[derive(Clone, Debug, Default)]
pub struct RewardState {
    calls: u64,
    previous: Option<PreviousCall>,
    recent_distances_m: VecDeque<f64>,
    /// κ per waypoint of the params' list, for the curvature and the adaptive γ (the track's
    /// mean or a window's).
    curvatures: CurvatureCache,
}

#[derive(Clone, Copy, Debug)]
struct PreviousCall {
    steps: f64,
    progress: f64,
    position_m: DVec2,
    steering_deg: f64,
}

impl RewardState {
    /// The number of calls so far.
    pub fn calls(&self) -> u64 {
        self.calls
    }
}

/// A design and its state: one DeepRacer worker process running the exported file.
#[derive(Clone, Debug)]
pub struct RewardEngine {
    design: Design,
    /// The racing line the line terms measure against (the exported file's constants).
    line: Option<Arc<LineTable>>,
    state: RewardState,
}

impl RewardEngine {
    /// The engine of a design without a racing line: its line terms are 0.
    pub fn new(design: Design) -> Self {
        Self {
            design,
            line: None,
            state: RewardState::default(),
        }
    }

    /// The engine measuring its line terms against `line` (the track's, from
    /// [`LineTable::for_track`]).
    pub fn with_line(design: Design, line: Option<Arc<LineTable>>) -> Self {
        Self {
            line,
            ..Self::new(design)
        }
    }

    pub fn design(&self) -> &Design {
        &self.design
    }

    pub fn state(&self) -> &RewardState {
        &self.state
    }

    /// One call of `reward_function(params)`.
    pub fn reward(&mut self, params: &Params) -> Breakdown {
        evaluate(&self.design, self.line.as_deref(), &mut self.state, params)
    }
}

/// What this call measures against the previous one (nothing on a new episode), with the
/// call counter and the window of step lengths brought up to date.
struct Measured {
    /// t: reward calls of this process before this one.
    call: u64,
    new_episode: bool,
    delta_distance_m: f64,
    delta_progress_pct: f64,
    delta_steering_deg: f64,
}

/// The new-episode rule (the first call, `steps ≤ 2`, `steps` not grown, or progress jumping
/// by more than [`PROGRESS_JUMP_PCT`]) and the deltas against the previous call; keeps the
/// last `window` step lengths for the adaptive ε.
fn measure(state: &mut RewardState, params: &Params, window: u32) -> Measured {
    let call = state.calls;
    state.calls += 1;
    let progress_pct = params.progress.value();
    let position_m = DVec2::new(params.x, params.y);
    let previous = state.previous.filter(|p| {
        params.steps > 2.0
            && params.steps > p.steps
            && (progress_pct - p.progress).abs() <= PROGRESS_JUMP_PCT
    });
    let new_episode = previous.is_none();
    state.previous = Some(PreviousCall {
        steps: params.steps,
        progress: progress_pct,
        position_m,
        steering_deg: params.steering_angle,
    });

    let (delta_distance_m, delta_progress_pct, delta_steering_deg) = match previous {
        Some(p) => {
            let d = position_m - p.position_m;
            (
                finite_or_zero((d.x * d.x + d.y * d.y).sqrt()),
                finite_or_zero(progress_pct - p.progress),
                finite_or_zero((params.steering_angle - p.steering_deg).abs()),
            )
        }
        None => (0.0, 0.0, 0.0),
    };
    let window = window.max(1) as usize;
    if !new_episode {
        state.recent_distances_m.push_back(delta_distance_m);
    }
    while state.recent_distances_m.len() > window {
        state.recent_distances_m.pop_front();
    }
    Measured {
        call,
        new_episode,
        delta_distance_m,
        delta_progress_pct,
        delta_steering_deg,
    }
}

/// ε of the progress term in its mode.
fn epsilon_m(
    epsilon: &EpsilonSettings,
    state: &mut RewardState,
    call: u64,
    curvature_per_m: f64,
) -> f64 {
    match epsilon.mode {
        EpsilonMode::Zero => 0.0,
        EpsilonMode::Fixed => epsilon.fixed_m,
        // Oldest first, as the Python list keeps them (the sum's order matters to the last bit).
        EpsilonMode::Adaptive => {
            adaptive_epsilon(epsilon.alpha, state.recent_distances_m.make_contiguous())
        }
        EpsilonMode::Decaying => decaying_epsilon(epsilon.epsilon0_m, epsilon.beta, call as f64),
        EpsilonMode::Curvature => {
            curvature_epsilon(epsilon.epsilon0_m, epsilon.gain_m, curvature_per_m)
        }
    }
}

/// γ of `w_curve`, fixed or adaptive.
fn gamma(
    steering: &SteeringTerm,
    state: &mut RewardState,
    params: &Params,
    curvature_window: u32,
) -> f64 {
    match steering.gamma.mode {
        GammaMode::Fixed => steering.gamma.value,
        GammaMode::AdaptiveTrack => finite_or_zero(
            steering.gamma.alpha
                * state
                    .curvatures
                    .mean(&params.waypoints, curvature_window as usize),
        ),
        GammaMode::AdaptiveWindow => finite_or_zero(
            steering.gamma.alpha
                * state.curvatures.mean_around(
                    &params.waypoints,
                    params.closest_waypoints[1],
                    steering.gamma.half_window as usize,
                    curvature_window as usize,
                ),
        ),
    }
}

/// How much of the curve factors applies (0 on a straight, 1 in a curve, or w_curve).
fn curve_share(segments: &SegmentWeights, curvature_per_m: f64, w_curve: f64) -> f64 {
    match segments.mode {
        SegmentMode::Off => 0.0,
        SegmentMode::Threshold => {
            if curvature_per_m >= segments.threshold_per_m {
                1.0
            } else {
                0.0
            }
        }
        SegmentMode::Blend => w_curve,
    }
}

/// The heading error against the track's direction (degrees) and the heading term's value.
fn heading(heading: &HeadingTerm, params: &Params) -> (f64, f64) {
    let heading_error_deg = samples::track_direction_deg(params).map_or(0.0, |direction| {
        finite_or_zero(samples::angle_difference_deg(direction, params.heading))
    });
    let value = heading_value(
        heading.shape,
        heading.threshold_deg,
        heading.outside_value,
        heading_error_deg,
    );
    (heading_error_deg, value)
}

/// How well `speed_mps` matches `target_mps` in `shape` (the velocity term's formula, which
/// the line speed term shares): `e^(−α|target − v|)` or `max(0, 1 − α(target − v)²)`.
fn speed_match(shape: VelocityShape, alpha: f64, target_mps: f64, speed_mps: f64) -> f64 {
    match shape {
        VelocityShape::Exponential => velocity_exponential(alpha, target_mps, speed_mps),
        VelocityShape::Quadratic => velocity_quadratic(alpha, target_mps, speed_mps),
    }
}

/// A heading term's value for an error of `error_deg`: `max(0, cos error)`, or 1 within the
/// threshold and `outside_value` beyond.
fn heading_value(
    shape: HeadingShape,
    threshold_deg: f64,
    outside_value: f64,
    error_deg: f64,
) -> f64 {
    match shape {
        HeadingShape::Cosine => math::cos(error_deg.to_radians()).max(0.0),
        HeadingShape::Threshold => {
            if error_deg <= threshold_deg {
                1.0
            } else {
                outside_value
            }
        }
    }
}

/// The racing-line terms' values (distance, speed, heading, pace) and what they measured; all
/// 0 without a line.
fn line_terms(
    design: &Design,
    line: Option<&LineTable>,
    params: &Params,
) -> ([f64; 4], LineMeasures) {
    let Some(line) = line else {
        return ([0.0; 4], LineMeasures::default());
    };
    // As the export reads them: a coordinate that is not finite counts as 0.
    let position_m = DVec2::new(finite_or_zero(params.x), finite_or_zero(params.y));
    let at = line.project(position_m.x, position_m.y);
    let distance = &design.line_distance;
    let w = distance.width_m.max(f64::MIN_POSITIVE);
    let d = at.distance_m;
    let distance_value = match distance.shape {
        LineDistanceShape::Gaussian => math::exp(-(d * d) / (2.0 * w * w)),
        LineDistanceShape::Linear => (1.0 - d / w).max(0.0),
        LineDistanceShape::Band => {
            if d <= w {
                1.0
            } else {
                distance.outside_value
            }
        }
    };
    let speed = &design.line_speed;
    let speed_value = speed_match(speed.shape, speed.alpha, at.speed_mps, params.speed);
    let (heading_error_deg, heading_value) =
        line_heading(&design.line_heading, line, &at, position_m, params.heading);
    let (projected_steps, pace_value) = pace(&design.pace, line, params);
    (
        [distance_value, speed_value, heading_value, pace_value],
        LineMeasures {
            distance_m: finite_or_zero(d),
            speed_mps: finite_or_zero(at.speed_mps),
            heading_error_deg,
            projected_steps,
        },
    )
}

/// The heading error against the direction to the line `lookahead_m` ahead, and its value.
fn line_heading(
    term: &LineHeadingTerm,
    line: &LineTable,
    at: &LineProjection,
    position_m: DVec2,
    heading_deg: f64,
) -> (f64, f64) {
    let to_target = line.point_ahead(at, term.lookahead_m) - position_m;
    let error_deg = if to_target == DVec2::ZERO {
        0.0
    } else {
        let bearing_deg = math::atan2(to_target.y, to_target.x).to_degrees();
        finite_or_zero(samples::angle_difference_deg(bearing_deg, heading_deg))
    };
    let value = heading_value(
        term.shape,
        term.threshold_deg,
        term.outside_value,
        error_deg,
    );
    (error_deg, value)
}

/// The projected lap in steps and the pace term's value ([`PaceTerm`]).
fn pace(term: &PaceTerm, line: &LineTable, params: &Params) -> (f64, f64) {
    let progress = params.progress.value();
    if !(progress >= term.min_progress_pct && progress > 0.0) {
        return (0.0, 0.0);
    }
    let projected = finite_or_zero(params.steps * 100.0 / progress);
    let lap_steps = line.lap_from_rest_secs() * STEPS_PER_SEC;
    let (fast, slow) = (term.fast_share * lap_steps, term.slow_share * lap_steps);
    let mut value = if slow > fast {
        ((slow - projected) / (slow - fast)).clamp(0.0, 1.0)
    } else if projected <= fast {
        1.0
    } else {
        0.0
    };
    if progress >= 100.0 {
        value *= 1.0 + term.finish_bonus_per_step * lap_steps;
    }
    (projected, finite_or_zero(value))
}

/// The total after the zig-zag and off-track rules, NaN/∞ as 0, clamped to
/// ±[`REWARD_LIMIT`]; and whether each rule applied.
fn rules(design: &Design, params: &Params, weighted_sum: f64) -> (f64, bool, bool) {
    let mut total = weighted_sum;
    let zigzag = &design.zigzag;
    let zigzag_applied = zigzag.enabled && params.steering_angle.abs() > zigzag.threshold_deg;
    if zigzag_applied {
        total -= (1.0 - zigzag.factor) * total.abs();
    }
    let offtrack = &design.offtrack;
    let offtrack_applied = offtrack.enabled
        && match offtrack.condition {
            OffTrackCondition::Offtrack => params.is_offtrack,
            OffTrackCondition::AnyWheelOff => !params.all_wheels_on_track,
        };
    if offtrack_applied {
        total = offtrack.reward;
    }
    let total = finite_or_zero(total).clamp(-REWARD_LIMIT, REWARD_LIMIT);
    (total, zigzag_applied, offtrack_applied)
}

/// One reward call: the design on `params` (its line terms against `line`), reading and
/// updating `state`.
pub fn evaluate(
    design: &Design,
    line: Option<&LineTable>,
    state: &mut RewardState,
    params: &Params,
) -> Breakdown {
    let Measured {
        call,
        new_episode,
        delta_distance_m,
        delta_progress_pct,
        delta_steering_deg,
    } = measure(state, params, design.progress.epsilon.window);

    let curvature_window = design.curvature.window.max(1);
    let next = params.closest_waypoints[1];
    let curvature_per_m = state
        .curvatures
        .at(&params.waypoints, next, curvature_window as usize);

    // Progress.
    let delta_progress = match design.progress.units {
        ProgressUnits::Percent => delta_progress_pct,
        ProgressUnits::Metres => finite_or_zero(delta_progress_pct / 100.0 * params.track_length),
    };
    let epsilon_m = epsilon_m(&design.progress.epsilon, state, call, curvature_per_m);
    let progress_value = if new_episode {
        0.0
    } else {
        progress_per_distance(
            delta_progress,
            delta_distance_m,
            epsilon_m,
            ZeroDistanceRule::Zero,
        )
    };

    // Velocity.
    let velocity = &design.velocity;
    let velocity_value = speed_match(
        velocity.shape,
        velocity.alpha,
        velocity.target_mps,
        params.speed,
    );

    // Steering.
    let steering = &design.steering;
    let gamma = gamma(steering, state, params, curvature_window);
    let w_curve = curve_weight(steering.curve_weighting, gamma, curvature_per_m);
    let speed_scale = match steering.speed_scale {
        SpeedScale::One => 1.0,
        SpeedScale::Proportional => {
            finite_or_zero(params.speed / steering.reference_speed_mps.max(f64::MIN_POSITIVE))
        }
    };
    let object_measures = objects::measure(&design.object_clearance, params);
    // The paper's path-aware adjustment: an object near relaxes the penalty as a curve does.
    let w_steer = if steering.relax_near_objects {
        w_curve.max(object_measures.near)
    } else {
        w_curve
    };
    let steering_value =
        steering_penalty(steering.k_per_deg, delta_steering_deg, w_steer, speed_scale);

    // Segment factors.
    let segments = &design.segments;
    let curve_share = curve_share(segments, curvature_per_m, w_curve);
    let factor = |straight: f64, curve: f64| match segments.mode {
        SegmentMode::Off => 1.0,
        _ => (1.0 - curve_share) * straight + curve_share * curve,
    };

    // Heading.
    let (heading_error_deg, heading_value) = heading(&design.heading, params);
    let ([line_distance, line_speed, line_heading, pace], line_measures) =
        line_terms(design, line, params);

    let mut terms = [TermValue::default(); Term::COUNT];
    let mut set = |term: Term, weight: f64, value: f64| {
        let enabled = design.enabled(term);
        let value = finite_or_zero(value);
        terms[term.index()] = TermValue {
            enabled,
            value,
            weight,
            contribution: if enabled {
                finite_or_zero(weight * value)
            } else {
                0.0
            },
        };
    };
    set(
        Term::Progress,
        design.progress.weight * factor(segments.straight.progress, segments.curve.progress),
        progress_value,
    );
    set(
        Term::Velocity,
        velocity.weight * factor(segments.straight.velocity, segments.curve.velocity),
        velocity_value,
    );
    set(
        Term::Steering,
        steering.weight * factor(segments.straight.steering, segments.curve.steering),
        steering_value,
    );
    set(
        Term::Centerline,
        design.centerline.weight,
        samples::centre_line(params),
    );
    set(
        Term::Borders,
        design.borders.weight,
        samples::borders(params, design.borders.margin_m),
    );
    set(Term::Heading, design.heading.weight, heading_value);
    set(Term::StepCost, 1.0, -design.step_cost.cost);
    set(
        Term::LineDistance,
        design.line_distance.weight,
        line_distance,
    );
    set(Term::LineSpeed, design.line_speed.weight, line_speed);
    set(Term::LineHeading, design.line_heading.weight, line_heading);
    set(Term::Pace, design.pace.weight, pace);
    set(
        Term::ObjectClearance,
        design.object_clearance.weight,
        -object_measures.risk,
    );
    set(
        Term::SampleAvoid,
        design.sample_avoid.weight,
        samples::aws_avoid(params),
    );

    let mut weighted_sum = finite_or_zero(design.base_reward);
    for term in &terms {
        weighted_sum += term.contribution;
    }
    let weighted_sum = finite_or_zero(weighted_sum);
    let (total, zigzag_applied, offtrack_applied) = rules(design, params, weighted_sum);

    Breakdown {
        total,
        weighted_sum,
        terms,
        call,
        new_episode,
        delta_distance_m,
        delta_progress,
        delta_steering_deg,
        curvature_per_m,
        epsilon_m,
        gamma,
        curve_weight: w_curve,
        curve_share,
        heading_error_deg,
        line: line_measures,
        objects: object_measures,
        zigzag_applied,
        offtrack_applied,
    }
}
