//! A DeepRacer track: the centre line and the two borders as matching polylines, in metres.
//!
//! Loaded from a DeepRacer route file (`.npy`, columns centre x,y | inner x,y | outer x,y) and
//! checked so that nothing downstream meets NaN, a zero-length track or crossed borders.
//!
//! ```
//! use reward_studio::track::catalog;
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! assert_eq!(track.waypoints_m().len(), 119);
//! assert_eq!(track.length_m(), 17.709159380834848); // the logs' `track_len`, bit for bit
//! assert!(track.is_ccw());
//! ```

pub mod catalog;
pub mod drawn;
pub mod file;
pub mod source;

use std::fmt;
use std::sync::Arc;

use glam::DVec2;

use crate::geom::polygon::RingWithHole;
use crate::geom::polyline::{Cover, Polyline};
use crate::geom::segment::{menger_curvature, signed_area_m2};
use crate::util::npy::{self, NpyError};

/// A validated track. Row `i` of the centre line, the inner and the outer border belong together.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    centre: Polyline,
    /// The centre line's points as every params dict on this track hands them out: one
    /// shared list, so what a reward remembers per list (its curvatures) outlives an episode.
    waypoints: Arc<[DVec2]>,
    inner: Polyline,
    outer: Polyline,
    /// Per centre segment, the border segments that can be nearest to a point on it.
    inner_cover: Cover,
    outer_cover: Cover,
    /// nd_i = project(Q_i)/L for i ≤ N−2 and nd_{N−1} = 1: the table `closest_waypoints`
    /// bisects (DEEPRACER.md §3).
    ndists: Vec<f64>,
    /// The outer ring with the inner ring as a hole.
    road: RingWithHole,
    is_ccw: bool,
}

/// Why a set of polylines is not a usable track.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackError {
    Npy(NpyError),
    /// The matrix has fewer than the six columns of a route file.
    Columns {
        found: usize,
    },
    TooFewPoints {
        found: usize,
    },
    /// More rows than [`MAX_WAYPOINTS`].
    TooManyPoints {
        found: usize,
    },
    /// A NaN or infinite value at `row` (0-based), in the named column.
    NonFinite {
        row: usize,
        column: &'static str,
    },
    ZeroLength,
    /// A border segment crosses a centre-line segment (segments `i → i+1`, 0-based).
    BorderCrossesCentre {
        border: &'static str,
        border_segment: usize,
        centre_segment: usize,
    },
    /// A built-in track the web build has not fetched yet
    /// ([`catalog::Entry::is_available`]).
    NotDownloaded,
    /// A fetched route file that is not the built-in track asked for (its centre line is
    /// another length).
    NotThisTrack {
        expected_m: f64,
        found_m: f64,
    },
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Npy(e) => e.fmt(f),
            Self::Columns { found } => write!(
                f,
                "{found} columns, expected at least 6 (centre x,y, inner x,y, outer x,y)"
            ),
            Self::TooFewPoints { found } => {
                write!(f, "only {found} waypoints, a track needs at least 4")
            }
            Self::TooManyPoints { found } => write!(
                f,
                "{found} waypoints, more than the {MAX_WAYPOINTS} a track may have (the \
                 official tracks have at most 401)"
            ),
            Self::NonFinite { row, column } => {
                write!(f, "row {row}, column {column}: value is NaN or infinite")
            }
            Self::ZeroLength => write!(f, "the centre line has zero length"),
            Self::BorderCrossesCentre {
                border,
                border_segment,
                centre_segment,
            } => write!(
                f,
                "the {border} border (segment {border_segment}–{}) crosses the centre line \
                 (segment {centre_segment}–{})",
                border_segment + 1,
                centre_segment + 1
            ),
            Self::NotDownloaded => write!(f, "not downloaded yet"),
            Self::NotThisTrack {
                expected_m,
                found_m,
            } => write!(
                f,
                "another track: its centre line is {found_m} m long, this one's {expected_m} m"
            ),
        }
    }
}

impl std::error::Error for TrackError {}

impl From<NpyError> for TrackError {
    fn from(e: NpyError) -> Self {
        Self::Npy(e)
    }
}

