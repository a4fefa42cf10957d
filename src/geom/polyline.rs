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
//! use reward_studio::geom::polyline::Polyline;
//! let line = Polyline::new(vec![DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0), DVec2::new(2.0, 2.0)]);
//! assert_eq!(line.length_m(), 4.0);
//! assert_eq!(line.project(DVec2::new(3.0, 1.0)).s_m, 3.0);
//! assert_eq!(line.interpolate(1.5), DVec2::new(1.5, 0.0));
//! ```

use glam::DVec2;

use crate::geom::segment::segments_intersect;

/// A sequence of points and the cumulative length at each: `s_0 = 0`,
/// `s_{j+1} = s_j + |Q_{j+1} − Q_j|` (summed in order, as GEOS sums `length`).
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    points_m: Vec<DVec2>,
    arc_length_m: Vec<f64>,
    /// Per segment, `[dx² + dy², its square root]` as GEOS's distance works them out: computed
    /// once here instead of for every point measured against the segment.
    segment_sizes: Vec<[f64; 2]>,
    grid: SegmentGrid,
    neighbours: Neighbours,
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

    /// The cells of the square of half-side `bound` around `p`; `None` when the query would
    /// visit more cells than a plain scan visits segments (or `p`, `bound` are not finite).
    fn cells(&self, p: DVec2, bound: f64, segments: usize) -> Option<impl Iterator<Item = &[u32]>> {
        if !bound.is_finite() || !p.is_finite() {
            return None;
        }
        let (c0, r0) = self.cell_of(p - bound);
        let (c1, r1) = self.cell_of(p + bound);
        if (c1 - c0 + 1) * (r1 - r0 + 1) > segments {
            return None;
        }
        Some((r0..=r1).flat_map(move |r| {
            (c0..=c1).map(move |c| {
                let k = r * self.cols + c;
                &self.items[self.offsets[k] as usize..self.offsets[k + 1] as usize]
            })
        }))
    }
}

/// For each segment, every segment within [`Neighbours::RADIUS_M`] of it (itself included),
/// nearest first: the only segments that can hold the projection of a point that lies within
/// half that radius of the segment (triangle inequality).
#[derive(Clone, Debug, PartialEq)]
struct Neighbours {
    /// Segment i's neighbours are `segment[offsets[i]..offsets[i + 1]]`, sorted by `distance_m`.
    offsets: Vec<u32>,
    segment: Vec<u32>,
    distance_m: Vec<f64>,
}

impl Neighbours {
    /// Covers points up to 1 m from their nearest segment: the centre line and the borders of
    /// every official track as seen from a car on or near the road.
    const RADIUS_M: f64 = 2.0;

    fn new(points: &[DVec2], grid: &SegmentGrid) -> Self {
        let n = points.len().saturating_sub(1);
        let mut offsets = Vec::with_capacity(n + 1);
        let mut segment = Vec::new();
        let mut distance_m = Vec::new();
        offsets.push(0);
        let mut near: Vec<(f64, u32)> = Vec::new();
        for i in 0..n {
            let (a, b) = (points[i], points[i + 1]);
            near.clear();
            let centre = (a + b) * 0.5;
            let reach = a.distance(b) * 0.5 + Self::RADIUS_M;
            let mut visit = |k: usize| {
                let d = segment_distance(a, b, points[k], points[k + 1]);
                if d <= Self::RADIUS_M {
                    near.push((d, k as u32));
                }
            };
            match grid.cells(centre, reach, n) {
                Some(cells) => {
                    let mut seen: Vec<u32> = cells.flatten().copied().collect();
                    seen.sort_unstable();
                    seen.dedup();
                    seen.into_iter().for_each(|k| visit(k as usize));
                }
                None => (0..n).for_each(&mut visit),
            }
            near.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            segment.extend(near.iter().map(|x| x.1));
            distance_m.extend(near.iter().map(|x| x.0));
            offsets.push(segment.len() as u32);
        }
        Self {
            offsets,
            segment,
            distance_m,
        }
    }

    fn of(&self, i: usize) -> (&[u32], &[f64]) {
        let range = self.offsets[i] as usize..self.offsets[i + 1] as usize;
        (&self.segment[range.clone()], &self.distance_m[range])
    }
}

