//! The road as the optimiser sees it: cross-sections at even spacing along the centre line,
//! each along the centre line's normal, with the stretch of it whose points keep a margin
//! from both borders.
//!
//! A cross-section `i` is the segment `inner_i + t·across_i`, t ∈ [0, 1], through the centre
//! line along its normal (the direction taken over [`NORMAL_WINDOW_M`] either side, so that a
//! kink of the centre line does not tilt it), from the inner side to the outer. Sections
//! along the track rows (inner to outer border point) were tried first: where a border has a
//! sharp bump the rows fan round it and neighbouring sections overlap, which forces the line
//! to zig-zag. Its points with `t ∈ [lo_i, hi_i]` are on the road and at least
//! `margin + slack` from both border polylines (bisection on the true distance), which keeps a
//! disc of the margin's radius — all four wheels, for the default margin — on the road.

use glam::DVec2;

use crate::geom::segment::menger_curvature;
use crate::track::Track;

use super::RacelineError;

/// Kept beyond the margin when the bounds are set: the line between two sections may come a
/// little closer to a border than the sections themselves (the line module checks it and
/// tightens where it does).
pub const BOUND_SLACK_M: f64 = 0.002;
/// The centre line's direction at a section is taken over this distance either side.
pub const NORMAL_WINDOW_M: f64 = 0.3;
/// A section reaches this many road widths to either side of the centre line.
const SECTION_REACH: f64 = 0.75;
/// On the inside of a bend a section stops at this share of the bend's radius.
const NO_OVERLAP: f64 = 0.9;
/// Points of a section tried for its roomiest point.
const SECTION_GRID: usize = 30;

/// The cross-sections of a closed track.
#[derive(Clone, Debug)]
pub struct Corridor {
    /// The inner border point of each section.
    pub inner_m: Vec<DVec2>,
    /// outer − inner of each section.
    pub across_m: Vec<DVec2>,
    /// The centre line at each section (the centre line, resampled).
    pub centre_m: Vec<DVec2>,
    /// The t of the centre on its section (where the optimiser starts).
    pub centre_t: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// The track row segment each section falls in (a hint for projections on the borders).
    pub row_segment: Vec<usize>,
    /// The centre-line distance from one section to the next.
    pub spacing_m: f64,
    pub margin_m: f64,
    /// The track the sections were cut from (its duplicate rows dropped): `row_segment`
    /// indexes its rows.
    pub track: Track,
}

