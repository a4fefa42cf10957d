//! A polyline with its arc-length table, and the two operations the simulator runs on it:
//! shapely's `project` (point → arc length) and `interpolate` (arc length → point).
//!
//! The projection reproduces GEOS (shapely 2) bit for bit in the cases that matter: segments are
//! visited in order, the **first** segment with the strictly smallest distance wins (ties go to
//! the earlier segment, so a waypoint shared by two segments projects onto the end of the first),
//! and the distance uses GEOS's point-to-segment formula.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::polyline::Polyline;
//! let line = Polyline::new(vec![DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0), DVec2::new(2.0, 2.0)]);
//! assert_eq!(line.length_m(), 4.0);
//! assert_eq!(line.project(DVec2::new(3.0, 1.0)).s_m, 3.0);
//! assert_eq!(line.interpolate(1.5), DVec2::new(1.5, 0.0));
//! ```

use glam::DVec2;

/// A sequence of points and the cumulative length at each: `s_0 = 0`,
/// `s_{j+1} = s_j + |Q_{j+1} − Q_j|` (summed in order, as GEOS sums `length`).
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    points_m: Vec<DVec2>,
    arc_length_m: Vec<f64>,
    grid: SegmentGrid,
}

/// Segments bucketed by the grid cells their bounding boxes overlap, for [`Polyline::project_near`].
#[derive(Clone, Debug, PartialEq)]
struct SegmentGrid {
    origin_m: DVec2,
    cell_m: f64,
    cols: usize,
    rows: usize,
    /// Cell (c, r)'s segments are `items[offsets[r·cols + c]..offsets[r·cols + c + 1]]`, ascending.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl SegmentGrid {
    const MAX_CELLS_PER_AXIS: usize = 128;

    fn new(points: &[DVec2]) -> Self {
        let (lo, hi) = points.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let extent = hi - lo;
        let finite = lo.is_finite() && hi.is_finite();
        let cell_m = if finite {
            (extent.max_element() / Self::MAX_CELLS_PER_AXIS as f64).max(0.25)
        } else {
            1.0
        };
        let (cols, rows) = if finite {
            (
                ((extent.x / cell_m).floor() as usize + 1).min(Self::MAX_CELLS_PER_AXIS + 1),
                ((extent.y / cell_m).floor() as usize + 1).min(Self::MAX_CELLS_PER_AXIS + 1),
            )
        } else {
            (1, 1)
        };
        let mut grid = Self {
            origin_m: if finite { lo } else { DVec2::ZERO },
            cell_m,
            cols,
            rows,
            offsets: Vec::new(),
            items: Vec::new(),
        };
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); cols * rows];
        for (j, w) in points.windows(2).enumerate() {
            let (c0, r0) = grid.cell_of(w[0].min(w[1]));
            let (c1, r1) = grid.cell_of(w[0].max(w[1]));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    buckets[r * cols + c].push(j as u32);
                }
            }
        }
        grid.offsets.push(0);
        for bucket in buckets {
            grid.items.extend(bucket);
            grid.offsets.push(grid.items.len() as u32);
        }
        grid
    }

    /// The cell holding `p`, clamped into the grid (NaN → the first cell).
    fn cell_of(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin_m) / self.cell_m;
        let clamp = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        (clamp(q.x, self.cols), clamp(q.y, self.rows))
    }

    /// Every segment whose box may lie within `bound` of `p`, ascending; `None` when the query
    /// would visit more cells than a plain scan visits segments.
    fn candidates(&self, p: DVec2, bound: f64, segments: usize) -> Option<Vec<u32>> {
        let (c0, r0) = self.cell_of(p - bound);
        let (c1, r1) = self.cell_of(p + bound);
        if (c1 - c0 + 1) * (r1 - r0 + 1) > segments || !bound.is_finite() || !p.is_finite() {
            return None;
        }
        let mut out = Vec::with_capacity(32);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let k = r * self.cols + c;
                out.extend_from_slice(
                    &self.items[self.offsets[k] as usize..self.offsets[k + 1] as usize],
                );
            }
        }
        out.sort_unstable();
        out.dedup();
        Some(out)
    }
}

/// The result of projecting a point onto a polyline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Arc length of the closest point, from the first point of the polyline.
    pub s_m: f64,
    /// The segment `j` (from point `j` to `j + 1`) that holds the closest point.
    pub segment: usize,
    /// Distance from the point to the polyline.
    pub distance_m: f64,
}

