//! Point-in-polygon tests for the road (the outer border with the inner border as a hole), with
//! shapely's strict `contains`: a point on a boundary is not inside.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::geom::polygon::RingWithHole;
//! let square = |r: f64| vec![DVec2::new(-r, -r), DVec2::new(r, -r), DVec2::new(r, r), DVec2::new(-r, r)];
//! let road = RingWithHole::new(square(2.0), square(1.0));
//! assert!(road.contains(DVec2::new(1.5, 0.0)));
//! assert!(!road.contains(DVec2::new(0.0, 0.0))); // in the hole
//! assert!(!road.contains(DVec2::new(2.0, 0.0))); // on the boundary
//! ```

use glam::DVec2;

/// A polygon shell with one hole. Rings may repeat their first point at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct RingWithHole {
    shell: IndexedRing,
    hole: IndexedRing,
    cells: CellMap,
}

impl RingWithHole {
    pub fn new(shell: Vec<DVec2>, hole: Vec<DVec2>) -> Self {
        let shell = IndexedRing::new(shell);
        let hole = IndexedRing::new(hole);
        let cells = CellMap::new(&shell, &hole);
        Self { shell, hole, cells }
    }

    /// Strictly inside the shell and strictly outside the hole (boundaries excluded).
    pub fn contains(&self, p: DVec2) -> bool {
        match self.cells.get(p) {
            Some(Cell::Inside) => true,
            Some(Cell::Outside) => false,
            _ => self.contains_exactly(p),
        }
    }

    /// The ray-casting test itself (what the cell map answers for cells far from the borders).
    fn contains_exactly(&self, p: DVec2) -> bool {
        self.shell.location(p) == Location::Inside && self.hole.location(p) == Location::Outside
    }
}

/// What a cell of the [`CellMap`] knows about its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cell {
    Inside,
    Outside,
    /// A border passes through or next to the cell: ask the rings.
    Border,
}

/// A raster over the road's bounding box. Every cell within one cell of a border edge is
/// [`Cell::Border`]; every other cell holds no boundary point and lies ≥ 7/8 of a cell from
/// every edge, so all its points share one location — that of its centre, computed with the
/// exact test (once per run of such cells along a row: a run is connected and border-free).
/// A wheel far from the borders is then one lookup, and the answer is that of the exact test.
#[derive(Clone, Debug, PartialEq)]
struct CellMap {
    origin_m: DVec2,
    cell_m: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Cell>,
}

impl CellMap {
    const MAX_CELLS_PER_AXIS: usize = 512;
    const MIN_CELL_M: f64 = 0.04;

    fn new(shell: &IndexedRing, hole: &IndexedRing) -> Self {
        let (lo, hi) = shell.ring.iter().chain(&hole.ring).fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        if !(lo.is_finite() && hi.is_finite()) {
            return Self {
                origin_m: DVec2::ZERO,
                cell_m: 1.0,
                cols: 0,
                rows: 0,
                cells: Vec::new(),
            };
        }
        let extent = hi - lo;
        let cell_m = (extent.max_element() / Self::MAX_CELLS_PER_AXIS as f64).max(Self::MIN_CELL_M);
        let cols = (extent.x / cell_m).floor() as usize + 1;
        let rows = (extent.y / cell_m).floor() as usize + 1;
        let mut map = Self {
            origin_m: lo,
            cell_m,
            cols,
            rows,
            cells: vec![Cell::Outside; cols * rows],
        };
        // Mark the cells around samples at most 1/8 cell apart along every edge: a point of an
        // edge lies in the cell of a sample or in one of its eight neighbours.
        for ring in [&shell.ring, &hole.ring] {
            let n = ring.len();
            for i in 0..n {
                let (a, b) = (ring[i], ring[(i + 1) % n]);
                let samples = (a.distance(b) / (cell_m / 8.0)).ceil() as usize + 1;
                for k in 0..=samples {
                    let (c, r) = map.cell_of(a.lerp(b, k as f64 / samples as f64));
                    for rr in r.saturating_sub(1)..=(r + 1).min(rows - 1) {
                        for cc in c.saturating_sub(1)..=(c + 1).min(cols - 1) {
                            map.cells[rr * cols + cc] = Cell::Border;
                        }
                    }
                }
            }
        }
        let road = |p: DVec2| {
            shell.location(p) == Location::Inside && hole.location(p) == Location::Outside
        };
        for r in 0..rows {
            let mut run_value: Option<Cell> = None;
            for c in 0..cols {
                let cell = &mut map.cells[r * cols + c];
                if *cell == Cell::Border {
                    run_value = None;
                    continue;
                }
                let value = *run_value.get_or_insert_with(|| {
                    let centre = lo + DVec2::new(c as f64 + 0.5, r as f64 + 0.5) * cell_m;
                    if road(centre) {
                        Cell::Inside
                    } else {
                        Cell::Outside
                    }
                });
                *cell = value;
            }
        }
        map
    }

