//! The reward design: every parameter of the engine as one serde document, version 2.
//!
//! The same JSON is used by the CLI (`--design FILE`), the app's save/load and its shareable
//! link. Rules:
//! - `"version"` is required: 2, or 1 (the format before the racing-line terms: it reads the
//!   same, the new sections off, and is written back as 2); `"format": "reward-studio-design"`
//!   is optional but must be that string when present.
//! - The racing-line terms (`line_distance`, `line_speed`, `line_heading`, `pace`) measure
//!   against the racing line of the track being driven, found as `line` says; the design names
//!   no track, the engine is given the line ([`crate::reward::line`]).
//! - A missing field takes its default ([`Design::default`]): **every component is off** unless
//!   it says `"enabled": true`; the parameters default to the `paper` preset's values.
//! - An unknown field is an error naming it; a value outside its range is an error naming the
//!   field and the range (all such fields at once). The ranges are [`KNOBS`], which the app's
//!   sliders use too.
//!
//! ```
//! use reward_studio::reward::design::Design;
//! let design = Design::from_json("mine.json", r#"{"version": 1,
//!     "velocity": {"enabled": true, "alpha": 2.0}}"#).unwrap();
//! assert!(design.velocity.enabled && !design.progress.enabled);
//! assert_eq!(design.velocity.target_mps, 1.0);
//!
//! let err = Design::from_json("mine.json", r#"{"version": 1, "velocity": {"alpha": -1}}"#)
//!     .unwrap_err();
//! assert_eq!(err.to_string(), "mine.json: velocity.alpha = -1 is outside its range [0, 100]");
//! ```

use serde::{Deserialize, Serialize};

use crate::raceline::LineMethod;
use crate::reward::term::Term;

pub mod knobs;
pub mod sweep;
mod validate;

pub use knobs::{KNOBS, Knob};
pub use validate::{DesignError, DesignProblem, MAX_NAME_CHARS, MAX_NOTES_CHARS, RangeViolation};

pub const DESIGN_FORMAT: &str = "reward-studio-design";
/// The version written; [`DESIGN_VERSIONS`] are read.
pub const DESIGN_VERSION: u32 = 2;
/// Every version this build reads.
pub const DESIGN_VERSIONS: [u32; 2] = [1, 2];

/// A complete reward design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Design {
    pub format: String,
    pub version: u32,
    /// Shown in the app and written into the exported file's header (escaped).
    pub name: String,
    pub notes: String,
    /// What every call starts from, before the terms are added (the AWS object-avoidance
    /// sample's 0.001).
    pub base_reward: f64,
    pub curvature: CurvatureSettings,
    pub progress: ProgressTerm,
    pub velocity: VelocityTerm,
    pub steering: SteeringTerm,
    pub segments: SegmentWeights,
    pub centerline: CentreLineTerm,
    pub borders: BordersTerm,
    pub heading: HeadingTerm,
    pub step_cost: StepCostTerm,
    pub line: LineSection,
    pub line_distance: LineDistanceTerm,
    pub line_speed: LineSpeedTerm,
    pub line_heading: LineHeadingTerm,
    pub pace: PaceTerm,
    pub object_clearance: ObjectClearanceTerm,
    pub sample_avoid: SampleAvoidTerm,
    pub zigzag: ZigZagRule,
    pub offtrack: OffTrackRule,
}

impl Default for Design {
    fn default() -> Self {
        Self {
            format: DESIGN_FORMAT.to_owned(),
            version: DESIGN_VERSION,
            name: String::new(),
            notes: String::new(),
            base_reward: 0.0,
            curvature: CurvatureSettings::default(),
            progress: ProgressTerm::default(),
            velocity: VelocityTerm::default(),
            steering: SteeringTerm::default(),
            segments: SegmentWeights::default(),
            centerline: CentreLineTerm::default(),
            borders: BordersTerm::default(),
            heading: HeadingTerm::default(),
            step_cost: StepCostTerm::default(),
            line: LineSection::default(),
            line_distance: LineDistanceTerm::default(),
            line_speed: LineSpeedTerm::default(),
            line_heading: LineHeadingTerm::default(),
            pace: PaceTerm::default(),
            object_clearance: ObjectClearanceTerm::default(),
            sample_avoid: SampleAvoidTerm::default(),
            zigzag: ZigZagRule::default(),
            offtrack: OffTrackRule::default(),
        }
    }
}

