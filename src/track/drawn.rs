//! A track drawn by hand: control points on a closed centripetal Catmull-Rom spline, a width
//! (global, or per point), and the checks a drawing needs before a car can drive it.
//!
//! The first control point is the start line; the points' order is the driving direction.
//! The centre line is resampled at an even waypoint spacing, the borders sit half the local
//! width either side, and the first row is repeated at the end (as in DeepRacer's route
//! files), so the result is an ordinary [`Track`].
//!
//! ```
//! use reward_studio::track::drawn::DrawnTrack;
//! let mut drawn = DrawnTrack::default();
//! for (x, y) in [(0.0, 0.0), (6.0, 0.0), (7.0, 4.0), (3.0, 6.0), (-1.0, 4.0)] {
//!     drawn.push(x, y);
//! }
//! let track = drawn.polylines().unwrap().into_track().unwrap();
//! assert!(track.is_closed());
//! assert!((track.width_range_m().0 - drawn.width_m).abs() < 1e-9);
//! ```

use std::fmt;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::geom::segment::{first_crossing, signed_area_m2};
use crate::geom::spline::closed_catmull_rom;
use crate::track::{Track, TrackError};

/// A point the user placed; `width_m` overrides the drawing's width there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlPoint {
    pub x_m: f64,
    pub y_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
}

impl ControlPoint {
    pub fn position_m(&self) -> DVec2 {
        DVec2::new(self.x_m, self.y_m)
    }
}

/// The editor's document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DrawnTrack {
    pub name: String,
    pub controls: Vec<ControlPoint>,
    /// Road width, border to border, where a point does not set its own.
    pub width_m: f64,
    /// Distance between consecutive waypoints of the resampled centre line.
    pub spacing_m: f64,
}

impl Default for DrawnTrack {
    fn default() -> Self {
        Self {
            name: "My track".to_owned(),
            controls: Vec::new(),
            // re:Invent 2018's width and waypoint spacing.
            width_m: 0.76,
            spacing_m: 0.15,
        }
    }
}

/// Allowed road widths (m): narrower than the car is undrivable, wider than 3 m is no track.
pub const WIDTH_RANGE_M: (f64, f64) = (0.3, 3.0);
/// Allowed waypoint spacings (m).
pub const SPACING_RANGE_M: (f64, f64) = (0.05, 1.0);
/// At most this many control points; the waypoints are held to the limit of every track
/// ([`crate::track::MAX_WAYPOINTS`]).
pub const MAX_CONTROLS: usize = 500;
pub use crate::track::MAX_WAYPOINTS;
/// Control points lie within this distance of the origin on each axis (10 km).
pub const MAX_COORDINATE_M: f64 = 10_000.0;
/// Spline samples per control segment before the even resampling.
const SAMPLES_PER_SEGMENT: usize = 48;

/// Why a drawing is not (yet) a track.
#[derive(Clone, Debug, PartialEq)]
pub enum DrawError {
    TooFewPoints {
        found: usize,
    },
    TooManyPoints {
        found: usize,
    },
    /// A coordinate or a width is NaN or infinite, or a width is out of range (field path).
    BadValue {
        field: String,
        why: String,
    },
    /// Two consecutive control points (cyclically) are at the same place.
    CoincidentPoints {
        first: usize,
        second: usize,
    },
    TooManyWaypoints {
        needed: usize,
    },
    /// The polylines do not make a valid track (a border crosses the centre line…).
    Track(TrackError),
}

