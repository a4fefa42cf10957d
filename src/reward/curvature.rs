//! Curvature as a reward function can compute it inside DeepRacer: from nothing but
//! `params["waypoints"]` and `params["closest_waypoints"]`, so that the Python export can
//! reproduce it exactly.
//!
//! Estimator: the **windowed Menger curvature at the next waypoint** — the circle through the
//! waypoints `w` indices before and after `i = closest_waypoints[1]`, indices taken modulo the
//! loop (the closing copy excluded when the last waypoint repeats the first). Unlike
//! [`crate::track::Track::curvature_per_waypoint`] it does not skip duplicated waypoints
//! (a coincident pair gives κ = 0 there), which keeps the Python a few plain lines.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::reward::curvature::curvature_at_waypoint;
//! // A regular 12-gon of radius 2 (closed): κ = 1/R for any window that stays on the circle.
//! let mut ring: Vec<DVec2> = (0..12)
//!     .map(|k| { let a = k as f64 * std::f64::consts::TAU / 12.0; DVec2::new(2.0 * a.cos(), 2.0 * a.sin()) })
//!     .collect();
//! ring.push(ring[0]);
//! assert!((curvature_at_waypoint(&ring, 0, 1) - 0.5).abs() < 1e-12);
//! assert!((curvature_at_waypoint(&ring, 11, 2) - 0.5).abs() < 1e-12);
//! ```

use std::sync::Arc;

use glam::DVec2;

use crate::geom::segment::menger_curvature;

/// |κ| (1/m) at waypoint `i` with window `w` (≥ 1). 0 for fewer than three distinct points.
pub fn curvature_at_waypoint(waypoints: &[DVec2], i: usize, window: usize) -> f64 {
    let n = loop_len(waypoints);
    if n < 3 {
        return 0.0;
    }
    let w = window.max(1) % n;
    let i = i % n;
    let a = (i + n - w) % n;
    let c = (i + w) % n;
    menger_curvature(waypoints[a], waypoints[i], waypoints[c]).map_or(0.0, f64::abs)
}

/// Mean |κ| over every waypoint of the loop (for the adaptive γ over the track).
pub fn mean_curvature(waypoints: &[DVec2], window: usize) -> f64 {
    mean_over_loop(loop_len(waypoints), |i| {
        curvature_at_waypoint(waypoints, i, window)
    })
}

/// The mean of `kappa_at` over the loop's indices `0 … n − 1`, summed in that order.
fn mean_over_loop(n: usize, kappa_at: impl FnMut(usize) -> f64) -> f64 {
    if n < 3 {
        return 0.0;
    }
    (0..n).map(kappa_at).sum::<f64>() / n as f64
}

/// Mean |κ| over the waypoints `i − h … i + h` (for the adaptive γ over a window around the car).
pub fn mean_curvature_around(
    waypoints: &[DVec2],
    i: usize,
    half_width: usize,
    window: usize,
) -> f64 {
    mean_around(loop_len(waypoints), i, half_width, |j| {
        curvature_at_waypoint(waypoints, j, window)
    })
}

/// The mean of `kappa_at` over the loop's indices `i − h … i + h`, summed in that order.
fn mean_around(
    n: usize,
    i: usize,
    half_width: usize,
    mut kappa_at: impl FnMut(usize) -> f64,
) -> f64 {
    if n < 3 {
        return 0.0;
    }
    let h = half_width.min(n / 2);
    let count = 2 * h + 1;
    (0..count)
        .map(|k| kappa_at((i % n + n - h + k) % n))
        .sum::<f64>()
        / count as f64
}

/// [`curvature_at_waypoint`], [`mean_curvature`] and [`mean_curvature_around`] for calls that share one waypoint
/// list (a params builder shares one per episode): each waypoint's κ is computed once, the
/// first time a call needs it, and the answers are those of the functions, bit for bit.
///
/// ```
/// use std::sync::Arc;
/// use glam::DVec2;
/// use reward_studio::reward::curvature::{CurvatureCache, curvature_at_waypoint};
/// let w: Arc<[DVec2]> = [(0.0, 0.0), (1.0, 0.0), (2.0, 1.0), (1.0, 2.0), (0.0, 1.0)]
///     .map(|(x, y)| DVec2::new(x, y)).into();
/// let mut cache = CurvatureCache::default();
/// assert_eq!(cache.at(&w, 2, 1), curvature_at_waypoint(&w, 2, 1));
/// ```
#[derive(Clone, Debug, Default)]
pub struct CurvatureCache {
    waypoints: Option<Arc<[DVec2]>>,
    window: usize,
    /// NaN where not computed yet.
    per_m: Vec<f64>,
    /// The whole loop's mean, once asked for.
    mean_per_m: Option<f64>,
}