/// κ, the curvature of the centre line at the car: the windowed Menger curvature at waypoint
/// `closest_waypoints[1]` through the waypoints `window` indices before and after it
/// ([`crate::reward::curvature`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CurvatureSettings {
    pub window: u32,
}

impl Default for CurvatureSettings {
    fn default() -> Self {
        Self { window: 2 }
    }
}

/// `R_progress = ΔProgress / (ΔL + ε)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProgressTerm {
    pub enabled: bool,
    pub weight: f64,
    pub units: ProgressUnits,
    pub epsilon: EpsilonSettings,
}

impl Default for ProgressTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            units: ProgressUnits::Metres,
            epsilon: EpsilonSettings::default(),
        }
    }
}

/// What ΔProgress is measured in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProgressUnits {
    /// Percentage points of `progress`, as the paper writes it (about 100/L per metre).
    Percent,
    /// Metres along the centre line: ΔProgress/100 · track_length. A car on the centre line
    /// scores about 1 with ε = 0; a corner-cutting line scores more.
    Metres,
}

/// The regulariser ε (metres, added to ΔL).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpsilonSettings {
    pub mode: EpsilonMode,
    /// `fixed`: ε.
    pub fixed_m: f64,
    /// `adaptive`: ε = alpha · mean(ΔL) over the last `window` measured steps.
    pub alpha: f64,
    pub window: u32,
    /// `decaying`: ε = epsilon0_m · e^(−beta·t); `curvature`: ε = epsilon0_m · (1 + gain_m·κ).
    pub epsilon0_m: f64,
    pub beta: f64,
    pub gain_m: f64,
}

impl Default for EpsilonSettings {
    fn default() -> Self {
        Self {
            mode: EpsilonMode::Fixed,
            fixed_m: 0.01,
            alpha: 0.5,
            window: 10,
            epsilon0_m: 0.05,
            beta: 1e-4,
            gain_m: 1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpsilonMode {
    /// ε = 0, the unregularised ratio; ΔL = 0 gives R = 0.
    Zero,
    Fixed,
    Adaptive,
    /// t counts every reward call since the process started (it survives episodes).
    Decaying,
    Curvature,
}

/// `R_velocity = e^(−α |v_target − v|)` or `max(0, 1 − α (v_target − v)²)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VelocityTerm {
    pub enabled: bool,
    pub weight: f64,
    pub shape: VelocityShape,
    pub alpha: f64,
    pub target_mps: f64,
}

impl Default for VelocityTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            shape: VelocityShape::Exponential,
            alpha: 3.0,
            target_mps: 1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityShape {
    Exponential,
    Quadratic,
}

/// `R_steer = −k · |Δθ_steer| · (1 − w_curve) · v_scale`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SteeringTerm {
    pub enabled: bool,
    pub weight: f64,
    /// k, per degree of steering change.
    pub k_per_deg: f64,
    pub curve_weighting: CurveWeightingMode,
    pub gamma: GammaSettings,
    pub speed_scale: SpeedScale,
    /// `proportional`: v_scale = speed / reference_speed_mps.
    pub reference_speed_mps: f64,
    /// The paper's path-aware adjustment: near an object the penalty relaxes as in a curve,
    /// w_curve ← max(w_curve, near), `near` as [`ObjectClearanceTerm`] measures it (1 alongside
    /// an object, falling to 0 at `ahead_m`), whatever the lane.
    pub relax_near_objects: bool,
}

impl Default for SteeringTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            k_per_deg: 0.01,
            curve_weighting: CurveWeightingMode::Linear,
            gamma: GammaSettings::default(),
            speed_scale: SpeedScale::One,
            reference_speed_mps: 1.0,
            relax_near_objects: false,
        }
    }
}