impl fmt::Display for DrawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints { found } => write!(
                f,
                "{found} control point{}: a closed track needs at least 3",
                if *found == 1 { "" } else { "s" }
            ),
            Self::TooManyPoints { found } => {
                write!(f, "{found} control points, at most {MAX_CONTROLS}")
            }
            Self::BadValue { field, why } => write!(f, "{field}: {why}"),
            Self::CoincidentPoints { first, second } => write!(
                f,
                "control points {first} and {second} are at the same place; move or delete one"
            ),
            Self::TooManyWaypoints { needed } => write!(
                f,
                "the track would need {needed} waypoints (at most {MAX_WAYPOINTS}); \
                 use a larger waypoint spacing"
            ),
            Self::Track(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for DrawError {}

/// Something a driver would trip over on a track that is still valid.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// The centre line crosses itself near these waypoints.
    CentreCrossesItself { waypoints: (usize, usize) },
    /// A border crosses itself (it loops inside a turn tighter than half the width).
    BorderCrossesItself {
        border: &'static str,
        waypoints: (usize, usize),
    },
    /// The inner and the outer border cross.
    BordersCross { waypoints: (usize, usize) },
    /// The tightest turn is tighter than the car can make at `speed_mps` with full steering.
    TightTurn {
        waypoint: usize,
        radius_m: f64,
        min_radius_m: f64,
        speed_mps: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::CentreCrossesItself { waypoints: (a, b) } => write!(
                f,
                "the centre line crosses itself (near waypoints {a} and {b})"
            ),
            Self::BorderCrossesItself {
                border,
                waypoints: (a, b),
            } => write!(
                f,
                "the {border} border crosses itself near waypoints {a}–{b}: a turn is tighter \
                 than half the road width"
            ),
            Self::BordersCross { waypoints: (a, b) } => write!(
                f,
                "the inner and outer borders cross (near waypoints {a} and {b})"
            ),
            Self::TightTurn {
                waypoint,
                radius_m,
                min_radius_m,
                speed_mps,
            } => write!(
                f,
                "the turn at waypoint {waypoint} has a radius of {radius_m:.2} m; at \
                 {speed_mps:.1} m/s the car turns no tighter than {min_radius_m:.2} m"
            ),
        }
    }
}

impl Warning {
    /// The waypoints where it is, to mark.
    pub fn waypoints(&self) -> Vec<usize> {
        match self {
            Self::CentreCrossesItself { waypoints }
            | Self::BorderCrossesItself { waypoints, .. }
            | Self::BordersCross { waypoints } => vec![waypoints.0, waypoints.1],
            Self::TightTurn { waypoint, .. } => vec![*waypoint],
        }
    }
}

/// A drawing's polylines checked: the track they make, if they make one, and the warnings —
/// what the editor shows and `reward-studio draw` prints.
#[derive(Clone, Debug)]
pub struct Checked {
    pub polylines: Polylines,
    /// The track, or why the polylines make none.
    pub track: Result<Track, DrawError>,
    /// Crossings, then a turn tighter than the car can make (when there is a track).
    pub warnings: Vec<Warning>,
}

impl Polylines {
    /// The checks of a drawing: crossings, and a turn tighter than `max_kappa_per_m`, the
    /// largest curvature the car can drive at `speed_mps` ([`tight_turn`]).
    pub fn checked(self, max_kappa_per_m: f64, speed_mps: f64) -> Checked {
        let mut warnings = self.crossings();
        let track = self.clone().into_track();
        if let Ok(track) = &track {
            warnings.extend(tight_turn(track, max_kappa_per_m, speed_mps));
        }
        Checked {
            polylines: self,
            track,
            warnings,
        }
    }
}

/// The three polylines of a drawing, closed (last row = first row), in driving order.
#[derive(Clone, Debug, PartialEq)]
pub struct Polylines {
    pub centre_m: Vec<DVec2>,
    pub inner_m: Vec<DVec2>,
    pub outer_m: Vec<DVec2>,
}

impl Polylines {
    pub fn into_track(self) -> Result<Track, DrawError> {
        Track::new(self.centre_m, self.inner_m, self.outer_m).map_err(DrawError::Track)
    }

    /// Crossings of the centre line and the borders (first of each kind).
    pub fn crossings(&self) -> Vec<Warning> {
        let mut out = Vec::new();
        if let Some(waypoints) = ring_self_crossing(&self.centre_m) {
            out.push(Warning::CentreCrossesItself { waypoints });
        }
        for (border, ring) in [("inner", &self.inner_m), ("outer", &self.outer_m)] {
            if let Some(waypoints) = ring_self_crossing(ring) {
                out.push(Warning::BorderCrossesItself { border, waypoints });
            }
        }
        if let Some(waypoints) = rings_crossing(&self.inner_m, &self.outer_m) {
            out.push(Warning::BordersCross { waypoints });
        }
        out
    }
}

/// The tightest turn of `track` if it is tighter than `max_kappa_per_m`, the largest curvature
/// the car can drive at `speed_mps` with full steering (the car model's
/// `curvature_per_m`) — the curvature the reward sees (windowed Menger, window 2).
pub fn tight_turn(track: &Track, max_kappa_per_m: f64, speed_mps: f64) -> Option<Warning> {
    let kappa = track.curvature_per_waypoint(crate::track::CURVATURE_WINDOW);
    let (waypoint, k) = kappa
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    let max_kappa = max_kappa_per_m.abs();
    (k.abs() > max_kappa && max_kappa > 0.0).then(|| Warning::TightTurn {
        waypoint,
        radius_m: 1.0 / k.abs(),
        min_radius_m: 1.0 / max_kappa,
        speed_mps,
    })
}