impl Polyline {
    /// Panics on an empty point list (a programming error: tracks are validated first).
    pub fn new(points_m: Vec<DVec2>) -> Self {
        assert!(!points_m.is_empty(), "a polyline needs at least one point");
        let mut arc_length_m = Vec::with_capacity(points_m.len());
        let mut s = 0.0;
        arc_length_m.push(s);
        for w in points_m.windows(2) {
            s += segment_length(w[0], w[1]);
            arc_length_m.push(s);
        }
        let grid = SegmentGrid::new(&points_m);
        Self {
            points_m,
            arc_length_m,
            grid,
        }
    }

    pub fn points_m(&self) -> &[DVec2] {
        &self.points_m
    }

    /// Cumulative length at each point.
    pub fn arc_length_table_m(&self) -> &[f64] {
        &self.arc_length_m
    }

    pub fn length_m(&self) -> f64 {
        *self.arc_length_m.last().expect("non-empty")
    }

    fn segment_count(&self) -> usize {
        self.points_m.len() - 1
    }

    /// shapely's `project`: a global search over every segment, first strict minimum wins.
    pub fn project(&self, p: DVec2) -> Projection {
        if self.segment_count() == 0 {
            return Projection {
                s_m: 0.0,
                segment: 0,
                distance_m: p.distance(self.points_m[0]),
            };
        }
        self.best_of(p, 0..self.segment_count())
    }

    /// The same result as [`Self::project`], usually much faster: the search starts around
    /// `hint` (the previous step's segment) and widens until no farther segment can be closer.
    ///
    /// Exactness: the local candidate gives an upper bound `d*`. Every segment not yet visited
    /// is then checked whether it *could* be within `d*` (its bounding box, grown by `d*`, must
    /// hold `p`); only those are measured, in index order, so ties resolve exactly as in the
    /// global search.
    pub fn project_near(&self, p: DVec2, hint: usize) -> Projection {
        let n = self.segment_count();
        if n == 0 {
            return self.project(p);
        }
        let hint = hint.min(n - 1);
        // A window of segments around the hint gives a good upper bound.
        const WINDOW: usize = 2;
        let lo = hint.saturating_sub(WINDOW);
        let hi = (hint + WINDOW + 1).min(n);
        let local = self.best_of(p, lo..hi);
        // A hair of slack so that rounding in the box test never drops a segment that ties.
        let bound = local.distance_m * (1.0 + 1e-12) + 1e-12;
        // Any segment whose box (grown by the bound) misses p is strictly farther than the
        // local best, so it can neither win nor tie. The grid lists, in index order, every
        // segment whose box overlaps the square of half-side `bound` around p (a superset).
        let candidates = self.grid.candidates(p, bound, n);
        let all = || (0..n as u32).collect::<Vec<u32>>();
        let mut best: Option<Projection> = None;
        for j in candidates.unwrap_or_else(all) {
            let j = j as usize;
            let (a, b) = (self.points_m[j], self.points_m[j + 1]);
            let (box_lo, box_hi) = (a.min(b) - bound, a.max(b) + bound);
            if p.x < box_lo.x || p.x > box_hi.x || p.y < box_lo.y || p.y > box_hi.y {
                continue;
            }
            let candidate = self.measure(p, j);
            if best.is_none_or(|b| candidate.distance_m < b.distance_m) {
                best = Some(candidate);
            }
        }
        // The local best's own segment always passes the box test, so `best` is set.
        best.unwrap_or(local)
    }

    fn best_of(&self, p: DVec2, segments: std::ops::Range<usize>) -> Projection {
        let mut best: Option<Projection> = None;
        for j in segments {
            let candidate = self.measure(p, j);
            if best.is_none_or(|b| candidate.distance_m < b.distance_m) {
                best = Some(candidate);
            }
        }
        best.expect("a non-empty range of segments")
    }

    /// Distance to segment `j` and the arc length of the closest point on it, as GEOS computes
    /// them (`LengthIndexOfPoint::segmentNearestMeasure`).
    fn measure(&self, p: DVec2, j: usize) -> Projection {
        let (a, b) = (self.points_m[j], self.points_m[j + 1]);
        let distance_m = geos_point_to_segment(p, a, b);
        let fraction = geos_segment_fraction(p, a, b);
        Projection {
            s_m: self.arc_length_m[j] + segment_length(a, b) * fraction,
            segment: j,
            distance_m,
        }
    }