    /// The cell holding `p`, if `p` lies in the raster.
    fn cell_of(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin_m) / self.cell_m;
        let clamp = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        (clamp(q.x, self.cols), clamp(q.y, self.rows))
    }

    /// The cell's answer; `None` outside the raster (or for NaN).
    fn get(&self, p: DVec2) -> Option<Cell> {
        let q = (p - self.origin_m) / self.cell_m;
        if !(q.x >= 0.0 && q.y >= 0.0 && q.x < self.cols as f64 && q.y < self.rows as f64) {
            return None;
        }
        Some(self.cells[q.y as usize * self.cols + q.x as usize])
    }
}

/// A ring with its edges bucketed by horizontal slabs: a query visits only the edges whose
/// y-range overlaps the slab of the point. Every edge that can change the answer (one whose
/// closed y-range holds p.y) is in that slab, and the per-edge arithmetic is that of
/// [`ring_location`], so the result is identical to the full scan.
#[derive(Clone, Debug, PartialEq)]
struct IndexedRing {
    ring: Vec<DVec2>,
    y0: f64,
    /// The ring's highest y (exactly, not y0 + slabs·height).
    y1: f64,
    slab_height: f64,
    /// Slab k's edges are `edges[offsets[k]..offsets[k + 1]]` (edge i runs from point i).
    offsets: Vec<u32>,
    edges: Vec<u32>,
}

impl IndexedRing {
    fn new(ring: Vec<DVec2>) -> Self {
        let n = ring.len();
        let (y_lo, y_hi) = ring
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            });
        let slabs = (n / 2).clamp(1, 1024);
        let span = y_hi - y_lo;
        let slab_height = if span > 0.0 && span.is_finite() {
            span / slabs as f64
        } else {
            1.0
        };
        let slab_of =
            |y: f64| (((y - y_lo) / slab_height).floor().max(0.0) as usize).min(slabs - 1);
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); slabs];
        if n >= 3 && y_lo.is_finite() {
            for i in 0..n {
                let (a, b) = (ring[i], ring[(i + 1) % n]);
                for bucket in &mut buckets[slab_of(a.y.min(b.y))..=slab_of(a.y.max(b.y))] {
                    bucket.push(i as u32);
                }
            }
        }
        let mut offsets = Vec::with_capacity(slabs + 1);
        let mut edges = Vec::new();
        offsets.push(0);
        for bucket in buckets {
            edges.extend(bucket);
            offsets.push(edges.len() as u32);
        }
        Self {
            ring,
            y0: y_lo,
            y1: y_hi,
            slab_height,
            offsets,
            edges,
        }
    }

    fn location(&self, p: DVec2) -> Location {
        let n = self.ring.len();
        let slabs = self.offsets.len() - 1;
        // Outside the ring's y-range (or NaN) no edge can cross the ray or hold the point.
        if n < 3 || !(p.y >= self.y0 && p.y <= self.y1) {
            return Location::Outside;
        }
        let k = (((p.y - self.y0) / self.slab_height).floor().max(0.0) as usize).min(slabs - 1);
        let edges = &self.edges[self.offsets[k] as usize..self.offsets[k + 1] as usize];
        let mut inside = false;
        for &i in edges {
            let i = i as usize;
            match edge_test(self.ring[i], self.ring[(i + 1) % n], p) {
                EdgeTest::Boundary => return Location::Boundary,
                EdgeTest::Crosses => inside = !inside,
                EdgeTest::Misses => {}
            }
        }
        if inside {
            Location::Inside
        } else {
            Location::Outside
        }
    }
}

enum EdgeTest {
    Boundary,
    Crosses,
    Misses,
}