pub use crate::reward::formulas::CurveWeighting as CurveWeightingMode;

/// γ of `w_curve`: fixed, or adaptive `γ = alpha · mean(κ)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GammaSettings {
    pub mode: GammaMode,
    /// `fixed`: γ (metres for `linear`, 1/m for `ratio`).
    pub value: f64,
    /// `adaptive_track` / `adaptive_window`: the factor α_γ.
    pub alpha: f64,
    /// `adaptive_window`: the mean runs over waypoints `next − half_window … next + half_window`.
    pub half_window: u32,
}

impl Default for GammaSettings {
    fn default() -> Self {
        Self {
            mode: GammaMode::Fixed,
            value: 1.0,
            alpha: 2.0,
            half_window: 5,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GammaMode {
    Fixed,
    /// mean(κ) over every waypoint of the track.
    AdaptiveTrack,
    /// mean(κ) over a window of waypoints around the car.
    AdaptiveWindow,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedScale {
    /// v_scale = 1 (the paper's choice for a 1 m/s car).
    One,
    /// v_scale = speed / reference_speed_mps.
    Proportional,
}

/// The paper's "Implementation" paragraph: the three paper weights may differ on straights and
/// in curves. Each factor multiplies the component's own weight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentWeights {
    pub mode: SegmentMode,
    /// `threshold`: κ ≥ this is a curve.
    pub threshold_per_m: f64,
    pub straight: SegmentFactors,
    pub curve: SegmentFactors,
}

impl Default for SegmentWeights {
    fn default() -> Self {
        Self {
            mode: SegmentMode::Off,
            threshold_per_m: 0.5,
            straight: SegmentFactors {
                progress: 1.0,
                steering: 1.0,
                velocity: 1.5,
            },
            curve: SegmentFactors {
                progress: 1.0,
                steering: 1.5,
                velocity: 1.0,
            },
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentMode {
    /// Factors 1.
    Off,
    /// `curve` factors where κ ≥ threshold, else `straight`.
    Threshold,
    /// (1 − w)·straight + w·curve with w = w_curve of the steering term (0 for `none`).
    Blend,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentFactors {
    pub progress: f64,
    pub steering: f64,
    pub velocity: f64,
}

impl Default for SegmentFactors {
    fn default() -> Self {
        Self {
            progress: 1.0,
            steering: 1.0,
            velocity: 1.0,
        }
    }
}

/// AWS sample 1: markers at 0.1, 0.25, 0.5 of track_width give 1, 0.5, 0.1; beyond, 1e-3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CentreLineTerm {
    pub enabled: bool,
    pub weight: f64,
}

impl Default for CentreLineTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
        }
    }
}

/// AWS sample 2: 1 with all wheels on track and 0.5·track_width − distance_from_center ≥
/// margin, else 1e-3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BordersTerm {
    pub enabled: bool,
    pub weight: f64,
    pub margin_m: f64,
}

impl Default for BordersTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            margin_m: 0.05,
        }
    }
}

/// Heading alignment with the centre line's direction at the car (waypoints prev → next).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadingTerm {
    pub enabled: bool,
    pub weight: f64,
    pub shape: HeadingShape,
    /// `threshold`: errors above this score `outside_value`.
    pub threshold_deg: f64,
    pub outside_value: f64,
}

impl Default for HeadingTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            shape: HeadingShape::Threshold,
            threshold_deg: 10.0,
            outside_value: 0.5,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingShape {
    /// max(0, cos(error)).
    Cosine,
    /// 1 within threshold_deg (the AWS "direction" example), else outside_value.
    Threshold,
}

