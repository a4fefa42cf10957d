//! Rémi Coulom's K1999 line (the path optimiser of his TORCS robot, 1999; the community's
//! DeepRacer race-line notebooks are a simplified copy): every point moves across the road
//! until the curvature there is the mean of its neighbours', so that curvature varies
//! linearly along the line; points that would leave the road stop at its edge.
//!
//! As in K1999's `Optimize`: sweeps at a stride of 64 sections, then 32, … 1 (the coarse
//! strides carry a change round the lap in few sweeps; `100·√stride` sweeps each), the
//! sections between two strided points placed between them after each stride
//! (`StepInterpolate`: curvature interpolated linearly). A point is placed
//! (`AdjustRadius`) on the chord of its two neighbours, where its curvature is zero, then
//! moved by one Newton step with a finite-difference slope (curvature is nearly linear in
//! the offset there), then held to its section's bounds. Here the points move along our
//! [`Corridor`]'s sections, whose bounds already keep the margin; K1999's extra "security"
//! for the chord's sagitta is left to the line module's clearance check.
//!
//! ```
//! use reward_studio::raceline::{corridor::Corridor, k1999, default_margin_m};
//! use reward_studio::track::catalog;
//! let track = catalog::find("reInvent2019_track_ccw").unwrap().load().unwrap();
//! let corridor = Corridor::new(&track, 0.15, default_margin_m()).unwrap();
//! let t = k1999::smooth(&corridor, &corridor.centre_t, &corridor.lo, &corridor.hi, 64);
//! assert!((0..corridor.len()).all(|i| corridor.lo[i] <= t[i] && t[i] <= corridor.hi[i]));
//! ```

use glam::DVec2;

use crate::geom::segment::menger_curvature;

use super::corridor::Corridor;

/// The step of the finite-difference slope, in section lengths (K1999's `dLane`).
const SLOPE_STEP: f64 = 1e-4;
/// Sweeps at stride `s`: `SWEEPS_PER_ROOT_STRIDE·√s`, as K1999 does.
const SWEEPS_PER_ROOT_STRIDE: f64 = 100.0;
/// A stride's sweeps stop early once no point moves by more than this in a sweep (K1999
/// runs them all).
const SETTLED_M: f64 = 1e-5;
/// The coarsest stride, K1999's.
pub const MAX_STRIDE: usize = 64;
/// Sweeps at stride 1 after each tightening of the bounds (the clearance check's rounds).
pub const RESWEEPS: usize = 100;

/// The K1999 offsets of `corridor`'s sections from `start`, each within `[lo, hi]`, with
/// sweeps at strides from `max_stride` (rounded down to a power of two, and to at most an
/// eighth of the sections) down to 1.
pub fn smooth(
    corridor: &Corridor,
    start: &[f64],
    lo: &[f64],
    hi: &[f64],
    max_stride: usize,
) -> Vec<f64> {
    let n = corridor.len();
    let mut line = Line::new(corridor, start, lo, hi);
    let top = max_stride.clamp(1, (n / 8).max(1));
    let mut stride = 1usize << (usize::BITS - 1 - top.leading_zeros());
    loop {
        let sweeps = (SWEEPS_PER_ROOT_STRIDE * (stride as f64).sqrt()).round() as usize;
        for _ in 0..sweeps {
            if line.sweep(stride) < SETTLED_M {
                break;
            }
        }
        line.interpolate(stride);
        if stride == 1 {
            break;
        }
        stride /= 2;
    }
    line.t
}

/// More sweeps at stride 1 from `t` (after the bounds were tightened).
pub fn resmooth(corridor: &Corridor, t: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    let mut line = Line::new(corridor, t, lo, hi);
    for _ in 0..RESWEEPS {
        if line.sweep(1) < SETTLED_M {
            break;
        }
    }
    line.t
}

/// The line being smoothed: each section's offset and point.
struct Line<'a> {
    corridor: &'a Corridor,
    lo: &'a [f64],
    hi: &'a [f64],
    t: Vec<f64>,
    p: Vec<DVec2>,
}