/// One edge against the point: on it, crossing the horizontal ray to its right (half-open in
/// y), or neither.
fn edge_test(a: DVec2, b: DVec2, p: DVec2) -> EdgeTest {
    if a == b {
        return EdgeTest::Misses;
    }
    let cross = (b - a).perp_dot(p - a);
    if cross == 0.0
        && p.x >= a.x.min(b.x)
        && p.x <= a.x.max(b.x)
        && p.y >= a.y.min(b.y)
        && p.y <= a.y.max(b.y)
    {
        return EdgeTest::Boundary;
    }
    if (a.y > p.y) != (b.y > p.y) {
        let x_at = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
        if p.x < x_at {
            return EdgeTest::Crosses;
        }
    }
    EdgeTest::Misses
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Location {
    Inside,
    Boundary,
    Outside,
}

#[cfg(test)]
/// Where `p` lies relative to a closed ring: crossing-number test over every edge, with exact
/// on-segment detection so that boundary points are reported as such (the reference the index is
/// tested against).
fn ring_location(ring: &[DVec2], p: DVec2) -> Location {
    let n = ring.len();
    if n < 3 {
        return Location::Outside;
    }
    let mut inside = false;
    for i in 0..n {
        match edge_test(ring[i], ring[(i + 1) % n], p) {
            EdgeTest::Boundary => return Location::Boundary,
            EdgeTest::Crosses => inside = !inside,
            EdgeTest::Misses => {}
        }
    }
    if inside {
        Location::Inside
    } else {
        Location::Outside
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concave_ring() {
        // An L shape.
        let ring = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
            DVec2::new(0.0, 0.0),
        ];
        assert_eq!(ring_location(&ring, DVec2::new(0.5, 1.5)), Location::Inside);
        assert_eq!(
            ring_location(&ring, DVec2::new(1.5, 1.5)),
            Location::Outside
        );
        assert_eq!(
            ring_location(&ring, DVec2::new(1.5, 1.0)),
            Location::Boundary
        );
        assert_eq!(
            ring_location(&ring, DVec2::new(0.0, 0.0)),
            Location::Boundary
        );
        // A ray through a vertex is counted once.
        assert_eq!(ring_location(&ring, DVec2::new(0.5, 1.0)), Location::Inside);
    }

    #[test]
    fn the_slab_index_agrees_with_the_full_scan() {
        // Every official track's borders, at points on a grid over the track and on every
        // border vertex and edge midpoint (boundary cases).
        for entry in crate::track::catalog::entries() {
            let track = entry.load().unwrap();
            for ring in [track.outer_border_m(), track.inner_border_m()] {
                let indexed = IndexedRing::new(ring.to_vec());
                let (lo, hi) = track.bounds_m();
                let mut points: Vec<DVec2> = Vec::new();
                for i in 0..=40 {
                    for j in 0..=40 {
                        points.push(DVec2::new(
                            lo.x - 0.5 + (hi.x - lo.x + 1.0) * i as f64 / 40.0,
                            lo.y - 0.5 + (hi.y - lo.y + 1.0) * j as f64 / 40.0,
                        ));
                    }
                }
                for w in ring.windows(2) {
                    points.push(w[0]);
                    points.push((w[0] + w[1]) * 0.5);
                }
                for p in points {
                    assert_eq!(
                        indexed.location(p),
                        ring_location(ring, p),
                        "{} {p}",
                        entry.file_stem
                    );
                }
            }
        }
    }

    #[test]
    fn the_cell_map_agrees_with_the_ray_casting_test() {
        // Every official track's road: random points over it, points just either side of the
        // band of border cells around every edge, and every border vertex and edge midpoint.
        let mut fast = 0usize;
        let mut rng = crate::util::rng::SplitMix64::new(7);
        for entry in crate::track::catalog::entries() {
            let track = entry.load().unwrap();
            let road = RingWithHole::new(
                track.outer_border_m().to_vec(),
                track.inner_border_m().to_vec(),
            );
            let (lo, hi) = track.bounds_m();
            let cell_m = road.cells.cell_m;
            let mut points: Vec<DVec2> = (0..20_000)
                .map(|_| {
                    DVec2::new(
                        rng.uniform(lo.x - 0.3, hi.x + 0.3),
                        rng.uniform(lo.y - 0.3, hi.y + 0.3),
                    )
                })
                .collect();
            for ring in [track.outer_border_m(), track.inner_border_m()] {
                for w in ring.windows(2) {
                    let mid = (w[0] + w[1]) * 0.5;
                    let normal = (w[1] - w[0]).normalize_or_zero().perp();
                    points.push(w[0]);
                    points.push(mid);
                    for k in [-2.5, -1.6, -1.1, -0.9, -0.5, 0.5, 0.9, 1.1, 1.6, 2.5] {
                        points.push(mid + normal * k * cell_m);
                    }
                }
            }
            for p in points {
                assert_eq!(
                    road.contains(p),
                    road.contains_exactly(p),
                    "{} {p}",
                    entry.file_stem
                );
                fast += usize::from(matches!(
                    road.cells.get(p),
                    Some(Cell::Inside | Cell::Outside)
                ));
            }
        }
        // The map answers most points by itself.
        assert!(fast > 91 * 15_000, "{fast}");
    }
}