/// A constant cost per call: −cost. It makes time matter (a slow car pays more).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepCostTerm {
    pub enabled: bool,
    pub cost: f64,
}

impl Default for StepCostTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            cost: 0.01,
        }
    }
}

/// The racing line the line terms measure against: found for the track being driven, with the
/// car's limits under the action space's speed range ([`crate::raceline`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineSection {
    /// Kept from both borders, metres (0.1155 m keeps all four wheels on at any heading).
    pub margin_m: f64,
    pub method: LineMethod,
    /// The line's speeds corner at this share of the car's grip (0.5: what the racing-line
    /// driver holds; 1: the estimate for a driver that holds the line exactly).
    pub grip_share: f64,
}

impl Default for LineSection {
    fn default() -> Self {
        Self {
            margin_m: crate::raceline::default_margin_m(),
            method: LineMethod::default(),
            grip_share: crate::raceline::DEFAULT_GRIP_SHARE,
        }
    }
}

/// The distance d from the car (x, y) to the racing line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineDistanceTerm {
    pub enabled: bool,
    pub weight: f64,
    pub shape: LineDistanceShape,
    /// σ of `gaussian`, the zero of `linear`, the half-width of `band`, metres.
    pub width_m: f64,
    /// `band`: the value beyond the band.
    pub outside_value: f64,
}

impl Default for LineDistanceTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            shape: LineDistanceShape::Gaussian,
            width_m: 0.15,
            outside_value: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineDistanceShape {
    /// e^(−d²/(2w²)).
    Gaussian,
    /// max(0, 1 − d/w).
    Linear,
    /// 1 within w, else the outside value.
    Band,
}

/// The speed against the line's speed command where the car is on it:
/// `e^(−α|v_line − v|)` or `max(0, 1 − α(v_line − v)²)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineSpeedTerm {
    pub enabled: bool,
    pub weight: f64,
    pub shape: VelocityShape,
    pub alpha: f64,
}

impl Default for LineSpeedTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            shape: VelocityShape::Exponential,
            alpha: 2.0,
        }
    }
}

/// The heading against the direction from the car to the line `lookahead_m` ahead of where
/// the car is on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineHeadingTerm {
    pub enabled: bool,
    pub weight: f64,
    pub shape: HeadingShape,
    pub lookahead_m: f64,
    /// `threshold`: errors above this score `outside_value`.
    pub threshold_deg: f64,
    pub outside_value: f64,
}

impl Default for LineHeadingTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            shape: HeadingShape::Cosine,
            lookahead_m: 0.6,
            threshold_deg: 20.0,
            outside_value: 0.0,
        }
    }
}

/// The lap's pace so far, against the racing line's lap: the projected lap
/// `N = steps · 100 / progress` steps, scored `clamp((N_slow − N)/(N_slow − N_fast), 0, 1)`
/// with `N_fast = fast_share · T_line · 15` and `N_slow = slow_share · T_line · 15` (T_line:
/// the line's lap from rest); × (1 + b·N_line) on the call that completes the lap (b =
/// `finish_bonus_per_step`, N_line = T_line · 15: the bonus grows with the track, as the pay
/// of the per-step terms does); 0 until `progress ≥ min_progress_pct`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PaceTerm {
    pub enabled: bool,
    pub weight: f64,
    pub fast_share: f64,
    pub slow_share: f64,
    pub min_progress_pct: f64,
    pub finish_bonus_per_step: f64,
}

impl Default for PaceTerm {
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            fast_share: 1.0,
            slow_share: 3.0,
            min_progress_pct: 5.0,
            finish_bonus_per_step: 20.0,
        }
    }
}

