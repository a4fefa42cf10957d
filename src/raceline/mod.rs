//! The racing line: the fastest line round a track the car can hold, its speed profile and
//! the lap time it makes.
//!
//! How it is found ([`plan`]):
//! 1. the road is cut into cross-sections about [`LineSettings::spacing_m`] apart, each bounded
//!    to the stretch that keeps [`LineSettings::margin_m`] from both borders ([`corridor`]);
//! 2. the **minimum-curvature** line over the sections' offsets is a quadratic programme,
//!    solved by Clarabel round a re-linearised curvature ([`qp`]);
//! 3. the **minimum-time** refinement ([`LineMethod::MinTime`]) blends in the shortest path —
//!    the curvature–length trade-off λ of Braghin et al. 2008 — and keeps the λ whose line
//!    makes the fastest estimated lap under the car's limits;
//! 4. the line is checked between its points against the margin and tightened where a chord
//!    cuts closer;
//! 5. its speed profile is the forward–backward pass of [`speed`], and the centre line gets
//!    the same treatment for comparison.
//!
//! The line is the path of the car's base_link; the default margin is the radius of the
//! circle through the wheel centres, so a car on the line keeps all four wheels on the road
//! whatever its heading.
//!
//! ```
//! use reward_studio::raceline::{self, CarLimits, LineSettings};
//! use reward_studio::track::catalog;
//! let track = catalog::find("reInvent2019_track_ccw").unwrap().load().unwrap();
//! let plan = raceline::plan(&track, &LineSettings::default(), &CarLimits::example()).unwrap();
//! assert!(plan.line.lap_time_secs() < plan.centre.lap_time_secs);
//! ```

pub mod corridor;
pub mod file;
pub mod k1999;
pub mod qp;
pub mod speed;

use std::fmt;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::params::WHEEL_CENTRES_IN_CAR_M;
use crate::track::Track;

use corridor::Corridor;
pub use speed::{CarLimits, SpeedProfile};

/// The default distance between the line's points.
pub const DEFAULT_SPACING_M: f64 = 0.15;
/// The spacing's range: finer is slow, coarser misses the corners.
pub const SPACING_RANGE_M: (f64, f64) = (0.03, 0.5);
/// The margin's range.
pub const MARGIN_RANGE_M: (f64, f64) = (0.0, 0.5);
/// Rounds of the clearance check and tightening at most.
const CLEARANCE_ROUNDS: usize = 6;

/// The distance from base_link to the farthest wheel centre (0.1155 m): a line kept this far
/// from both borders keeps all four wheels on the road at any heading.
pub fn default_margin_m() -> f64 {
    WHEEL_CENTRES_IN_CAR_M
        .iter()
        .map(|w| w.length())
        .fold(0.0, f64::max)
}

/// Which line to find.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineMethod {
    /// The least Σκ²: smooth, wide corners; it may run longer than it needs.
    MinCurvature,
    /// The fastest estimated lap of the curvature–length family, or K1999's line where that
    /// laps faster.
    #[default]
    MinTime,
    /// Coulom's K1999 smoothing alone ([`k1999`]): curvature made to vary linearly along
    /// the line, within the road.
    K1999,
}

impl LineMethod {
    pub fn label(self) -> &'static str {
        match self {
            Self::MinCurvature => "minimum curvature",
            Self::MinTime => "minimum time",
            Self::K1999 => "K1999",
        }
    }
}

/// How the line is found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineSettings {
    /// Kept from both borders, metres.
    pub margin_m: f64,
    /// Between the line's points, metres.
    pub spacing_m: f64,
    pub method: LineMethod,
}

impl Default for LineSettings {
    fn default() -> Self {
        Self {
            margin_m: default_margin_m(),
            spacing_m: DEFAULT_SPACING_M,
            method: LineMethod::default(),
        }
    }
}

/// Why no line came out.
#[derive(Clone, Debug, PartialEq)]
pub enum RacelineError {
    /// The track's rows do not close (the last does not repeat the first).
    NotALoop,
    /// At `s_m` along the centre line the road (`width_m` wide there) leaves no point
    /// `margin_m` from both borders.
    NoRoom {
        s_m: f64,
        width_m: f64,
        margin_m: f64,
    },
    /// A setting outside its range.
    Settings(String),
    /// The solver gave up (its status).
    Solver(String),
    /// The line still cuts within the margin after tightening, at `s_m`.
    Clearance { s_m: f64, clearance_m: f64 },
    /// The track less its duplicate rows is no track (too few rows left).
    Track(crate::track::TrackError),
}