impl DrawnTrack {
    /// A drawing that follows `track`: control points every `control_spacing_m` or so along
    /// its centre line (at least 8), starting at waypoint 0, each with the road width there
    /// (kept as the point's own width where it differs from the median by more than 1 cm), and
    /// the track's waypoint spacing. For editing an official track's shape.
    pub fn following(track: &Track, name: &str, control_spacing_m: f64) -> Self {
        let length_m = track.length_m();
        let count =
            ((length_m / control_spacing_m.max(0.1)).round() as usize).clamp(8, MAX_CONTROLS);
        let centre = track.centre_line();
        let width_at = |p: DVec2| {
            let k = centre.project(p).segment;
            track.inner_border_m()[k].distance(track.outer_border_m()[k])
        };
        let points: Vec<(DVec2, f64)> = (0..count)
            .map(|k| {
                let p = centre.interpolate(length_m * k as f64 / count as f64);
                (p, width_at(p))
            })
            .collect();
        let mut widths: Vec<f64> = points.iter().map(|(_, w)| *w).collect();
        widths.sort_by(f64::total_cmp);
        let median = widths[widths.len() / 2].clamp(WIDTH_RANGE_M.0, WIDTH_RANGE_M.1);
        let n = track.waypoints_m().len().max(2);
        let spacing = (length_m / (n - 1) as f64).clamp(SPACING_RANGE_M.0, SPACING_RANGE_M.1);
        let round_cm = |v: f64| (v * 100.0).round() / 100.0;
        Self {
            name: name.to_owned(),
            controls: points
                .iter()
                .map(|(p, w)| ControlPoint {
                    x_m: round_cm(p.x),
                    y_m: round_cm(p.y),
                    width_m: ((w - median).abs() > 0.01)
                        .then(|| round_cm(w.clamp(WIDTH_RANGE_M.0, WIDTH_RANGE_M.1))),
                })
                .collect(),
            width_m: round_cm(median),
            spacing_m: round_cm(spacing).max(SPACING_RANGE_M.0),
        }
    }

    /// Append a control point (before the closing segment back to the start).
    pub fn push(&mut self, x_m: f64, y_m: f64) {
        self.controls.push(ControlPoint {
            x_m,
            y_m,
            width_m: None,
        });
    }

    /// Insert a point into the segment of the curve nearest to it; returns its index.
    pub fn insert_nearest(&mut self, p_m: DVec2) -> usize {
        let index = match closed_catmull_rom(&self.positions_m(), 16) {
            Some(curve) => {
                let nearest = curve
                    .points_m
                    .iter()
                    .zip(&curve.segment)
                    .min_by(|a, b| a.0.distance(p_m).total_cmp(&b.0.distance(p_m)))
                    .map(|(_, (segment, _))| *segment);
                nearest.map_or(self.controls.len(), |s| s + 1)
            }
            None => self.controls.len(),
        };
        let width_m = self
            .controls
            .get(index.saturating_sub(1))
            .and_then(|c| c.width_m);
        self.controls.insert(
            index,
            ControlPoint {
                x_m: p_m.x,
                y_m: p_m.y,
                width_m,
            },
        );
        index
    }

