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
    let n = loop_len(waypoints);
    if n < 3 {
        return 0.0;
    }
    (0..n)
        .map(|i| curvature_at_waypoint(waypoints, i, window))
        .sum::<f64>()
        / n as f64
}

/// Mean |κ| over the waypoints `i − h … i + h` (for the adaptive γ over a window around the car).
pub fn mean_curvature_around(
    waypoints: &[DVec2],
    i: usize,
    half_width: usize,
    window: usize,
) -> f64 {
    let n = loop_len(waypoints);
    if n < 3 {
        return 0.0;
    }
    let h = half_width.min(n / 2);
    let count = 2 * h + 1;
    (0..count)
        .map(|k| curvature_at_waypoint(waypoints, (i % n + n - h + k) % n, window))
        .sum::<f64>()
        / count as f64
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