/// Room round the boxes and bot cars: `−max_i near(g_i)·overlap(l_i)` over the objects
/// `closest_objects` names (the one behind the car and the one ahead), where, as OBJECTS.md §6
/// defines the keys,
/// - g = ((objects_distance[i] − projection_distance) mod track_length), less track_length
///   past half of it: the object's gap ahead of the car along the centre line (m, < 0 behind);
/// - near(g) = 1 for −behind_m ≤ g ≤ 0 (alongside), 1 − g/ahead_m for 0 < g < ahead_m, else 0;
/// - l = |c − o|, c and o the car's and the object's offsets from the centre line
///   (`distance_from_center`, `objects_distance_from_center`, + on the left);
/// - overlap(l) = max(0, 1 − l/clear_m).
///
/// A penalty, as the paper's steering term is: 0 on an empty track and wherever no object is
/// near in the car's path, falling toward −1 as the car closes on an object in line with it,
/// so passing on the free side pays (and a slow car is not paid for the time it takes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectClearanceTerm {
    pub enabled: bool,
    pub weight: f64,
    /// How far ahead along the centre line an object starts to count (m).
    pub ahead_m: f64,
    /// How far behind the car's front point an object still counts as alongside (m).
    pub behind_m: f64,
    /// The lateral distance at which an object stops counting (m).
    pub clear_m: f64,
}

impl Default for ObjectClearanceTerm {
    /// An object counts from 1.5 m ahead until 0.5 m behind the front point (the car's body and
    /// half a box), and up to 0.4 m to the side: a box's rectangle is 0.4 m across and the car
    /// 0.196 m (OBJECTS.md §3).
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 1.0,
            ahead_m: 1.5,
            behind_m: 0.5,
            clear_m: 0.4,
        }
    }
}

/// The avoid term of the AWS sample object-avoidance reward (OBJECTS.md §10), as written
/// ([`crate::reward::samples::aws_avoid`]): it reads `objects_distance[next]` as the distance
/// to the next object, which it is not (it is the object's place along the track), so it
/// fires only for a box within 0.8 m past the start line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SampleAvoidTerm {
    pub enabled: bool,
    pub weight: f64,
}

impl Default for SampleAvoidTerm {
    /// The sample's weight, 4.
    fn default() -> Self {
        Self {
            enabled: false,
            weight: 4.0,
        }
    }
}

/// AWS sample 3: above threshold_deg of |steering_angle| the total is lowered by (1 − factor)
/// of its magnitude, `R ← R − (1 − factor)·|R|` (×factor for a positive R).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZigZagRule {
    pub enabled: bool,
    pub threshold_deg: f64,
    pub factor: f64,
}

impl Default for ZigZagRule {
    fn default() -> Self {
        Self {
            enabled: false,
            threshold_deg: 15.0,
            factor: 0.8,
        }
    }
}

/// Off track, the total is replaced by `reward`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OffTrackRule {
    pub enabled: bool,
    pub condition: OffTrackCondition,
    pub reward: f64,
}

