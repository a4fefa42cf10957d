//! The reward design: every parameter of the engine as one serde document, version 1.
//!
//! The same JSON is used by the CLI (`--design FILE`), the app's save/load and its shareable
//! link. Rules:
//! - `"version": 1` is required; `"format": "reward-studio-design"` is optional but must be
//!   that string when present.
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

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::reward::term::Term;

pub const DESIGN_FORMAT: &str = "reward-studio-design";
pub const DESIGN_VERSION: u32 = 1;

/// A complete reward design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Design {
    pub format: String,
    pub version: u32,
    /// Shown in the app and written into the exported file's header (escaped).
    pub name: String,
    pub notes: String,
    pub curvature: CurvatureSettings,
    pub progress: ProgressTerm,
    pub velocity: VelocityTerm,
    pub steering: SteeringTerm,
    pub segments: SegmentWeights,
    pub centerline: CentreLineTerm,
    pub borders: BordersTerm,
    pub heading: HeadingTerm,
    pub step_cost: StepCostTerm,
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
            curvature: CurvatureSettings::default(),
            progress: ProgressTerm::default(),
            velocity: VelocityTerm::default(),
            steering: SteeringTerm::default(),
            segments: SegmentWeights::default(),
            centerline: CentreLineTerm::default(),
            borders: BordersTerm::default(),
            heading: HeadingTerm::default(),
            step_cost: StepCostTerm::default(),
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

/// What is wrong with a design document.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignError {
    /// The file (or "link", "preset …").
    pub source: String,
    pub problem: DesignProblem,
}

#[derive(Clone, Debug, PartialEq)]
pub enum DesignProblem {
    /// Syntax, types, unknown fields (serde's message names the line and column).
    Json(String),
    MissingVersion,
    UnsupportedVersion(u64),
    WrongFormat(String),
    OutOfRange(Vec<RangeViolation>),
    TextTooLong {
        field: &'static str,
        max_chars: usize,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct RangeViolation {
    pub field: &'static str,
    pub value: f64,
    pub min: f64,
    pub max: f64,
}

impl fmt::Display for RangeViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} is outside its range [{}, {}]",
            self.field, self.value, self.min, self.max
        )
    }
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.source)?;
        match &self.problem {
            DesignProblem::Json(e) => write!(f, "not a valid design: {e}"),
            DesignProblem::MissingVersion => {
                write!(
                    f,
                    "missing \"version\" (this build reads version {DESIGN_VERSION})"
                )
            }
            DesignProblem::UnsupportedVersion(v) => write!(
                f,
                "design version {v} is not one this Reward Studio reads (version \
                 {DESIGN_VERSION}); a newer file needs a newer app"
            ),
            DesignProblem::WrongFormat(tag) => write!(
                f,
                "\"format\" is {tag:?}, expected {DESIGN_FORMAT:?} (is this a track file?)"
            ),
            DesignProblem::OutOfRange(violations) => {
                for (i, v) in violations.iter().enumerate() {
                    if i > 0 {
                        f.write_str("; ")?;
                    }
                    v.fmt(f)?;
                }
                Ok(())
            }
            DesignProblem::TextTooLong { field, max_chars } => {
                write!(f, "{field} is longer than {max_chars} characters")
            }
        }
    }
}

impl std::error::Error for DesignError {}