impl Corridor {
    /// Sections about `spacing_m` apart (at least 16) on the closed track `track`, bounded to
    /// keep `margin_m` from the borders. A section with no such stretch is
    /// [`RacelineError::NoRoom`].
    pub fn new(track: &Track, spacing_m: f64, margin_m: f64) -> Result<Self, RacelineError> {
        if !track.is_closed() {
            return Err(RacelineError::NotALoop);
        }
        let track = track
            .without_duplicate_waypoints()
            .map_err(RacelineError::Track)?;
        let centre = track.waypoints_m();
        let inner = track.inner_border_m();
        let outer = track.outer_border_m();
        let arc = track.arc_length_table_m();
        let length_m = track.length_m();
        let count = ((length_m / spacing_m).round() as usize).max(16);
        let spacing_m = length_m / count as f64;
        let mut corridor = Self {
            inner_m: Vec::with_capacity(count),
            across_m: Vec::with_capacity(count),
            centre_m: Vec::with_capacity(count),
            centre_t: Vec::with_capacity(count),
            lo: Vec::with_capacity(count),
            hi: Vec::with_capacity(count),
            row_segment: Vec::with_capacity(count),
            spacing_m,
            margin_m,
            track: track.clone(),
        };
        let inner_line = track.inner_line();
        let outer_line = track.outer_line();
        let wanted_m = margin_m + BOUND_SLACK_M;
        // The centre line, resampled, with the track row each sample falls in.
        let mut samples = Vec::with_capacity(count);
        let mut row = 0;
        for k in 0..count {
            let s_m = k as f64 * spacing_m;
            while row + 2 < arc.len() && arc[row + 1] <= s_m {
                row += 1;
            }
            let segment_m = arc[row + 1] - arc[row];
            let f = if segment_m > 0.0 {
                ((s_m - arc[row]) / segment_m).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let across = outer[row].lerp(outer[row + 1], f) - inner[row].lerp(inner[row + 1], f);
            samples.push((centre[row].lerp(centre[row + 1], f), across, row));
        }
        let smoothing = ((NORMAL_WINDOW_M / spacing_m).round() as usize).clamp(1, count / 4);
        for k in 0..count {
            let (c, across, row) = samples[k];
            let before = samples[(k + count - smoothing) % count].0;
            let after = samples[(k + smoothing) % count].0;
            // The normal of the smoothed centre line, turned to point at the outer border.
            let mut normal = (after - before).normalize_or_zero().perp();
            if normal.dot(across) < 0.0 {
                normal = -normal;
            }
            if normal == DVec2::ZERO {
                normal = across.normalize_or_zero();
            }
            let width_m = across.length();
            let reach_m = SECTION_REACH * width_m;
            // Neighbouring normals cross a radius away on the inside of a bend: stop short
            // of that, so that the sections never overlap.
            let radius_m = menger_curvature(before, c, after)
                .map_or(f64::INFINITY, |k| 1.0 / k.abs().max(1e-12));
            let turns_towards_outer = menger_curvature(before, c, after)
                .is_some_and(|k| (after - before).perp_dot(normal) * k > 0.0);
            let (reach_in, reach_out) = if turns_towards_outer {
                (reach_m, reach_m.min(NO_OVERLAP * radius_m))
            } else {
                (reach_m.min(NO_OVERLAP * radius_m), reach_m)
            };
            let a = c - normal * reach_in;
            let d = normal * (reach_in + reach_out);
            let point = |t: f64| a + d * t;
            let to_inner = |t: f64| inner_line.project_near(point(t), row).distance_m;
            let to_outer = |t: f64| outer_line.project_near(point(t), row).distance_m;
            let room = |t: f64| {
                if track.road_contains(point(t)) {
                    to_inner(t).min(to_outer(t))
                } else {
                    f64::NEG_INFINITY
                }
            };
            // The run of the section on the road round the centre (t of the centre), on a
            // grid; its roomiest point.
            let t_centre = reach_in / (reach_in + reach_out);
            let grid = |i: usize| i as f64 / SECTION_GRID as f64;
            let centre_cell = (t_centre * SECTION_GRID as f64).round() as usize;
            let on_road = |i: usize| track.road_contains(point(grid(i)));
            let mut first = centre_cell;
            while first > 0 && on_road(first - 1) {
                first -= 1;
            }
            let mut last = centre_cell;
            while last < SECTION_GRID && on_road(last + 1) {
                last += 1;
            }
            let (best_t, room_m) = (first..=last).map(|i| (grid(i), room(grid(i)))).fold(
                (t_centre, f64::NEG_INFINITY),
                |best, x| {
                    if x.1 > best.1 { x } else { best }
                },
            );
            if room_m < wanted_m {
                return Err(RacelineError::NoRoom {
                    s_m: k as f64 * spacing_m,
                    width_m,
                    margin_m,
                });
            }
            let lo = bisect(0.0, best_t, |t| room(t) >= wanted_m);
            let hi = bisect(1.0, best_t, |t| room(t) >= wanted_m);
            corridor.inner_m.push(a);
            corridor.across_m.push(d);
            corridor.centre_m.push(c);
            corridor.centre_t.push(t_centre.clamp(lo, hi));
            corridor.lo.push(lo);
            corridor.hi.push(hi);
            corridor.row_segment.push(row);
        }
        Ok(corridor)
    }

    pub fn len(&self) -> usize {
        self.inner_m.len()
    }

    pub fn is_empty(&self) -> bool {
        self.inner_m.is_empty()
    }

    /// The point at `t` of section `i`.
    pub fn point(&self, i: usize, t: f64) -> DVec2 {
        self.inner_m[i] + self.across_m[i] * t
    }

    /// The points at `t` of every section.
    pub fn points(&self, t: &[f64]) -> Vec<DVec2> {
        (0..self.len()).map(|i| self.point(i, t[i])).collect()
    }
}

/// The point between `bad` (where `ok` fails, or the section's end) and `good` (where it
/// holds) at which `ok` starts to hold, to 1e-7 of the section (well under a millimetre);
/// `bad` if it holds there.
fn bisect(bad: f64, good: f64, ok: impl Fn(f64) -> bool) -> f64 {
    if ok(bad) {
        return bad;
    }
    let (mut bad, mut good) = (bad, good);
    while (good - bad).abs() > 1e-7 {
        let mid = 0.5 * (bad + good);
        if ok(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}