    /// The control point within `radius_m` of `p_m` (the nearest one).
    pub fn control_near(&self, p_m: DVec2, radius_m: f64) -> Option<usize> {
        self.controls
            .iter()
            .enumerate()
            .map(|(i, c)| (i, c.position_m().distance(p_m)))
            .filter(|(_, d)| *d <= radius_m)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    pub fn positions_m(&self) -> Vec<DVec2> {
        self.controls.iter().map(ControlPoint::position_m).collect()
    }

    /// Every field in range, naming the first that is not (`controls[3].width_m`).
    pub fn validate(&self) -> Result<(), DrawError> {
        let bad = |field: String, why: String| Err(DrawError::BadValue { field, why });
        if self.controls.len() > MAX_CONTROLS {
            return Err(DrawError::TooManyPoints {
                found: self.controls.len(),
            });
        }
        // "width_m: 9 is outside 0.3–3 m"
        let in_range = |field: &str, v: f64, (lo, hi): (f64, f64)| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                bad(field.to_owned(), format!("{v} is outside {lo}–{hi} m"))
            }
        };
        in_range("width_m", self.width_m, WIDTH_RANGE_M)?;
        in_range("spacing_m", self.spacing_m, SPACING_RANGE_M)?;
        for (i, c) in self.controls.iter().enumerate() {
            let within = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE_M;
            if !within(c.x_m) || !within(c.y_m) {
                return bad(
                    format!("controls[{i}]"),
                    format!("({}, {}) is not within ±{MAX_COORDINATE_M} m", c.x_m, c.y_m),
                );
            }
            if let Some(w) = c.width_m {
                in_range(&format!("controls[{i}].width_m"), w, WIDTH_RANGE_M)?;
            }
        }
        Ok(())
    }

    /// The resampled centre line and the borders.
    pub fn polylines(&self) -> Result<Polylines, DrawError> {
        self.validate()?;
        let n = self.controls.len();
        if n < 3 {
            return Err(DrawError::TooFewPoints { found: n });
        }
        let positions = self.positions_m();
        let curve = closed_catmull_rom(&positions, SAMPLES_PER_SEGMENT).ok_or_else(|| {
            let i = (0..n)
                .find(|&i| positions[i].distance(positions[(i + 1) % n]) < 1e-6)
                .unwrap_or(0);
            DrawError::CoincidentPoints {
                first: i,
                second: (i + 1) % n,
            }
        })?;
        let width_at = |i: usize| self.controls[i % n].width_m.unwrap_or(self.width_m);
        // The dense loop, closed, with its width and cumulative length.
        let mut dense = curve.points_m;
        let mut widths: Vec<f64> = curve
            .segment
            .iter()
            .map(|&(i, u)| width_at(i) + (width_at(i + 1) - width_at(i)) * u)
            .collect();
        dense.push(dense[0]);
        widths.push(widths[0]);
        let mut s = vec![0.0];
        for w in dense.windows(2) {
            s.push(s.last().copied().unwrap_or(0.0) + w[0].distance(w[1]));
        }
        let length_m = *s.last().unwrap_or(&0.0);
        let needed = (length_m / self.spacing_m).round().max(12.0) as usize;
        if needed > MAX_WAYPOINTS {
            return Err(DrawError::TooManyWaypoints { needed });
        }
        // Even resampling by arc length.
        let (mut centre, mut width) = (Vec::with_capacity(needed + 1), Vec::with_capacity(needed));
        for k in 0..needed {
            let target = length_m * k as f64 / needed as f64;
            let j = s.partition_point(|x| *x <= target).clamp(1, s.len() - 1);
            let span = s[j] - s[j - 1];
            let t = if span > 0.0 {
                (target - s[j - 1]) / span
            } else {
                0.0
            };
            centre.push(dense[j - 1].lerp(dense[j], t));
            width.push(widths[j - 1] + (widths[j] - widths[j - 1]) * t);
        }
        let ccw = signed_area_m2(&centre) > 0.0;
        let (mut inner, mut outer) = (
            Vec::with_capacity(needed + 1),
            Vec::with_capacity(needed + 1),
        );
        for k in 0..needed {
            let tangent = centre[(k + 1) % needed] - centre[(k + needed - 1) % needed];
            let left = tangent.normalize_or_zero().perp() * (width[k] / 2.0);
            let (l, r) = (centre[k] + left, centre[k] - left);
            // The inner border is on the inside of the loop.
            let (i, o) = if ccw { (l, r) } else { (r, l) };
            inner.push(i);
            outer.push(o);
        }
        for ring in [&mut centre, &mut inner, &mut outer] {
            ring.push(ring[0]);
        }
        Ok(Polylines {
            centre_m: centre,
            inner_m: inner,
            outer_m: outer,
        })
    }
}

/// The first pair of non-adjacent segments of a closed ring (last point = first) that cross.
fn ring_self_crossing(ring: &[DVec2]) -> Option<(usize, usize)> {
    let m = ring.len().saturating_sub(1);
    first_crossing(ring, ring, |i, j| j <= i + 1 || (i == 0 && j + 1 == m))
}