/// The most rows a track may have: 25 times the official track with the most (Belille, 401),
/// and what a drawing at the finest spacing reaches on a 500 m loop. Loading a track costs
/// about linear time in its rows (the projections start at their own segment; the indexes are
/// grids), so this bounds what a file or a link can make the app do: docs/design.md, "Limits".
pub const MAX_WAYPOINTS: usize = 10_000;

/// The window of the windowed Menger curvature the app shows and the drawn-track checks use
/// (waypoints each side).
pub const CURVATURE_WINDOW: usize = 2;

const COLUMN_NAMES: [&str; 6] = [
    "centre x", "centre y", "inner x", "inner y", "outer x", "outer y",
];

impl Track {
    /// A digest of the geometry (every coordinate's bits, FNV-1a): equal for the same
    /// polylines, different — but for a collision — when any point moves.
    pub fn geometry_digest(&self) -> u64 {
        self.waypoints_m()
            .iter()
            .chain(self.inner_border_m())
            .chain(self.outer_border_m())
            .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
            .fold(0xcbf2_9ce4_8422_2325_u64, |h, bits| {
                (h ^ bits).wrapping_mul(0x0100_0000_01b3)
            })
    }

    /// Parse and validate a DeepRacer route file.
    pub fn from_npy(bytes: &[u8]) -> Result<Self, TrackError> {
        let m = npy::read_f64_matrix(bytes)?;
        if m.cols < 6 {
            return Err(TrackError::Columns { found: m.cols });
        }
        if m.rows > MAX_WAYPOINTS {
            return Err(TrackError::TooManyPoints { found: m.rows });
        }
        // `new` checks every value (NaN, infinity) and names the row and column.
        let column = |c: usize| -> Vec<DVec2> {
            (0..m.rows)
                .map(|r| DVec2::new(m.row(r)[c], m.row(r)[c + 1]))
                .collect()
        };
        Self::new(column(0), column(2), column(4))
    }

    /// Build a track from its three polylines (same length, driving order).
    ///
    /// Panics if the three have different lengths (a programming error).
    pub fn new(
        centre_m: Vec<DVec2>,
        inner_m: Vec<DVec2>,
        outer_m: Vec<DVec2>,
    ) -> Result<Self, TrackError> {
        assert!(centre_m.len() == inner_m.len() && centre_m.len() == outer_m.len());
        if centre_m.len() > MAX_WAYPOINTS {
            return Err(TrackError::TooManyPoints {
                found: centre_m.len(),
            });
        }
        if centre_m.len() < 4 {
            return Err(TrackError::TooFewPoints {
                found: centre_m.len(),
            });
        }
        for (row, points) in centre_m
            .iter()
            .zip(&inner_m)
            .zip(&outer_m)
            .map(|((c, i), o)| [c, i, o])
            .enumerate()
        {
            for (k, p) in points.iter().enumerate() {
                if !p.x.is_finite() {
                    return Err(TrackError::NonFinite {
                        row,
                        column: COLUMN_NAMES[2 * k],
                    });
                }
                if !p.y.is_finite() {
                    return Err(TrackError::NonFinite {
                        row,
                        column: COLUMN_NAMES[2 * k + 1],
                    });
                }
            }
        }
        let centre = Polyline::new(centre_m);
        let length_m = centre.length_m();
        if length_m <= 0.0 {
            return Err(TrackError::ZeroLength);
        }
        let centre_m = centre.points_m();
        for (border, points) in [("inner", &inner_m), ("outer", &outer_m)] {
            if let Some((border_segment, centre_segment)) = first_crossing(points, centre_m) {
                return Err(TrackError::BorderCrossesCentre {
                    border,
                    border_segment,
                    centre_segment,
                });
            }
        }
        let ndists = centre.vertex_fractions();
        let is_ccw = signed_area_m2(centre_m) > 0.0;
        let road = RingWithHole::new(outer_m.clone(), inner_m.clone());
        let inner = Polyline::new(inner_m);
        let outer = Polyline::new(outer_m);
        Ok(Self {
            inner_cover: inner.cover(&centre),
            outer_cover: outer.cover(&centre),
            waypoints: centre.points_m().into(),
            centre,
            inner,
            outer,
            ndists,
            road,
            is_ccw,
        })
    }

