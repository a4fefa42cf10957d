//! Closed centripetal Catmull-Rom splines: a smooth loop through hand-placed points.
//!
//! Centripetal parametrisation (knot step `|Pᵢ₊₁ − Pᵢ|^½`, Yuksel et al. 2011) never forms a
//! cusp or a self-loop inside one segment, however unevenly the points are spaced, which is
//! what a hand-drawn track needs.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::geom::spline::closed_catmull_rom;
//! let square = [DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0), DVec2::new(4.0, 4.0), DVec2::new(0.0, 4.0)];
//! let curve = closed_catmull_rom(&square, 16).unwrap();
//! // The curve passes through every control point, starting at the first.
//! assert_eq!(curve.points_m[0], square[0]);
//! assert!(curve.points_m[16].distance(square[1]) < 1e-12);
//! assert_eq!(curve.points_m.len(), 4 * 16);
//! ```

use glam::DVec2;

/// A sampled closed spline: `samples_per_segment` points per control segment, not repeating
/// the first at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledCurve {
    pub points_m: Vec<DVec2>,
    /// For each sample, the control segment it lies on and how far along it (0 ≤ u < 1, in the
    /// spline's own parameter).
    pub segment: Vec<(usize, f64)>,
}

/// Control points closer than this are one point (the knot step would be zero).
pub const MIN_CONTROL_SPACING_M: f64 = 1e-6;

/// The closed centripetal Catmull-Rom curve through `controls`, sampled evenly in each
/// segment's parameter. `None` for fewer than three points, a non-finite point, or two
/// consecutive points (cyclically) closer than [`MIN_CONTROL_SPACING_M`].
pub fn closed_catmull_rom(controls: &[DVec2], samples_per_segment: usize) -> Option<SampledCurve> {
    let n = controls.len();
    if n < 3 || samples_per_segment == 0 || controls.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let at = |i: usize| controls[i % n];
    if (0..n).any(|i| at(i).distance(at(i + 1)) < MIN_CONTROL_SPACING_M) {
        return None;
    }
    let mut points_m = Vec::with_capacity(n * samples_per_segment);
    let mut segment = Vec::with_capacity(n * samples_per_segment);
    for i in 0..n {
        let p = [at(i + n - 1), at(i), at(i + 1), at(i + 2)];
        for k in 0..samples_per_segment {
            let u = k as f64 / samples_per_segment as f64;
            points_m.push(segment_point(p, u));
            segment.push((i, u));
        }
    }
    Some(SampledCurve { points_m, segment })
}

/// The point at `u ∈ [0, 1]` of the segment from `p[1]` to `p[2]` (Barry–Goldman's pyramid).
fn segment_point(p: [DVec2; 4], u: f64) -> DVec2 {
    let knot = |a: DVec2, b: DVec2| a.distance(b).sqrt();
    let t0 = 0.0;
    let t1 = t0 + knot(p[0], p[1]);
    let t2 = t1 + knot(p[1], p[2]);
    let t3 = t2 + knot(p[2], p[3]);
    let t = t1 + u * (t2 - t1);
    if u == 0.0 {
        return p[1];
    }
    let mix = |a: DVec2, b: DVec2, ta: f64, tb: f64| {
        a * ((tb - t) / (tb - ta)) + b * ((t - ta) / (tb - ta))
    };
    let a1 = mix(p[0], p[1], t0, t1);
    let a2 = mix(p[1], p[2], t1, t2);
    let a3 = mix(p[2], p[3], t2, t3);
    let b1 = mix(a1, a2, t0, t2);
    let b2 = mix(a2, a3, t1, t3);
    mix(b1, b2, t1, t2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_its_controls_and_stays_near_a_circle() {
        // Eight points on a circle of radius 3: the spline stays within 1 % of the circle.
        let controls: Vec<DVec2> = (0..8)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 8.0;
                DVec2::new(3.0 * a.cos(), 3.0 * a.sin())
            })
            .collect();
        let curve = closed_catmull_rom(&controls, 10).unwrap();
        for (k, c) in controls.iter().enumerate() {
            assert!(curve.points_m[10 * k].distance(*c) < 1e-12);
        }
        for p in &curve.points_m {
            assert!((p.length() - 3.0).abs() < 0.03, "{p}");
        }
    }

    #[test]
    fn degenerate_input_is_none() {
        let d = DVec2::new;
        assert!(closed_catmull_rom(&[d(0.0, 0.0), d(1.0, 0.0)], 8).is_none());
        assert!(closed_catmull_rom(&[d(0.0, 0.0), d(1.0, 0.0), d(1.0, 0.0)], 8).is_none());
        assert!(closed_catmull_rom(&[d(0.0, 0.0), d(1.0, 0.0), d(f64::NAN, 1.0)], 8).is_none());
        // Uneven spacing is fine (this is what centripetal is for).
        let uneven = [d(0.0, 0.0), d(0.01, 0.0), d(5.0, 0.0), d(5.0, 5.0)];
        let curve = closed_catmull_rom(&uneven, 8).unwrap();
        assert!(curve.points_m.iter().all(|p| p.is_finite()));
    }
}