/// The first segments of two rings that cross.
fn rings_crossing(a: &[DVec2], b: &[DVec2]) -> Option<(usize, usize)> {
    first_crossing(a, b, |_, _| false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::file as track_file;

    fn drawn(points: &[(f64, f64)]) -> DrawnTrack {
        let mut d = DrawnTrack::default();
        for (x, y) in points {
            d.push(*x, *y);
        }
        d
    }

    /// The test shapes: a pentagon-like loop, a rounded rectangle, a kidney (one concave side).
    fn shapes() -> Vec<DrawnTrack> {
        vec![
            drawn(&[(0.0, 0.0), (6.0, 0.0), (7.0, 4.0), (3.0, 6.0), (-1.0, 4.0)]),
            drawn(&[(0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (0.0, 5.0)]),
            drawn(&[
                (0.0, 0.0),
                (8.0, 0.0),
                (10.0, 4.0),
                (7.0, 6.0),
                (4.0, 4.5),
                (1.0, 6.0),
            ]),
        ]
    }

    #[test]
    fn the_test_shapes_are_valid_closed_tracks_with_their_width() {
        for d in shapes() {
            let lines = d.polylines().unwrap();
            assert_eq!(lines.crossings(), vec![], "{:?}", d.controls);
            let track = lines.into_track().unwrap();
            assert!(track.is_closed());
            // First row repeated, and the start is the first control point.
            let w = track.waypoints_m();
            assert_eq!(w[0], w[w.len() - 1]);
            assert_eq!(w[0], d.controls[0].position_m());
            let (lo, hi) = track.width_range_m();
            assert!(
                (lo - 0.76).abs() < 1e-9 && (hi - 0.76).abs() < 1e-9,
                "{lo} {hi}"
            );
            // Even spacing within 3 % of the asked spacing.
            for pair in w.windows(2) {
                let gap = pair[0].distance(pair[1]);
                assert!((gap - 0.15).abs() < 0.15 * 0.03, "{gap}");
            }
            // The driving direction follows the click order (all three are clicked ccw).
            assert!(track.is_ccw());
        }
    }

    #[test]
    fn npy_written_then_read_gives_the_same_track() {
        for d in shapes() {
            let track = d.polylines().unwrap().into_track().unwrap();
            let bytes = track_file::to_npy(&track);
            // Shape (N, 6) in the header, as the DeepRacer tools read it.
            let header = String::from_utf8_lossy(&bytes[..128]);
            let n = track.waypoints_m().len();
            assert!(header.contains(&format!("'shape': ({n}, 6)")), "{header}");
            assert_eq!(track_file::load("drawn.npy", &bytes).unwrap().track, track);
        }
    }

    #[test]
    fn a_point_width_applies_at_that_point_and_blends_to_the_next() {
        let mut d = shapes().remove(1);
        d.controls[2].width_m = Some(1.5);
        let track = d.polylines().unwrap().into_track().unwrap();
        let at = |p: DVec2| {
            let k = track
                .waypoints_m()
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.distance(p).total_cmp(&b.1.distance(p)))
                .unwrap()
                .0;
            track.inner_border_m()[k].distance(track.outer_border_m()[k])
        };
        assert!((at(DVec2::new(10.0, 5.0)) - 1.5).abs() < 0.02);
        assert!((at(DVec2::new(0.0, 0.0)) - 0.76).abs() < 1e-9);
        // Half-way along the edge into the wide point, the width is between the two.
        let mid = at(DVec2::new(10.0, 2.5));
        assert!(mid > 0.9 && mid < 1.4, "{mid}");
    }

    #[test]
    fn clockwise_clicks_give_a_clockwise_track_with_the_inner_border_inside() {
        let mut d = shapes().remove(0);
        d.controls.reverse();
        let track = d.polylines().unwrap().into_track().unwrap();
        assert!(!track.is_ccw());
        let area = |r: &[DVec2]| signed_area_m2(r).abs();
        assert!(area(track.inner_border_m()) < area(track.outer_border_m()));
    }

    #[test]
    fn a_figure_eight_is_caught() {
        // A diamond clicked in order is a loop; the same corners clicked across are a bow tie.
        let d = drawn(&[(0.0, 0.0), (4.0, 4.0), (8.0, 0.0), (4.0, -4.0)]);
        let bow = drawn(&[(0.0, 0.0), (6.0, 4.0), (6.0, 0.0), (0.0, 4.0)]);
        assert_eq!(d.polylines().unwrap().crossings(), vec![]);
        let crossings = bow.polylines().unwrap().crossings();
        assert!(
            matches!(crossings[0], Warning::CentreCrossesItself { .. }),
            "{crossings:?}"
        );
        // Such a track cannot be driven: the borders cross the centre line.
        assert!(matches!(
            bow.polylines().unwrap().into_track(),
            Err(DrawError::Track(TrackError::BorderCrossesCentre { .. }))
        ));
    }

    #[test]
    fn a_wide_road_in_a_tight_turn_loops_its_inner_border() {
        let mut d = drawn(&[(0.0, 0.0), (1.2, 0.0), (1.2, 1.2), (0.0, 1.2)]);
        d.width_m = 1.6;
        let crossings = d.polylines().unwrap().crossings();
        assert!(
            crossings.iter().any(|w| matches!(
                w,
                Warning::BorderCrossesItself {
                    border: "inner",
                    ..
                }
            )),
            "{crossings:?}"
        );
    }

    #[test]
    fn a_tight_turn_is_flagged_at_speed_and_not_when_slow() {
        // A ring of radius ~1 m: fine at 0.5 m/s, too tight at 4 m/s (grip limit).
        let ring: Vec<(f64, f64)> = (0..8)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 8.0;
                (a.cos(), a.sin())
            })
            .collect();
        let track = drawn(&ring).polylines().unwrap().into_track().unwrap();
        // The fitted car at full steering: radius 0.31 m at 0.5 m/s (the steering limit),
        // v²/a_max = 16 / 2.3 m at 4 m/s (the grip limit; `CarModel::max_curvature_per_m`).
        assert_eq!(tight_turn(&track, 1.0 / 0.31, 0.5), None);
        let Some(Warning::TightTurn {
            radius_m,
            min_radius_m,
            ..
        }) = tight_turn(&track, 2.3 / 16.0, 4.0)
        else {
            panic!("no warning at 4 m/s");
        };
        // The spline through 8 points of a circle turns a little tighter at the points.
        assert!(radius_m > 0.8 && radius_m < 1.0, "{radius_m}");
        // v²/a_max = 16 / 2.3 m.
        assert!((min_radius_m - 16.0 / 2.3).abs() < 1e-9, "{min_radius_m}");
    }

    #[test]
    fn bad_drawings_say_what_is_wrong() {
        let e = drawn(&[(0.0, 0.0), (1.0, 0.0)]).polylines().unwrap_err();
        assert_eq!(
            e.to_string(),
            "2 control points: a closed track needs at least 3"
        );
        let e = drawn(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0)])
            .polylines()
            .unwrap_err();
        assert_eq!(
            e,
            DrawError::CoincidentPoints {
                first: 1,
                second: 2
            }
        );
        let mut d = shapes().remove(0);
        d.controls[3].width_m = Some(9.0);
        assert_eq!(
            d.polylines().unwrap_err().to_string(),
            "controls[3].width_m: 9 is outside 0.3–3 m"
        );
        d.controls[3].width_m = None;
        d.controls[1].x_m = f64::NAN;
        assert!(
            d.polylines()
                .unwrap_err()
                .to_string()
                .starts_with("controls[1]: (NaN, 0)")
        );
        d.controls[1].x_m = 2e4;
        assert_eq!(
            d.polylines().unwrap_err().to_string(),
            "controls[1]: (20000, 0) is not within ±10000 m"
        );
    }

    #[test]
    fn a_drawing_can_follow_an_official_track() {
        for stem in ["reinvent_base", "2022_april_open_cw", "Oval_track"] {
            let official = crate::track::catalog::find(stem).unwrap().load().unwrap();
            let d = DrawnTrack::following(&official, "copy", 1.5);
            assert!(d.controls.len() >= 8);
            let lines = d.polylines().unwrap();
            assert_eq!(lines.crossings(), vec![], "{stem}");
            let copy = lines.into_track().unwrap();
            // The spline through points 1.5 m apart keeps the shape: length within 2 %, same
            // direction, the start at the official start.
            let ratio = copy.length_m() / official.length_m();
            assert!((ratio - 1.0).abs() < 0.02, "{stem}: {ratio}");
            assert_eq!(copy.is_ccw(), official.is_ccw());
            assert!(copy.waypoints_m()[0].distance(official.waypoints_m()[0]) < 0.01);
        }
    }

    #[test]
    fn insert_goes_into_the_nearest_segment() {
        let mut d = shapes().remove(1);
        // Near the top edge (from point 2 to point 3).
        let i = d.insert_nearest(DVec2::new(5.0, 5.3));
        assert_eq!(i, 3);
        assert_eq!(d.controls.len(), 5);
        assert_eq!(d.control_near(DVec2::new(5.1, 5.2), 0.3), Some(3));
        assert_eq!(d.control_near(DVec2::new(5.0, 2.5), 0.3), None);
    }
}