impl<'a> Line<'a> {
    /// The line through offsets `t`, each held to `[lo, hi]`.
    fn new(corridor: &'a Corridor, t: &[f64], lo: &'a [f64], hi: &'a [f64]) -> Self {
        let t: Vec<f64> = (0..corridor.len())
            .map(|i| t[i].clamp(lo[i], hi[i]))
            .collect();
        Self {
            p: corridor.points(&t),
            corridor,
            lo,
            hi,
            t,
        }
    }

    /// The strided points: 0, s, 2s, … while a whole stride is left before the lap closes.
    fn strided(&self, stride: usize) -> Vec<usize> {
        let n = self.t.len();
        (0..n)
            .step_by(stride)
            .filter(|i| i + stride <= n || *i == 0)
            .collect()
    }

    /// One Gauss–Seidel sweep over the strided points: each gets the length-weighted mean of
    /// its strided neighbours' curvatures. The farthest a point moved.
    fn sweep(&mut self, stride: usize) -> f64 {
        let at = self.strided(stride);
        let m = at.len();
        if m < 5 {
            return 0.0;
        }
        let mut moved_m: f64 = 0.0;
        for k in 0..m {
            let [pp, p, i, q, qq] = [m - 2, m - 1, 0, 1, 2].map(|d| at[(k + d) % m]);
            let before = curvature(self.p[pp], self.p[p], self.p[i]);
            let after = curvature(self.p[i], self.p[q], self.p[qq]);
            let (l_before, l_after) =
                (self.p[i].distance(self.p[p]), self.p[i].distance(self.p[q]));
            let target = if l_before + l_after > 0.0 {
                (l_after * before + l_before * after) / (l_before + l_after)
            } else {
                0.0
            };
            let was = self.p[i];
            self.adjust(p, i, q, target);
            moved_m = moved_m.max(was.distance(self.p[i]));
        }
        moved_m
    }

    /// The sections between strided points, placed between them with curvature interpolated
    /// linearly from one strided point's to the next's.
    fn interpolate(&mut self, stride: usize) {
        if stride == 1 {
            return;
        }
        let n = self.t.len();
        let at = self.strided(stride);
        let m = at.len();
        if m < 3 {
            return;
        }
        for k in 0..m {
            let [p, a, b, q] = [m - 1, 0, 1, 2].map(|d| at[(k + d) % m]);
            let from = curvature(self.p[p], self.p[a], self.p[b]);
            let to = curvature(self.p[a], self.p[b], self.p[q]);
            let gap = (b + n - a) % n;
            for j in 1..gap {
                let x = j as f64 / gap as f64;
                self.adjust(a, (a + j) % n, b, x * to + (1.0 - x) * from);
            }
        }
    }

    /// Section `i` placed between points `prev` and `next` with curvature `target` there.
    fn adjust(&mut self, prev: usize, i: usize, next: usize, target: f64) {
        let c = self.corridor;
        let (a, b) = (self.p[prev], self.p[next]);
        let (base, across) = (c.inner_m[i], c.across_m[i]);
        let chord = b - a;
        let facing = chord.perp_dot(across);
        // Where the section crosses the chord (zero curvature), or where it is now.
        let mut t = if facing.abs() > 1e-12 {
            (chord.perp_dot(a - base) / facing).clamp(-0.2, 1.2)
        } else {
            self.t[i]
        };
        let here = curvature(a, base + across * t, b);
        let slope = (curvature(a, base + across * (t + SLOPE_STEP), b) - here) / SLOPE_STEP;
        if slope.abs() > 1e-9 {
            t += (target - here) / slope;
        }
        let t = t.clamp(self.lo[i], self.hi[i]);
        if t.is_finite() {
            self.t[i] = t;
            self.p[i] = base + across * t;
        }
    }
}

/// The signed curvature through three points (0 where two coincide).
fn curvature(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    menger_curvature(a, b, c).unwrap_or(0.0)
}