    /// The same track driven the other way (`REVERSE_DIR`): all three polylines reversed.
    pub fn reversed(&self) -> Self {
        let rev = |p: &[DVec2]| p.iter().rev().copied().collect::<Vec<_>>();
        Self::new(
            rev(self.waypoints_m()),
            rev(self.inner_border_m()),
            rev(self.outer_border_m()),
        )
        .expect("reversing a valid track keeps it valid")
    }

    /// The community simulator's `_sanitize_waypoints` (≥ 2026-03-12): drop rows whose centre is
    /// within 1e-9 m of the previous row, keeping the closing row. AWS keeps duplicates; this is
    /// the switch for the newer behaviour.
    ///
    /// What is left must still be a track: `[[0,0],[4,0],[4,0],[0,0]]` keeps three rows, too
    /// few ([`TrackError::TooFewPoints`]).
    pub fn without_duplicate_waypoints(&self) -> Result<Self, TrackError> {
        let n = self.waypoints_m().len();
        let keep: Vec<usize> = (0..n)
            .filter(|&i| {
                i == 0
                    || i == n - 1
                    || self.waypoints_m()[i].distance(self.waypoints_m()[i - 1]) > 1e-9
            })
            .collect();
        if keep.len() == n {
            // Nothing to drop: the track as it is (building one again costs its indexes).
            return Ok(self.clone());
        }
        let pick = |p: &[DVec2]| keep.iter().map(|&i| p[i]).collect::<Vec<_>>();
        Self::new(
            pick(self.waypoints_m()),
            pick(self.inner_border_m()),
            pick(self.outer_border_m()),
        )
    }

    pub fn centre_line(&self) -> &Polyline {
        &self.centre
    }

    pub fn inner_line(&self) -> &Polyline {
        &self.inner
    }

    pub fn outer_line(&self) -> &Polyline {
        &self.outer
    }

    /// The point of the inner and of the outer border nearest to `centre_point`, a point on
    /// centre segment `centre_segment` (exactly shapely's projection onto each border,
    /// interpolated back), measuring only the border segments that can be nearest.
    pub fn border_points_m(&self, centre_point: DVec2, centre_segment: usize) -> (DVec2, DVec2) {
        let on = |line: &Polyline, cover: &Cover| {
            let p = line.project_covered(centre_point, cover, centre_segment);
            line.interpolate_near(p.s_m, p.segment)
        };
        (
            on(&self.inner, &self.inner_cover),
            on(&self.outer, &self.outer_cover),
        )
    }

    /// The bisect table of `closest_waypoints`.
    pub fn ndists(&self) -> &[f64] {
        &self.ndists
    }

    /// `[prev, next]` for a normalised distance `nd ∈ [0, 1]`: `n = bisect_right(ndists, nd)`,
    /// `p = n − 1`, wrapping −1 → N−1 and N → 0 (DEEPRACER.md §3).
    ///
    /// ```
    /// use reward_studio::track::catalog;
    /// let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    /// assert_eq!(track.closest_waypoints(0.0), [0, 1]);
    /// assert_eq!(track.closest_waypoints(0.9999), [117, 118]);
    /// assert_eq!(track.closest_waypoints(1.0), [118, 0]);
    /// ```
    pub fn closest_waypoints(&self, nd: f64) -> [usize; 2] {
        crate::geom::polyline::bracketing(&self.ndists, nd)
    }

    /// Whether a point is strictly inside the road polygon.
    pub fn road_contains(&self, p: DVec2) -> bool {
        self.road.contains(p)
    }

    /// The centre-line waypoints in driving order, closing copy included (DeepRacer's
    /// `params["waypoints"]`).
    pub fn waypoints_m(&self) -> &[DVec2] {
        self.centre.points_m()
    }

    /// [`Self::waypoints_m`] as the one list this track's params share.
    pub fn shared_waypoints_m(&self) -> &Arc<[DVec2]> {
        &self.waypoints
    }

    pub fn inner_border_m(&self) -> &[DVec2] {
        self.inner.points_m()
    }