impl fmt::Display for RacelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotALoop => write!(
                f,
                "the track is not a closed loop, so it has no racing line"
            ),
            Self::NoRoom {
                s_m,
                width_m,
                margin_m,
            } => write!(
                f,
                "no line fits: {s_m:.2} m along the centre line the road is {width_m:.3} m wide, \
                 too narrow to keep {margin_m:.3} m from both borders (lower the margin)"
            ),
            Self::Settings(what) => write!(f, "racing line settings: {what}"),
            Self::Solver(status) => write!(f, "the racing line's solver failed ({status})"),
            Self::Clearance { s_m, clearance_m } => write!(
                f,
                "the racing line comes within {clearance_m:.3} m of a border {s_m:.2} m along \
                 the centre line, inside the margin"
            ),
            Self::Track(e) => write!(f, "the track without its duplicate rows: {e}"),
        }
    }
}

impl std::error::Error for RacelineError {}

/// The share of the car's grip the racing-line driver corners at, and the line terms' speeds
/// by default. The line's estimated lap assumes a driver that holds the line exactly; pure
/// pursuit with the car's slow steering (τ ≈ 0.55 s) does not, and at the full profile it
/// leaves the road on most tracks. With the full DeepRacer speed range (0.5–4 m/s) and the
/// driver's defaults, this share laps 86 of the 91 built-in tracks from the start line
/// (55 %: 85; docs/measurements.md).
pub const DEFAULT_GRIP_SHARE: f64 = 0.5;

/// A racing line with its speed profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RacingLine {
    /// The closed line in driving order, without a closing copy of the first point.
    pub points_m: Vec<DVec2>,
    pub profile: SpeedProfile,
    pub method: LineMethod,
    /// The length share λ it was found with (0: minimum curvature, and K1999's line).
    pub length_share: f64,
    pub margin_m: f64,
}

impl RacingLine {
    pub fn length_m(&self) -> f64 {
        let n = self.points_m.len();
        (0..n)
            .map(|i| self.points_m[i].distance(self.points_m[(i + 1) % n]))
            .sum()
    }

    /// The estimated flying lap.
    pub fn lap_time_secs(&self) -> f64 {
        self.profile.lap_time_secs
    }

    /// The line's profile with corners at `grip_share` of the grip (clamped to 0.05 … 1):
    /// what a driver that does not hold the line exactly can command.
    pub fn profile_at_grip(&self, limits: &CarLimits, grip_share: f64) -> SpeedProfile {
        SpeedProfile::of_loop(&self.points_m, &limits.at_grip_share(grip_share))
    }

    /// The points with the first repeated at the end, as track files close their loops.
    pub fn closed_points_m(&self) -> Vec<DVec2> {
        let mut points = self.points_m.clone();
        points.extend(self.points_m.first().copied());
        points
    }
}

/// A racing line and the centre line it is compared with.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub line: RacingLine,
    /// The centre line, resampled as the line is, and its profile under the same limits.
    pub centre_points_m: Vec<DVec2>,
    pub centre: SpeedProfile,
    /// Every line tried, by what found it, and its estimated flying lap (or why it failed):
    /// the minimum-time line is the faster of the curvature–length family's and K1999's.
    pub tried: Vec<(LineMethod, Result<f64, RacelineError>)>,
}

impl Plan {
    /// The estimated flying lap of `method`'s line (or why it failed), if it was tried.
    pub fn tried_lap(&self, method: LineMethod) -> Option<&Result<f64, RacelineError>> {
        self.tried
            .iter()
            .find_map(|(m, lap)| (*m == method).then_some(lap))
    }
}

/// The racing line of `track` under `limits`, found as [`LineSettings`] says: the search
/// for the length share settles loosely ([`qp::Settling::SEARCH`]), the line kept is solved
/// once more from the search's best, to the millimetre; for the minimum-time line, K1999's
/// line is found too and kept where it laps faster.
pub fn plan(
    track: &Track,
    settings: &LineSettings,
    limits: &CarLimits,
) -> Result<Plan, RacelineError> {
    check_settings(settings)?;
    let corridor = Corridor::new(track, settings.spacing_m, settings.margin_m)?;
    let centre = SpeedProfile::of_loop(&corridor.centre_m, limits);
    let mut found = Vec::new();
    if settings.method != LineMethod::K1999 {
        found.push(family_line(&corridor, settings.method, limits));
    }
    if settings.method != LineMethod::MinCurvature {
        found.push(k1999_line(&corridor, limits));
    }
    let tried = found
        .iter()
        .map(|(method, line)| {
            (
                *method,
                line.as_ref()
                    .map(|l| l.lap_time_secs())
                    .map_err(Clone::clone),
            )
        })
        .collect();
    let line = found
        .into_iter()
        .map(|(_, line)| line)
        .reduce(|kept, other| match (&kept, &other) {
            (Ok(a), Ok(b)) if faster(b, a) => other,
            (Err(_), Ok(_)) => other,
            _ => kept,
        })
        .expect("one method at least")?;
    Ok(Plan {
        line,
        centre_points_m: corridor.centre_m.clone(),
        centre,
        tried,
    })
}