    /// shapely's `interpolate`: the point at arc length `s_m`, clamped to `[0, L]`.
    pub fn interpolate(&self, s_m: f64) -> DVec2 {
        let n = self.points_m.len();
        if n == 1 || s_m <= 0.0 || s_m.is_nan() {
            return self.points_m[0];
        }
        if s_m >= self.length_m() {
            return self.points_m[n - 1];
        }
        // GEOS (`LengthLocationMap::getLocationForward`) walks the segments in order and stops
        // at the first whose end lies strictly beyond s; s on a waypoint starts the next segment.
        let k = self.arc_length_m.partition_point(|s| *s <= s_m);
        let j = k - 1; // arc[0] = 0 ≤ s, so k ≥ 1; and arc[k] > s, so segment j has length.
        let (a, b) = (self.points_m[j], self.points_m[j + 1]);
        let frac = (s_m - self.arc_length_m[j]) / segment_length(a, b);
        if frac <= 0.0 {
            return a;
        }
        if frac >= 1.0 {
            return b;
        }
        DVec2::new((b.x - a.x) * frac + a.x, (b.y - a.y) * frac + a.y)
    }
}

/// `sqrt(dx² + dy²)`, as GEOS measures a segment.
pub fn segment_length(a: DVec2, b: DVec2) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    (dx * dx + dy * dy).sqrt()
}

/// GEOS `Distance::pointToSegment`.
fn geos_point_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    if a == b {
        return p.distance(a);
    }
    let len2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
    let r = ((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / len2;
    if r <= 0.0 {
        return p.distance(a);
    }
    if r >= 1.0 {
        return p.distance(b);
    }
    let s = ((a.y - p.y) * (b.x - a.x) - (a.x - p.x) * (b.y - a.y)) / len2;
    s.abs() * len2.sqrt()
}

/// GEOS `LineSegment::segmentFraction`: the projection factor clamped to [0, 1] (1 if undefined;
/// a zero-length segment contributes no length either way).
fn geos_segment_fraction(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let r = if p == a {
        0.0
    } else if p == b {
        1.0
    } else {
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let len2 = dx * dx + dy * dy;
        ((p.x - a.x) * dx + (p.y - a.y) * dy) / len2
    };
    if r < 0.0 {
        0.0
    } else if r > 1.0 || r.is_nan() {
        1.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_loop() -> Polyline {
        Polyline::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.0, 0.0),
        ])
    }

    #[test]
    fn ties_go_to_the_first_segment() {
        let line = square_loop();
        // The start point lies on segment 0 (t = 0) and on the closing segment 3 (t = 1).
        let start = line.project(DVec2::new(0.0, 0.0));
        assert_eq!((start.s_m, start.segment), (0.0, 0));
        // A point outside the corner (1, 0) is equally far from segments 0 and 1.
        let corner = line.project(DVec2::new(1.5, -0.5));
        assert_eq!((corner.s_m, corner.segment), (1.0, 0));
        // The centre is equidistant from all four: segment 0 wins.
        let centre = line.project(DVec2::new(0.5, 0.5));
        assert_eq!((centre.s_m, centre.segment), (0.5, 0));
    }

    #[test]
    fn closing_segment_is_reached() {
        let line = square_loop();
        let p = line.project(DVec2::new(-0.25, 0.25));
        assert_eq!(p.segment, 3);
        assert_eq!(p.s_m, 3.75);
        assert_eq!(p.distance_m, 0.25);
    }

    #[test]
    fn local_search_equals_global_search() {
        let line = square_loop();
        for ix in -8..=16 {
            for iy in -8..=16 {
                let p = DVec2::new(ix as f64 / 8.0, iy as f64 / 8.0);
                let global = line.project(p);
                for hint in 0..4 {
                    assert_eq!(line.project_near(p, hint), global, "{p} hint {hint}");
                }
            }
        }
    }

    #[test]
    fn zero_length_segments_are_harmless() {
        let line = Polyline::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(2.0, 0.0),
        ]);
        assert_eq!(line.length_m(), 2.0);
        let p = line.project(DVec2::new(1.0, 1.0));
        assert_eq!((p.s_m, p.segment), (1.0, 0));
        assert_eq!(line.interpolate(1.0), DVec2::new(1.0, 0.0));
        assert_eq!(line.interpolate(1.5), DVec2::new(1.5, 0.0));
    }

    #[test]
    fn interpolate_clamps() {
        let line = square_loop();
        assert_eq!(line.interpolate(-1.0), DVec2::ZERO);
        assert_eq!(line.interpolate(9.0), DVec2::ZERO);
        assert_eq!(line.interpolate(2.5), DVec2::new(0.5, 1.0));
        assert_eq!(line.interpolate(f64::NAN), DVec2::ZERO);
    }
}