/// For each segment of a guide polyline (a track's centre line), the segments of another (a
/// border) that can hold the projection of a point lying on that guide segment, ascending:
/// [`Polyline::project_covered`] then measures only those (one to three on the official tracks).
///
/// Exactness: the distance from a point moving along a segment to a fixed segment is convex,
/// so the border segment nearest either end of the guide segment, at the farther end, bounds
/// the distance `U` from every point of the guide segment to the border. A border segment
/// whose distance to the guide segment exceeds `U` is farther than `U` from every such point,
/// so it can neither win nor tie; every other one is listed.
#[derive(Clone, Debug, PartialEq)]
pub struct Cover {
    /// Guide segment i's candidates are `items[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Cover {
    fn of(&self, i: usize) -> &[u32] {
        match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&a), Some(&b)) => &self.items[a as usize..b as usize],
            _ => &[],
        }
    }
}

impl Polyline {
    /// The [`Cover`] of this polyline's segments for the points of `guide`.
    pub fn cover(&self, guide: &Polyline) -> Cover {
        let n = self.segment_count();
        let guide_points = guide.points_m();
        let mut offsets = vec![0u32];
        let mut items = Vec::new();
        if n == 0 {
            offsets.resize(guide_points.len().max(1), 0);
            return Cover { offsets, items };
        }
        let mut hint: Option<usize> = None;
        let mut found: Vec<u32> = Vec::new();
        for w in guide_points.windows(2) {
            let (a, b) = (w[0], w[1]);
            let near = |p: DVec2, hint: Option<usize>| match hint {
                Some(h) => self.project_near(p, h).segment,
                None => self.project(p).segment,
            };
            let at_a = near(a, hint);
            let at_b = near(b, Some(at_a));
            hint = Some(at_b);
            let upper_m = [at_a, at_b]
                .iter()
                .map(|&k| self.distance_to(a, k).max(self.distance_to(b, k)))
                .fold(f64::INFINITY, f64::min);
            // Slack far above the rounding of the interpolated points the searches get.
            let bound_m = upper_m * (1.0 + 1e-9) + 1e-9;
            found.clear();
            let mut visit = |k: usize| {
                let d = segment_distance(a, b, self.points_m[k], self.points_m[k + 1]);
                if d <= bound_m {
                    found.push(k as u32);
                }
            };
            match self
                .grid
                .cells((a + b) * 0.5, a.distance(b) * 0.5 + bound_m, n)
            {
                Some(cells) => cells.flatten().for_each(|k| visit(*k as usize)),
                None => (0..n).for_each(&mut visit),
            }
            found.sort_unstable();
            found.dedup();
            items.extend_from_slice(&found);
            offsets.push(items.len() as u32);
        }
        Cover { offsets, items }
    }

    /// The same result as [`Self::project`] for a point `p` that lies on segment
    /// `guide_segment` of the polyline `cover` was built for (as a track's centre point lies on
    /// the centre segment it was interpolated on): only the listed candidates are measured.
    pub fn project_covered(&self, p: DVec2, cover: &Cover, guide_segment: usize) -> Projection {
        let candidates = cover.of(guide_segment);
        let Some((&first, rest)) = candidates.split_first() else {
            return self.project(p);
        };
        let mut best = Nearest {
            distance_m: self.distance_to(p, first as usize),
            segment: first as usize,
        };
        for &k in rest {
            let d = self.distance_to(p, k as usize);
            if d < best.distance_m {
                best = Nearest {
                    distance_m: d,
                    segment: k as usize,
                };
            }
        }
        self.projection(p, best)
    }
}