/// Whether line `a` laps faster than `b` and turns nowhere tighter than the car can where
/// `b` does not.
fn faster(a: &RacingLine, b: &RacingLine) -> bool {
    a.lap_time_secs() < b.lap_time_secs() && a.profile.too_tight <= b.profile.too_tight
}

/// The line of the curvature–length family `method` asks for, checked against the margin.
fn family_line(
    corridor: &Corridor,
    method: LineMethod,
    limits: &CarLimits,
) -> (LineMethod, Result<RacingLine, RacelineError>) {
    let line = (|| {
        let cap = curvature_cap_per_m(limits);
        let from_centre = qp::Start::centre(corridor);
        let (share, searched) = search(corridor, &from_centre, cap, method, limits)?;
        let (lo, hi) = (&corridor.lo, &corridor.hi);
        let t = qp::solve(corridor, &from_centre.near(searched), share, lo, hi, cap)?;
        checked_line(corridor, t, limits, method, share, |t, lo, hi| {
            qp::solve(corridor, &from_centre.near(t.to_vec()), share, lo, hi, cap)
        })
    })();
    (method, line)
}

/// K1999's line from the centre, checked against the margin.
fn k1999_line(
    corridor: &Corridor,
    limits: &CarLimits,
) -> (LineMethod, Result<RacingLine, RacelineError>) {
    let (lo, hi) = (&corridor.lo, &corridor.hi);
    let t = k1999::smooth(corridor, &corridor.centre_t, lo, hi, k1999::MAX_STRIDE);
    let line = checked_line(corridor, t, limits, LineMethod::K1999, 0.0, |t, lo, hi| {
        Ok(k1999::resmooth(corridor, t, lo, hi))
    });
    (LineMethod::K1999, line)
}

/// The length share λ of `method` on `corridor` and its line's offsets, solving from
/// `from_centre` with the curvature held to `cap`: 0 and the minimum-curvature line, or the
/// λ whose line laps fastest.
fn search(
    corridor: &Corridor,
    from_centre: &qp::Start,
    cap: f64,
    method: LineMethod,
    limits: &CarLimits,
) -> Result<(f64, Vec<f64>), RacelineError> {
    // The search compares lap times, which a few millimetres do not change.
    let searching = from_centre.clone().settling(qp::Settling::SEARCH);
    let (lo, hi) = (&corridor.lo, &corridor.hi);
    let lap = |t: &[f64]| SpeedProfile::of_loop(&corridor.points(t), limits).lap_time_secs;
    let min_curvature = qp::solve(corridor, &searching, 0.0, lo, hi, cap)?;
    if method == LineMethod::MinCurvature {
        return Ok((0.0, min_curvature));
    }
    // λ = 1 − 10^(−u) on a grid of u, each from the nearest solution so far, then a
    // golden-section search round the best.
    let mut tried: Vec<(f64, Vec<f64>, f64)> =
        vec![(0.0, min_curvature.clone(), lap(&min_curvature))];
    let solve_at = |u: f64, tried: &mut Vec<(f64, Vec<f64>, f64)>| {
        let nearest = tried
            .iter()
            .min_by(|a, b| (a.0 - u).abs().total_cmp(&(b.0 - u).abs()))
            .map(|x| x.1.clone())
            .unwrap_or_else(|| min_curvature.clone());
        let lambda = 1.0 - 10f64.powf(-u);
        let t = qp::solve(corridor, &searching.near(nearest), lambda, lo, hi, cap)?;
        let time = lap(&t);
        tried.push((u, t, time));
        Ok::<f64, RacelineError>(time)
    };
    for u in SHARE_GRID.into_iter().skip(1) {
        solve_at(u, &mut tried)?;
    }
    let best_u = tried
        .iter()
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map_or(0.0, |x| x.0);
    let last = SHARE_GRID[SHARE_GRID.len() - 1];
    let (mut a, mut b) = (
        (best_u - GRID_STEP).max(0.0),
        (best_u + GRID_STEP).min(last),
    );
    for _ in 0..GOLDEN_ROUNDS {
        let third = (b - a) * 0.381_966;
        let (x, y) = (a + third, b - third);
        let (fx, fy) = (solve_at(x, &mut tried)?, solve_at(y, &mut tried)?);
        if fx < fy {
            b = y;
        } else {
            a = x;
        }
    }
    let best = tried
        .into_iter()
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .expect("tried at least one");
    Ok((1.0 - 10f64.powf(-best.0), best.1))
}