pub const MAX_NAME_CHARS: usize = 200;
pub const MAX_NOTES_CHARS: usize = 4000;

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
        }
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
        }
    }

    /// Parse and validate a design document. `source` names it in errors.
    pub fn from_json(source: &str, text: &str) -> Result<Self, DesignError> {
        let err = |problem| DesignError {
            source: source.to_owned(),
            problem,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(DesignProblem::Json(e.to_string())))?;
        // The version first: a newer file's new fields are not "unknown fields".
        match value.get("version") {
            None => return Err(err(DesignProblem::MissingVersion)),
            Some(v) if v.as_u64() == Some(u64::from(DESIGN_VERSION)) => {}
            Some(v) => {
                return Err(err(match v.as_u64() {
                    Some(n) => DesignProblem::UnsupportedVersion(n),
                    None => DesignProblem::Json(format!("\"version\" is {v}, expected 1")),
                }));
            }
        }
        if let Some(tag) = value.get("format")
            && tag.as_str() != Some(DESIGN_FORMAT)
        {
            return Err(err(DesignProblem::WrongFormat(match tag.as_str() {
                Some(s) => s.to_owned(),
                None => tag.to_string(),
            })));
        }
        // Parse the text again (not the Value) so that serde's errors carry line and column.
        let design: Design =
            serde_json::from_str(text).map_err(|e| err(DesignProblem::Json(e.to_string())))?;
        design.validate().map_err(err)?;
        Ok(design)
    }

    /// Pretty JSON, every field written.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a design always serialises")
    }

    /// Every value inside its range and the texts within their lengths.
    pub fn validate(&self) -> Result<(), DesignProblem> {
        if self.name.chars().count() > MAX_NAME_CHARS {
            return Err(DesignProblem::TextTooLong {
                field: "name",
                max_chars: MAX_NAME_CHARS,
            });
        }
        if self.notes.chars().count() > MAX_NOTES_CHARS {
            return Err(DesignProblem::TextTooLong {
                field: "notes",
                max_chars: MAX_NOTES_CHARS,
            });
        }
        let violations: Vec<RangeViolation> = KNOBS
            .iter()
            .filter_map(|knob| {
                let value = (knob.get)(self);
                (!(knob.min..=knob.max).contains(&value)).then_some(RangeViolation {
                    field: knob.path,
                    value,
                    min: knob.min,
                    max: knob.max,
                })
            })
            .collect();
        if violations.is_empty() {
            Ok(())
        } else {
            Err(DesignProblem::OutOfRange(violations))
        }
    }

    /// A random valid design (every knob anywhere in its range, sometimes at an end; every
    /// mode and switch random), deterministic for `seed`: for fuzzing the engine and the export.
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
        let mut coin = || rng.next_u64().is_multiple_of(2);
        d.progress.enabled = coin();
        d.velocity.enabled = coin();
        d.steering.enabled = coin();
        d.centerline.enabled = coin();
        d.borders.enabled = coin();
        d.heading.enabled = coin();
        d.step_cost.enabled = coin();
        d.zigzag.enabled = coin();
        d.offtrack.enabled = coin();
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
    /// The knob at a JSON path.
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