/// A lower bound of the distance between segments `a–b` and `c–d` (0 if they touch), a hair
/// below the exact value so that rounding never makes it too large.
fn segment_distance(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    if crate::geom::segment::segments_intersect(a, b, c, d) {
        return 0.0;
    }
    let exact = geos_point_to_segment(a, c, d)
        .min(geos_point_to_segment(b, c, d))
        .min(geos_point_to_segment(c, a, b))
        .min(geos_point_to_segment(d, a, b));
    (exact * (1.0 - 1e-12) - 1e-9).max(0.0)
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
        let segment_sizes: Vec<[f64; 2]> = points_m
            .windows(2)
            .map(|w| {
                let length2 = squared_length(w[0], w[1]);
                [length2, length2.sqrt()]
            })
            .collect();
        let mut arc_length_m = Vec::with_capacity(points_m.len());
        let mut s = 0.0;
        arc_length_m.push(s);
        for [_, length_m] in &segment_sizes {
            s += length_m;
            arc_length_m.push(s);
        }
        let grid = SegmentGrid::new(&points_m);
        let neighbours = Neighbours::new(&points_m, &grid);
        Self {
            points_m,
            arc_length_m,
            segment_sizes,
            grid,
            neighbours,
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

    /// Each point's projection onto the line over its length (`project(point) / L`), the last
    /// pinned to 1: DeepRacer's `ndists`, the table [`bracketing`] bisects (DEEPRACER.md §3).
    /// Point `i` starts segment `i`, so the search from there is the global projection's answer.
    pub fn vertex_fractions(&self) -> Vec<f64> {
        let n = self.points_m.len();
        let length_m = self.length_m();
        let mut fractions: Vec<f64> = self.points_m[..n.saturating_sub(1)]
            .iter()
            .enumerate()
            .map(|(i, q)| self.project_near(*q, i).s_m / length_m)
            .collect();
        fractions.push(1.0);
        fractions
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

    /// The same result as [`Self::project`], usually much faster: the search starts at `hint`
    /// (the previous step's segment).
    ///
    /// Exactness: the best of the hint and its two neighbours, at distance `d`, bounds the
    /// answer. A segment farther than `2d` from that segment is farther than `d` from `p`
    /// (triangle inequality), so it can neither win nor tie; the precomputed neighbour lists
    /// hold every nearer one. Among those, the smallest distance wins and ties go to the lower
    /// index, exactly as in the global scan. When `2d` exceeds the lists' radius, a grid of
    /// segment boxes finds the candidates instead.
    pub fn project_near(&self, p: DVec2, hint: usize) -> Projection {
        let n = self.segment_count();
        if n == 0 {
            return self.project(p);
        }
        let hint = hint.min(n - 1);
        let start = self.nearest_of(p, hint.saturating_sub(1)..(hint + 2).min(n));
        // A hair of slack so that rounding never drops a segment that ties.
        let reach = 2.0 * start.distance_m * (1.0 + 1e-12) + 1e-9;
        let mut best = start;
        if reach <= Neighbours::RADIUS_M {
            let (segments, distances_m) = self.neighbours.of(start.segment);
            for (&k, &d) in segments.iter().zip(distances_m) {
                if d > reach {
                    break;
                }
                best.consider(self.distance_to(p, k as usize), k as usize);
            }
            return self.projection(p, best);
        }
        let bound = start.distance_m * (1.0 + 1e-12) + 1e-9;
        // Any segment whose box (grown by the bound) misses p is strictly farther than the
        // start, so it can neither win nor tie.
        let Some(cells) = self.grid.cells(p, bound, n) else {
            return self.project(p);
        };
        for j in cells.flatten() {
            let j = *j as usize;
            let (a, b) = (self.points_m[j], self.points_m[j + 1]);
            let (box_lo, box_hi) = (a.min(b) - bound, a.max(b) + bound);
            if p.x < box_lo.x || p.x > box_hi.x || p.y < box_lo.y || p.y > box_hi.y {
                continue;
            }
            best.consider(self.distance_to(p, j), j);
        }
        self.projection(p, best)
    }

    fn best_of(&self, p: DVec2, segments: std::ops::Range<usize>) -> Projection {
        let nearest = self.nearest_of(p, segments);
        self.projection(p, nearest)
    }

    /// The nearest of `segments` (the first on ties).
    fn nearest_of(&self, p: DVec2, segments: std::ops::Range<usize>) -> Nearest {
        let first = segments.start;
        let mut best = Nearest {
            distance_m: self.distance_to(p, first),
            segment: first,
        };
        for j in segments.skip(1) {
            let d = self.distance_to(p, j);
            if d < best.distance_m {
                best = Nearest {
                    distance_m: d,
                    segment: j,
                };
            }
        }
        best
    }

    /// Distance to segment `j`, as GEOS computes it.
    fn distance_to(&self, p: DVec2, j: usize) -> f64 {
        let [length2, length_m] = self.segment_sizes[j];
        geos_point_to_sized_segment(p, self.points_m[j], self.points_m[j + 1], length2, || {
            length_m
        })
    }

    /// The projection onto the nearest segment: the arc length of the closest point on it, as
    /// GEOS computes it (`LengthIndexOfPoint::segmentNearestMeasure`). Only the winner's is
    /// computed; the search compares distances alone.
    fn projection(&self, p: DVec2, nearest: Nearest) -> Projection {
        let j = nearest.segment;
        let (a, b) = (self.points_m[j], self.points_m[j + 1]);
        let fraction = geos_segment_fraction(p, a, b);
        Projection {
            s_m: self.arc_length_m[j] + self.segment_sizes[j][1] * fraction,
            segment: j,
            distance_m: nearest.distance_m,
        }
    }

    /// The least distance from the segment `a`–`b` to the polyline (0 where they cross),
    /// exactly: every polyline segment that can come nearer than the projection of the
    /// segment's midpoint (found from `hint`) is measured segment to segment.
    ///
    /// ```
    /// use glam::DVec2;
    /// use reward_studio::geom::polyline::Polyline;
    /// let square = Polyline::new(vec![
    ///     DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0),
    ///     DVec2::new(0.0, 1.0), DVec2::new(0.0, 0.0),
    /// ]);
    /// // A chord that passes the corner (1, 0) at 0.05·√2 while both ends are 0.5 away.
    /// let d = square.distance_to_segment_m(DVec2::new(0.6, -0.5), DVec2::new(1.5, 0.4), 0);
    /// assert!((d - 0.05 * 2f64.sqrt()).abs() < 1e-12);
    /// assert_eq!(square.distance_to_segment_m(DVec2::new(0.5, 0.5), DVec2::new(1.5, 0.5), 0), 0.0);
    /// ```
    pub fn distance_to_segment_m(&self, a: DVec2, b: DVec2, hint: usize) -> f64 {
        let n = self.segment_count();
        let mid = a.lerp(b, 0.5);
        if n == 0 {
            return geos_point_to_segment(self.points_m[0], a, b);
        }
        // Every point of a–b is within half its length of the midpoint.
        let bound = self.project_near(mid, hint).distance_m + 0.5 * a.distance(b) + 1e-9;
        let measure = |j: usize| {
            let (c, d) = (self.points_m[j], self.points_m[j + 1]);
            if segments_intersect(a, b, c, d) {
                return 0.0;
            }
            geos_point_to_segment(a, c, d)
                .min(geos_point_to_segment(b, c, d))
                .min(geos_point_to_segment(c, a, b))
                .min(geos_point_to_segment(d, a, b))
        };
        let Some(cells) = self.grid.cells(mid, bound, n) else {
            return (0..n).map(measure).fold(f64::INFINITY, f64::min);
        };
        let mut least = f64::INFINITY;
        for j in cells.flatten() {
            let j = *j as usize;
            let (c, d) = (self.points_m[j], self.points_m[j + 1]);
            let (box_lo, box_hi) = (c.min(d) - bound, c.max(d) + bound);
            if mid.x < box_lo.x || mid.x > box_hi.x || mid.y < box_lo.y || mid.y > box_hi.y {
                continue;
            }
            least = least.min(measure(j));
        }
        least
    }

    /// shapely's `interpolate`: the point at arc length `s_m`, clamped to `[0, L]`.
    pub fn interpolate(&self, s_m: f64) -> DVec2 {
        self.interpolate_near(s_m, 0)
    }

    /// [`Self::interpolate`], checking segment `hint` first (the segment a projection just
    /// returned) before searching the arc-length table: the same point either way.
    pub fn interpolate_near(&self, s_m: f64, hint: usize) -> DVec2 {
        self.interpolate_from(s_m, &mut { hint }, 0)
    }

    /// [`Self::interpolate`] for a run of calls at (mostly) increasing `s_m`: the segment is
    /// looked for from `hint` on, a few segments forward, before the arc-length table is
    /// bisected, and `hint` is set to the segment found. The same point either way (the
    /// segment with `arc[j] ≤ s < arc[j + 1]` is unique).
    ///
    /// ```
    /// use glam::DVec2;
    /// use reward_studio::geom::polyline::Polyline;
    /// let line = Polyline::new(vec![DVec2::ZERO, DVec2::X, DVec2::new(1.0, 1.0)]);
    /// let mut hint = 0;
    /// for s in [0.25, 0.5, 1.25, 1.75, 0.1] {
    ///     assert_eq!(line.interpolate_walking(s, &mut hint), line.interpolate(s));
    /// }
    /// assert_eq!(hint, 0);
    /// ```
    pub fn interpolate_walking(&self, s_m: f64, hint: &mut usize) -> DVec2 {
        self.interpolate_from(s_m, hint, 8)
    }

    /// The point at `s_m`, its segment looked for at `hint` and up to `max_walk` segments
    /// after it, then by bisection; `hint` is set to the segment found.
    fn interpolate_from(&self, s_m: f64, hint: &mut usize, max_walk: usize) -> DVec2 {
        let n = self.points_m.len();
        if n == 1 || s_m <= 0.0 || s_m.is_nan() {
            return self.points_m[0];
        }
        if s_m >= self.length_m() {
            return self.points_m[n - 1];
        }
        // GEOS (`LengthLocationMap::getLocationForward`) walks the segments in order and stops
        // at the first whose end lies strictly beyond s; s on a waypoint starts the next segment.
        // That segment j is the one with arc[j] ≤ s < arc[j + 1] (unique: arc is sorted).
        let arc = &self.arc_length_m;
        let mut j = (*hint).min(n - 2);
        if arc[j] <= s_m {
            let last = (j + max_walk).min(n - 2);
            while j < last && arc[j + 1] <= s_m {
                j += 1;
            }
        }
        if !(arc[j] <= s_m && s_m < arc[j + 1]) {
            // arc[0] = 0 ≤ s, so the partition point is ≥ 1; and arc[k] > s, so segment j has
            // length.
            j = arc.partition_point(|s| *s <= s_m) - 1;
        }
        *hint = j;
        self.point_on_segment(j, s_m)
    }

    /// The point at arc length `s_m` on segment `j` (which holds it).
    fn point_on_segment(&self, j: usize, s_m: f64) -> DVec2 {
        let (a, b) = (self.points_m[j], self.points_m[j + 1]);
        let frac = (s_m - self.arc_length_m[j]) / self.segment_sizes[j][1];
        if frac <= 0.0 {
            return a;
        }
        if frac >= 1.0 {
            return b;
        }
        DVec2::new((b.x - a.x) * frac + a.x, (b.y - a.y) * frac + a.y)
    }
}

/// The smaller distance wins; a tie goes to the lower segment index (the global scan's "first
/// strict minimum", whatever order the candidates come in).
/// The nearest segment found so far.
#[derive(Clone, Copy, Debug)]
struct Nearest {
    distance_m: f64,
    segment: usize,
}

impl Nearest {
    /// Keep segment `j` at `distance_m` if it is nearer, or as near with a lower index (the
    /// global scan's first strict minimum).
    fn consider(&mut self, distance_m: f64, j: usize) {
        if distance_m < self.distance_m || (distance_m == self.distance_m && j < self.segment) {
            *self = Self {
                distance_m,
                segment: j,
            };
        }
    }
}

/// `dx² + dy²` of the segment a–b, in GEOS's order of operations.
fn squared_length(a: DVec2, b: DVec2) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    dx * dx + dy * dy
}

/// GEOS `Distance::pointToSegment`.
fn geos_point_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let length2 = squared_length(a, b);
    geos_point_to_sized_segment(p, a, b, length2, || length2.sqrt())
}