/// The u of λ = 1 − 10^(−u) the minimum-time search tries first (u = 0 is λ = 0, the
/// minimum-curvature line; u = 3 is λ = 0.999, nearly the shortest path).
const SHARE_GRID: [f64; 6] = [0.0, 0.6, 1.2, 1.8, 2.4, 3.0];
const GRID_STEP: f64 = 0.6;
const GOLDEN_ROUNDS: usize = 2;

/// The tightest the car turns, less a tenth for what the discrete curvature misses.
fn curvature_cap_per_m(limits: &CarLimits) -> f64 {
    0.9 * limits.max_curvature_per_m(limits.floor_speed_mps)
}

fn check_settings(settings: &LineSettings) -> Result<(), RacelineError> {
    let in_range = |x: f64, (lo, hi): (f64, f64)| x.is_finite() && x >= lo && x <= hi;
    if !in_range(settings.margin_m, MARGIN_RANGE_M) {
        return Err(RacelineError::Settings(format!(
            "margin {} m is outside [{}, {}] m",
            settings.margin_m, MARGIN_RANGE_M.0, MARGIN_RANGE_M.1
        )));
    }
    if !in_range(settings.spacing_m, SPACING_RANGE_M) {
        return Err(RacelineError::Settings(format!(
            "spacing {} m is outside [{}, {}] m",
            settings.spacing_m, SPACING_RANGE_M.0, SPACING_RANGE_M.1
        )));
    }
    Ok(())
}

/// The line through offsets `t`, checked against the margin between its points and found
/// again by `resolve` (from the offsets so far, within tighter bounds) where it cut closer.
fn checked_line(
    corridor: &Corridor,
    mut t: Vec<f64>,
    limits: &CarLimits,
    method: LineMethod,
    share: f64,
    resolve: impl Fn(&[f64], &[f64], &[f64]) -> Result<Vec<f64>, RacelineError>,
) -> Result<RacingLine, RacelineError> {
    let (mut lo, mut hi) = (corridor.lo.clone(), corridor.hi.clone());
    for round in 0..=CLEARANCE_ROUNDS {
        let points_m = corridor.points(&t);
        let cuts = clearance_cuts(corridor, &points_m);
        let Some(first) = cuts.first() else {
            return Ok(RacingLine {
                profile: SpeedProfile::of_loop(&points_m, limits),
                points_m,
                method,
                length_share: share,
                margin_m: corridor.margin_m,
            });
        };
        if round == CLEARANCE_ROUNDS {
            return Err(RacelineError::Clearance {
                s_m: first.segment as f64 * corridor.spacing_m,
                clearance_m: corridor.margin_m - first.deficit_m,
            });
        }
        let n = corridor.len();
        for cut in &cuts {
            for i in [cut.segment, (cut.segment + 1) % n] {
                let step =
                    (cut.deficit_m + corridor::BOUND_SLACK_M) / corridor.across_m[i].length();
                if cut.inner {
                    lo[i] = (lo[i] + step).min(hi[i]);
                } else {
                    hi[i] = (hi[i] - step).max(lo[i]);
                }
            }
        }
        t = resolve(&t, &lo, &hi)?;
    }
    unreachable!("the last round returns")
}

/// Where the line comes closer than the margin to a border.
struct Cut {
    /// The line segment from point `segment` to the next.
    segment: usize,
    /// Which border: the inner (else the outer).
    inner: bool,
    deficit_m: f64,
}

/// The segments of the closed line `points_m` that come within the margin of a border (exact
/// segment-to-border distances; a segment that leaves the road crosses a border, so it is
/// at distance 0).
fn clearance_cuts(corridor: &Corridor, points_m: &[DVec2]) -> Vec<Cut> {
    let track = &corridor.track;
    let n = points_m.len();
    let mut cuts = Vec::new();
    for i in 0..n {
        let (a, b) = (points_m[i], points_m[(i + 1) % n]);
        let hint = corridor.row_segment[i];
        let to_inner = track.inner_line().distance_to_segment_m(a, b, hint);
        let to_outer = track.outer_line().distance_to_segment_m(a, b, hint);
        let (inner, d) = if to_inner <= to_outer {
            (true, to_inner)
        } else {
            (false, to_outer)
        };
        if d < corridor.margin_m || !track.road_contains(a) {
            cuts.push(Cut {
                segment: i,
                inner,
                deficit_m: corridor.margin_m - d,
            });
        }
    }
    cuts
}