    pub fn outer_border_m(&self) -> &[DVec2] {
        self.outer.points_m()
    }

    /// Cumulative centre-line length at each waypoint.
    pub fn arc_length_table_m(&self) -> &[f64] {
        self.centre.arc_length_table_m()
    }

    /// Centre-line length `L`, summed segment by segment in file order (bit-exact with the
    /// simulator's `track_len`).
    pub fn length_m(&self) -> f64 {
        self.centre.length_m()
    }

    /// Whether the last row repeats the first (true of every official track).
    pub fn is_closed(&self) -> bool {
        let closed = |p: &[DVec2]| p.first() == p.last();
        closed(self.waypoints_m()) && closed(self.inner_border_m()) && closed(self.outer_border_m())
    }

    /// Whether the centre line runs counter-clockwise (positive shoelace area).
    pub fn is_ccw(&self) -> bool {
        self.is_ccw
    }

    /// "counter-clockwise" or "clockwise", as driven.
    pub fn direction_label(&self) -> &'static str {
        if self.is_ccw {
            "counter-clockwise"
        } else {
            "clockwise"
        }
    }

    /// One line for people: waypoints, length, width and direction
    /// (`204 waypoints, 30.516 m, 0.760 m wide, counter-clockwise`).
    pub fn summary(&self) -> String {
        format!(
            "{} waypoints, {:.3} m, {} m wide, {}",
            self.waypoints_m().len(),
            self.length_m(),
            self.width_label_m(),
            self.direction_label()
        )
    }

    /// The same-row inner–outer distances, smallest and largest.
    pub fn width_range_m(&self) -> (f64, f64) {
        self.inner_border_m()
            .iter()
            .zip(self.outer_border_m())
            .map(|(i, o)| i.distance(*o))
            .fold((f64::INFINITY, 0.0), |(lo, hi), w| (lo.min(w), hi.max(w)))
    }

    /// The width range in metres to 3 decimals: one figure when the width is constant to
    /// that precision (`0.762`), else the range (`0.756–0.762`).
    pub fn width_label_m(&self) -> String {
        let (lo, hi) = self.width_range_m();
        if hi - lo < 0.0005 {
            format!("{lo:.3}")
        } else {
            format!("{lo:.3}–{hi:.3}")
        }
    }

    /// The axis-aligned box around both borders: (min corner, max corner).
    pub fn bounds_m(&self) -> (DVec2, DVec2) {
        self.inner_border_m()
            .iter()
            .chain(self.outer_border_m())
            .chain(self.waypoints_m())
            .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            })
    }

    /// Signed centre-line curvature at every waypoint (1/m, + = left turn), by the **windowed
    /// Menger estimator**: the circle through the waypoints `window` steps before and after
    /// (see [`menger_curvature`]). `window = 1` uses the direct neighbours; a larger window
    /// smooths the noise of hand-placed waypoints. On a closed track the neighbours wrap around
    /// the closing row, and the closing copy gets the value of waypoint 0. Steps skip duplicated
    /// waypoints, so a duplicate gets the same value as its twin.
    ///
    /// ```
    /// use reward_studio::track::catalog;
    /// let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    /// let k = track.curvature_per_waypoint(2);
    /// assert_eq!(k.len(), 119);
    /// assert!(k[5].abs() < 0.01); // the start straight
    /// assert!(k[30] > 0.5); // the first left-hander of a counter-clockwise lap
    /// ```
    pub fn curvature_per_waypoint(&self, window: usize) -> Vec<f64> {
        let p = self.waypoints_m();
        let n = p.len();
        let closed = self.is_closed();
        let window = window.max(1);
        // Distinct points of the loop, without the closing copy.
        let ring = if closed { n - 1 } else { n };
        // The index `window` distinct points away from i (None past an open end).
        let step = |i: usize, forward: bool| -> Option<usize> {
            let mut j = i;
            let mut moved = 0;
            for _ in 0..ring {
                let before = p[j];
                j = match (forward, closed) {
                    (true, true) => (j + 1) % ring,
                    (false, true) => (j + ring - 1) % ring,
                    (true, false) => (j + 1 < ring).then_some(j + 1)?,
                    (false, false) => j.checked_sub(1)?,
                };
                if p[j] != before {
                    moved += 1;
                    if moved == window {
                        return Some(j);
                    }
                }
            }
            None
        };
        let mut out: Vec<f64> = (0..ring)
            .map(|i| {
                let (Some(a), Some(c)) = (step(i, false), step(i, true)) else {
                    return 0.0;
                };
                menger_curvature(p[a], p[i], p[c]).unwrap_or(0.0)
            })
            .collect();
        if closed {
            out.push(out[0]);
        }
        out
    }
}