/// [`geos_point_to_segment`] given the segment's `dx² + dy²` and (asked only when needed) its
/// square root.
#[inline]
fn geos_point_to_sized_segment(
    p: DVec2,
    a: DVec2,
    b: DVec2,
    length2: f64,
    length_m: impl FnOnce() -> f64,
) -> f64 {
    if a == b {
        return p.distance(a);
    }
    let r = ((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / length2;
    if r <= 0.0 {
        return p.distance(a);
    }
    if r >= 1.0 {
        return p.distance(b);
    }
    let s = ((a.y - p.y) * (b.x - a.x) - (a.x - p.x) * (b.y - a.y)) / length2;
    s.abs() * length_m()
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

/// `[prev, next]` around the fraction `f` of a [`Polyline::vertex_fractions`] table:
/// `next = bisect_right(fractions, f)`, `prev = next − 1`, wrapping −1 → N−1 and N → 0
/// (DEEPRACER.md §3, the same rule for the centre line's waypoints and for a lane's vertices).
///
/// ```
/// use reward_studio::geom::polyline::bracketing;
/// let fractions = [0.0, 0.25, 0.5, 1.0];
/// assert_eq!(bracketing(&fractions, 0.0), [0, 1]);
/// assert_eq!(bracketing(&fractions, 0.3), [1, 2]);
/// assert_eq!(bracketing(&fractions, 1.0), [3, 0]);
/// ```
pub fn bracketing(fractions: &[f64], f: f64) -> [usize; 2] {
    let n_points = fractions.len();
    let next = fractions.partition_point(|x| *x <= f);
    let prev = if next == 0 { n_points - 1 } else { next - 1 };
    [prev, if next == n_points { 0 } else { next }]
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