impl CurvatureCache {
    /// `curvature_at_waypoint(waypoints, i, window)`.
    pub fn at(&mut self, waypoints: &Arc<[DVec2]>, i: usize, window: usize) -> f64 {
        if i >= waypoints.len() {
            return curvature_at_waypoint(waypoints, i, window);
        }
        self.bind(waypoints, window);
        self.lookup(i)
    }

    /// `mean_curvature_around(waypoints, i, half_width, window)`.
    pub fn mean_around(
        &mut self,
        waypoints: &Arc<[DVec2]>,
        i: usize,
        half_width: usize,
        window: usize,
    ) -> f64 {
        self.bind(waypoints, window);
        mean_around(loop_len(waypoints), i, half_width, |j| self.lookup(j))
    }

    /// `mean_curvature(waypoints, window)`.
    pub fn mean(&mut self, waypoints: &Arc<[DVec2]>, window: usize) -> f64 {
        self.bind(waypoints, window);
        if let Some(mean_per_m) = self.mean_per_m {
            return mean_per_m;
        }
        let mean_per_m = mean_over_loop(loop_len(waypoints), |i| self.lookup(i));
        self.mean_per_m = Some(mean_per_m);
        mean_per_m
    }

    /// Start over when the list (by pointer) or the window is another one.
    fn bind(&mut self, waypoints: &Arc<[DVec2]>, window: usize) {
        let same = self.window == window
            && self
                .waypoints
                .as_ref()
                .is_some_and(|w| Arc::ptr_eq(w, waypoints));
        if !same {
            self.waypoints = Some(waypoints.clone());
            self.window = window;
            self.per_m.clear();
            self.per_m.resize(waypoints.len(), f64::NAN);
            self.mean_per_m = None;
        }
    }

    /// κ at `i` (< the bound list's length).
    fn lookup(&mut self, i: usize) -> f64 {
        let cached = self.per_m[i];
        if !cached.is_nan() {
            return cached;
        }
        let waypoints = self.waypoints.as_deref().expect("bound before a lookup");
        let kappa = curvature_at_waypoint(waypoints, i, self.window);
        self.per_m[i] = kappa;
        kappa
    }
}

/// Points of the loop: N − 1 when the last waypoint repeats the first.
fn loop_len(waypoints: &[DVec2]) -> usize {
    let n = waypoints.len();
    if n >= 2 && waypoints[0] == waypoints[n - 1] {
        n - 1
    } else {
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_and_degenerate() {
        let line: Vec<DVec2> = (0..6).map(|k| DVec2::new(k as f64, 0.0)).collect();
        assert_eq!(curvature_at_waypoint(&line, 2, 1), 0.0);
        assert_eq!(curvature_at_waypoint(&line[..2], 0, 1), 0.0);
        let dup = [DVec2::ZERO, DVec2::ZERO, DVec2::X, DVec2::Y];
        assert_eq!(curvature_at_waypoint(&dup, 1, 1), 0.0);
    }

    #[test]
    fn the_cache_answers_what_the_functions_answer_whatever_list_and_window_come() {
        use crate::track::catalog;
        let lists: Vec<Arc<[DVec2]>> = ["reinvent_base", "2022_april_pro_ccw"]
            .iter()
            .map(|stem| {
                catalog::find(stem)
                    .unwrap()
                    .load()
                    .unwrap()
                    .waypoints_m()
                    .into()
            })
            .collect();
        // Equal points in another list (as each episode's params builder makes).
        let copy: Arc<[DVec2]> = lists[0].to_vec().into();
        let mut cache = CurvatureCache::default();
        let mut state = 7_u64;
        for k in 0..5000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let w = [&lists[0], &lists[1], &copy][(state >> 33) as usize % 3];
            let i = (state >> 40) as usize % (w.len() + 2);
            let window = 1 + (k / 700) % 4;
            let h = (state >> 20) as usize % 6;
            assert_eq!(
                cache.at(w, i, window).to_bits(),
                curvature_at_waypoint(w, i, window).to_bits(),
                "at {i}, window {window}"
            );
            assert_eq!(
                cache.mean(w, window).to_bits(),
                mean_curvature(w, window).to_bits(),
                "mean, window {window}"
            );
            assert_eq!(
                cache.mean_around(w, i, h, window).to_bits(),
                mean_curvature_around(w, i, h, window).to_bits(),
                "around {i} ± {h}, window {window}"
            );
        }
    }

    #[test]
    fn window_mean_of_a_circle_is_its_curvature() {
        let mut ring: Vec<DVec2> = (0..20)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 20.0;
                DVec2::new(4.0 * a.cos(), 4.0 * a.sin())
            })
            .collect();
        ring.push(ring[0]);
        assert!((mean_curvature(&ring, 1) - 0.25).abs() < 1e-12);
        assert!((mean_curvature_around(&ring, 3, 4, 2) - 0.25).abs() < 1e-12);
    }
}