/// Every numeric parameter, in the order the designer panel shows them.
pub static KNOBS: &[Knob] = &[
    count_knob!(
        "curvature.window",
        "Curvature window",
        "waypoints",
        1.0,
        20.0,
        "κ = Menger curvature of the circle through waypoints next−w, next, next+w",
        curvature.window
    ),
    // Progress.
    log_knob!(
        "progress.weight",
        "Progress weight w_p",
        "",
        0.0,
        100.0,
        "R = w_p·R_progress + w_s·R_steer + w_v·R_velocity + …",
        progress.weight
    ),
    log_knob!(
        "progress.epsilon.fixed_m",
        "ε (fixed)",
        "m",
        0.0,
        10.0,
        "R_progress = ΔProgress / (ΔL + ε)",
        progress.epsilon.fixed_m
    ),
    log_knob!(
        "progress.epsilon.alpha",
        "α_ε (adaptive)",
        "",
        0.0,
        100.0,
        "ε = α_ε · mean(ΔL) over the last W steps",
        progress.epsilon.alpha
    ),
    count_knob!(
        "progress.epsilon.window",
        "W (adaptive window)",
        "steps",
        1.0,
        1000.0,
        "ε = α_ε · mean(ΔL) over the last W steps",
        progress.epsilon.window
    ),
    log_knob!(
        "progress.epsilon.epsilon0_m",
        "ε0 (decaying, curvature)",
        "m",
        0.0,
        10.0,
        "ε_t = ε0 · e^(−β·t)  or  ε = ε0 · (1 + g·κ)",
        progress.epsilon.epsilon0_m
    ),
    log_knob!(
        "progress.epsilon.beta",
        "β (decay per call)",
        "1/call",
        0.0,
        1.0,
        "ε_t = ε0 · e^(−β·t), t = reward calls since the process started",
        progress.epsilon.beta
    ),
    log_knob!(
        "progress.epsilon.gain_m",
        "g (curvature gain)",
        "m",
        0.0,
        100.0,
        "ε = ε0 · (1 + g·κ)",
        progress.epsilon.gain_m
    ),
    // Velocity.
    log_knob!(
        "velocity.weight",
        "Velocity weight w_v",
        "",
        0.0,
        100.0,
        "R = w_p·R_progress + w_s·R_steer + w_v·R_velocity + …",
        velocity.weight
    ),
    log_knob!(
        "velocity.alpha",
        "α (velocity)",
        "s/m",
        0.0,
        100.0,
        "R_velocity = e^(−α·|v_target − v|)  or  max(0, 1 − α·(v_target − v)²)",
        velocity.alpha
    ),
    knob!(
        "velocity.target_mps",
        "v_target",
        "m/s",
        0.0,
        5.0,
        "R_velocity = e^(−α·|v_target − v|)",
        velocity.target_mps
    ),
    // Steering.
    log_knob!(
        "steering.weight",
        "Steering weight w_s",
        "",
        0.0,
        100.0,
        "R = w_p·R_progress + w_s·R_steer + w_v·R_velocity + …",
        steering.weight
    ),
    log_knob!(
        "steering.k_per_deg",
        "k",
        "1/deg",
        0.0,
        10.0,
        "R_steer = −k · |Δθ_steer| · (1 − w_curve) · v_scale",
        steering.k_per_deg
    ),
    log_knob!(
        "steering.gamma.value",
        "γ (fixed)",
        "m or 1/m",
        0.0,
        1000.0,
        "w_curve = min(γ·κ, 1) (γ in m)  or  κ / (κ + γ) (γ in 1/m)",
        steering.gamma.value
    ),
    log_knob!(
        "steering.gamma.alpha",
        "α_γ (adaptive)",
        "",
        0.0,
        1000.0,
        "γ = α_γ · mean(κ) over the track or a window of waypoints",
        steering.gamma.alpha
    ),
    count_knob!(
        "steering.gamma.half_window",
        "γ window half-width",
        "waypoints",
        0.0,
        100.0,
        "mean(κ) over waypoints next−h … next+h",
        steering.gamma.half_window
    ),
    knob!(
        "steering.reference_speed_mps",
        "v_ref (speed scale)",
        "m/s",
        0.1,
        5.0,
        "v_scale = v / v_ref",
        steering.reference_speed_mps
    ),
    // Segments.
    log_knob!(
        "segments.threshold_per_m",
        "Curve threshold κ_c",
        "1/m",
        0.0,
        100.0,
        "a curve where κ ≥ κ_c, else a straight",
        segments.threshold_per_m
    ),
    knob!(
        "segments.straight.progress",
        "Straight ×w_p",
        "",
        0.0,
        10.0,
        "w_p on a straight = w_p · factor",
        segments.straight.progress
    ),
    knob!(
        "segments.straight.steering",
        "Straight ×w_s",
        "",
        0.0,
        10.0,
        "w_s on a straight = w_s · factor",
        segments.straight.steering
    ),
    knob!(
        "segments.straight.velocity",
        "Straight ×w_v",
        "",
        0.0,
        10.0,
        "w_v on a straight = w_v · factor",
        segments.straight.velocity
    ),
    knob!(
        "segments.curve.progress",
        "Curve ×w_p",
        "",
        0.0,
        10.0,
        "w_p in a curve = w_p · factor",
        segments.curve.progress
    ),
    knob!(
        "segments.curve.steering",
        "Curve ×w_s",
        "",
        0.0,
        10.0,
        "w_s in a curve = w_s · factor",
        segments.curve.steering
    ),
    knob!(
        "segments.curve.velocity",
        "Curve ×w_v",
        "",
        0.0,
        10.0,
        "w_v in a curve = w_v · factor",
        segments.curve.velocity
    ),
    // AWS samples and rules.
    log_knob!(
        "centerline.weight",
        "Centre-line weight",
        "",
        0.0,
        100.0,
        "1 / 0.5 / 0.1 / 0.001 within 0.1 / 0.25 / 0.5 / beyond of track_width",
        centerline.weight
    ),
    log_knob!(
        "borders.weight",
        "Borders weight",
        "",
        0.0,
        100.0,
        "1 if all wheels on and track_width/2 − distance_from_center ≥ margin, else 0.001",
        borders.weight
    ),
    knob!(
        "borders.margin_m",
        "Border margin",
        "m",
        0.0,
        1.0,
        "1 if track_width/2 − distance_from_center ≥ margin",
        borders.margin_m
    ),
    log_knob!(
        "heading.weight",
        "Heading weight",
        "",
        0.0,
        100.0,
        "error = |direction(waypoints prev → next) − heading|",
        heading.weight
    ),
    knob!(
        "heading.threshold_deg",
        "Heading threshold",
        "deg",
        0.0,
        180.0,
        "1 if error ≤ threshold, else the outside value",
        heading.threshold_deg
    ),
    knob!(
        "heading.outside_value",
        "Heading outside value",
        "",
        0.0,
        1.0,
        "the heading term beyond the threshold",
        heading.outside_value
    ),
    log_knob!(
        "step_cost.cost",
        "Cost per step",
        "",
        0.0,
        100.0,
        "R ← R − cost on every call",
        step_cost.cost
    ),
    knob!(
        "zigzag.threshold_deg",
        "Zig-zag threshold",
        "deg",
        0.0,
        30.0,
        "if |steering_angle| > threshold: R ← R − (1 − f)·|R|",
        zigzag.threshold_deg
    ),
    knob!(
        "zigzag.factor",
        "Zig-zag factor f",
        "",
        0.0,
        1.0,
        "if |steering_angle| > threshold: R ← R − (1 − f)·|R|",
        zigzag.factor
    ),
    knob!(
        "offtrack.reward",
        "Off-track reward",
        "",
        -100.0,
        100.0,
        "R = this value when off track",
        offtrack.reward
    ),
];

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
        let e = Design::from_json("d.json", r#"{"version": 2, "new_thing": 1}"#).unwrap_err();
        assert_eq!(e.problem, DesignProblem::UnsupportedVersion(2));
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