/// Straight or curve, by |κ| against a threshold (1/m).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SegmentKind {
    Straight,
    Curve,
}

impl SegmentKind {
    /// `Curve` when |κ| ≥ `threshold_per_m`.
    ///
    /// ```
    /// use reward_studio::track::SegmentKind;
    /// assert_eq!(SegmentKind::classify(0.05, 0.2), SegmentKind::Straight);
    /// assert_eq!(SegmentKind::classify(-0.4, 0.2), SegmentKind::Curve);
    /// ```
    pub fn classify(curvature_per_m: f64, threshold_per_m: f64) -> Self {
        if curvature_per_m.abs() >= threshold_per_m {
            Self::Curve
        } else {
            Self::Straight
        }
    }
}

/// The first (border segment, centre segment) pair that intersects, skipping zero-length
/// segments. O(N²), which is a few hundred thousand cheap tests for the largest official track.
fn first_crossing(border: &[DVec2], centre: &[DVec2]) -> Option<(usize, usize)> {
    crate::geom::segment::first_crossing(border, centre, |_, _| false)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square "track" around the origin: centre radius 2, borders at 1.5 and 2.5.
    fn square() -> (Vec<DVec2>, Vec<DVec2>, Vec<DVec2>) {
        let ring = |r: f64| {
            let mut v = vec![
                DVec2::new(r, -r),
                DVec2::new(r, r),
                DVec2::new(-r, r),
                DVec2::new(-r, -r),
            ];
            v.push(v[0]);
            v
        };
        (ring(2.0), ring(1.5), ring(2.5))
    }

    #[test]
    fn square_track_measures_by_hand() {
        let (c, i, o) = square();
        let t = Track::new(c, i, o).unwrap();
        assert_eq!(t.length_m(), 16.0);
        assert_eq!(t.arc_length_table_m(), &[0.0, 4.0, 8.0, 12.0, 16.0]);
        assert!(t.is_ccw() && t.is_closed());
        let (lo, hi) = t.width_range_m();
        assert!((lo - 2f64.sqrt()).abs() < 1e-12 && (hi - 2f64.sqrt()).abs() < 1e-12);
        // Corner of a square: circle through (2,-2), (2,2), (-2,2) has radius 2√2.
        for k in t.curvature_per_waypoint(1) {
            assert!((k - 1.0 / (2.0 * 2f64.sqrt())).abs() < 1e-12, "{k}");
        }
    }

    #[test]
    fn bad_tracks_are_refused_with_a_reason() {
        let (c, i, o) = square();
        assert_eq!(
            Track::new(c[..3].to_vec(), i[..3].to_vec(), o[..3].to_vec()),
            Err(TrackError::TooFewPoints { found: 3 })
        );
        let mut nan = c.clone();
        nan[2].y = f64::NAN;
        assert_eq!(
            Track::new(nan, i.clone(), o.clone())
                .unwrap_err()
                .to_string(),
            "row 2, column centre y: value is NaN or infinite"
        );
        let same = vec![DVec2::ONE; 5];
        assert_eq!(
            Track::new(same.clone(), same.clone(), same),
            Err(TrackError::ZeroLength)
        );
        // Swap one inner point far outside: its segments cross the centre line.
        let mut crossing = i.clone();
        crossing[1] = DVec2::new(3.0, 3.0);
        assert!(matches!(
            Track::new(c, crossing, o),
            Err(TrackError::BorderCrossesCentre {
                border: "inner",
                border_segment: 0,
                ..
            })
        ));
    }
}