impl Default for OffTrackRule {
    fn default() -> Self {
        Self {
            enabled: false,
            condition: OffTrackCondition::Offtrack,
            reward: 1e-3,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OffTrackCondition {
    /// `is_offtrack` (all four wheels off: the episode ends).
    Offtrack,
    /// `not all_wheels_on_track` (any wheel off).
    AnyWheelOff,
}

impl Design {
    /// Whether `term` is on.
    pub fn enabled(&self, term: Term) -> bool {
        match term {
            Term::Progress => self.progress.enabled,
            Term::Velocity => self.velocity.enabled,
            Term::Steering => self.steering.enabled,
            Term::Centerline => self.centerline.enabled,
            Term::Borders => self.borders.enabled,
            Term::Heading => self.heading.enabled,
            Term::StepCost => self.step_cost.enabled,
            Term::LineDistance => self.line_distance.enabled,
            Term::LineSpeed => self.line_speed.enabled,
            Term::LineHeading => self.line_heading.enabled,
            Term::Pace => self.pace.enabled,
            Term::ObjectClearance => self.object_clearance.enabled,
            Term::SampleAvoid => self.sample_avoid.enabled,
        }
    }

    /// Whether a term that measures against the racing line is on: the engine needs the
    /// track's line ([`crate::reward::line::LineTable`]).
    pub fn uses_line(&self) -> bool {
        Term::ALL.iter().any(|&t| t.uses_line() && self.enabled(t))
    }

    /// The on/off switch of `term`.
    pub fn enabled_mut(&mut self, term: Term) -> &mut bool {
        match term {
            Term::Progress => &mut self.progress.enabled,
            Term::Velocity => &mut self.velocity.enabled,
            Term::Steering => &mut self.steering.enabled,
            Term::Centerline => &mut self.centerline.enabled,
            Term::Borders => &mut self.borders.enabled,
            Term::Heading => &mut self.heading.enabled,
            Term::StepCost => &mut self.step_cost.enabled,
            Term::LineDistance => &mut self.line_distance.enabled,
            Term::LineSpeed => &mut self.line_speed.enabled,
            Term::LineHeading => &mut self.line_heading.enabled,
            Term::Pace => &mut self.pace.enabled,
            Term::ObjectClearance => &mut self.object_clearance.enabled,
            Term::SampleAvoid => &mut self.sample_avoid.enabled,
        }
    }

    /// Pretty JSON, every field written.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a design always serialises")
    }

    /// A random valid design (every knob anywhere in its range, sometimes at an end, the line's
    /// margin in the half of its range every built-in track fits; every mode and switch
    /// random), deterministic for `seed`: for fuzzing the engine and the export.
    pub fn random(seed: u64) -> Self {
        let mut rng = crate::util::rng::SplitMix64::new(seed);
        let mut d = Design {
            name: format!("random design {seed}"),
            ..Design::default()
        };
        for knob in KNOBS {
            let f = match rng.next_u64() % 8 {
                0 => 0.0,
                1 => 1.0,
                _ => rng.next_f64(),
            };
            (knob.set)(&mut d, knob.min + f * (knob.max - knob.min));
        }
        // A margin of at most 0.25 m: wider ones leave no line on the narrow tracks.
        d.line.margin_m *= 0.5;
        let mut coin = || rng.next_u64().is_multiple_of(2);
        for term in Term::ALL {
            *d.enabled_mut(term) = coin();
        }
        d.zigzag.enabled = coin();
        d.offtrack.enabled = coin();
        d.steering.relax_near_objects = coin();
        let mut pick = |n: u64| (rng.next_u64() % n) as usize;
        d.progress.units = [ProgressUnits::Percent, ProgressUnits::Metres][pick(2)];
        d.progress.epsilon.mode = [
            EpsilonMode::Zero,
            EpsilonMode::Fixed,
            EpsilonMode::Adaptive,
            EpsilonMode::Decaying,
            EpsilonMode::Curvature,
        ][pick(5)];
        d.velocity.shape = [VelocityShape::Exponential, VelocityShape::Quadratic][pick(2)];
        d.steering.curve_weighting = [
            CurveWeightingMode::None,
            CurveWeightingMode::Linear,
            CurveWeightingMode::Ratio,
        ][pick(3)];
        d.steering.gamma.mode = [
            GammaMode::Fixed,
            GammaMode::AdaptiveTrack,
            GammaMode::AdaptiveWindow,
        ][pick(3)];
        d.steering.speed_scale = [SpeedScale::One, SpeedScale::Proportional][pick(2)];
        d.segments.mode = [SegmentMode::Off, SegmentMode::Threshold, SegmentMode::Blend][pick(3)];
        d.heading.shape = [HeadingShape::Cosine, HeadingShape::Threshold][pick(2)];
        d.line.method = [
            LineMethod::MinTime,
            LineMethod::MinCurvature,
            LineMethod::K1999,
        ][pick(3)];
        d.line_distance.shape = [
            LineDistanceShape::Gaussian,
            LineDistanceShape::Linear,
            LineDistanceShape::Band,
        ][pick(3)];
        d.line_speed.shape = [VelocityShape::Exponential, VelocityShape::Quadratic][pick(2)];
        d.line_heading.shape = [HeadingShape::Cosine, HeadingShape::Threshold][pick(2)];
        d.offtrack.condition =
            [OffTrackCondition::Offtrack, OffTrackCondition::AnyWheelOff][pick(2)];
        d
    }

    /// The design with every value clamped into its range (for a slider's typed entry).
    pub fn clamped(mut self) -> Self {
        for knob in KNOBS {
            let value = (knob.get)(&self);
            (knob.set)(&mut self, value.clamp(knob.min, knob.max));
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_and_validates() {
        let design = Design::default();
        assert_eq!(design.validate(), Ok(()));
        let back = Design::from_json("t", &design.to_json()).unwrap();
        assert_eq!(back, design);
    }

    #[test]
    fn knob_paths_are_the_json_paths() {
        // Every knob path resolves in the serialised JSON to the knob's value.
        let design = Design::default();
        let json: serde_json::Value = serde_json::to_value(&design).unwrap();
        for knob in KNOBS {
            let mut node = &json;
            for part in knob.path.split('.') {
                node = node
                    .get(part)
                    .unwrap_or_else(|| panic!("{} not in the JSON", knob.path));
            }
            assert_eq!(node.as_f64(), Some((knob.get)(&design)), "{}", knob.path);
            assert!(knob.min < knob.max, "{}", knob.path);
            let mut changed = design.clone();
            (knob.set)(&mut changed, knob.max);
            assert_eq!((knob.get)(&changed), knob.max, "{}", knob.path);
        }
    }

    #[test]
    fn errors_name_the_field() {
        let e =
            Design::from_json("d.json", r#"{"version": 1, "velocity": {"alpah": 2}}"#).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("d.json: not a valid design: unknown field `alpah`"),
            "{text}"
        );
        assert!(text.contains("line 1"), "{text}");

        let e = Design::from_json("d.json", r#"{"velocity": {}}"#).unwrap_err();
        assert_eq!(e.problem, DesignProblem::MissingVersion);
        let e = Design::from_json("d.json", r#"{"version": 3, "new_thing": 1}"#).unwrap_err();
        assert_eq!(e.problem, DesignProblem::UnsupportedVersion(3));
        let e = Design::from_json(
            "d.json",
            r#"{"version": 1, "format": "reward-studio-track"}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("is this a track file?"));
        let e = Design::from_json(
            "d.json",
            r#"{"version": 1, "curvature": {"window": 0}, "zigzag": {"factor": 1.5}}"#,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "d.json: curvature.window = 0 is outside its range [1, 20]; \
             zigzag.factor = 1.5 is outside its range [0, 1]"
        );
        let e = Design::from_json("d.json", r#"{"version": 1, "progress": {"units": "feet"}}"#)
            .unwrap_err();
        assert!(e.to_string().contains("unknown variant `feet`"), "{e}");
        let e = Design::from_json("d.json", "[1, 2").unwrap_err();
        assert!(matches!(e.problem, DesignProblem::Json(_)));
    }

    #[test]
    fn random_designs_are_valid_and_deterministic() {
        for seed in 0..200 {
            let d = Design::random(seed);
            assert_eq!(d.validate(), Ok(()), "seed {seed}");
            assert_eq!(d, Design::random(seed));
        }
        assert_ne!(Design::random(1), Design::random(2));
    }

    #[test]
    fn clamped_brings_values_into_range() {
        let mut design = Design::default();
        design.velocity.alpha = 1e9;
        design.curvature.window = 0;
        let design = design.clamped();
        assert_eq!(design.velocity.alpha, 100.0);
        assert_eq!(design.curvature.window, 1);
        assert_eq!(design.validate(), Ok(()));
    }
}
