//! Interpolating cubic splines of a 2-D curve over a given parameter: the curves scipy's
//! `splprep(x, u=u, k=3, s=0)` fits, periodic (`per=1`) or not. With `s = 0` FITPACK places
//! the knots at the data parameters (all of them when periodic; all but the second and the
//! second-to-last otherwise), so the periodic fit is the C² periodic cubic interpolant and
//! the open one the not-a-knot interpolant: both are unique, and solved here directly.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::geom::cubic::CubicSpline;
//! // A closed square of side 2, parameterised by arc length.
//! let u = [0.0, 2.0, 4.0, 6.0, 8.0];
//! let p = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0), DVec2::new(2.0, 2.0), DVec2::new(0.0, 2.0), DVec2::new(0.0, 0.0)];
//! let spline = CubicSpline::periodic(&u, &p).unwrap();
//! assert!(spline.point(4.0).distance(p[2]) < 1e-12); // through every point
//! let (_, tangent) = spline.point_and_tangent(2.0);
//! // At a corner the curve heads along the bisector of the two sides.
//! assert!(tangent.x > 0.0 && (tangent.x - tangent.y).abs() < 1e-12);
//! ```

use glam::DVec2;

/// A piecewise cubic through `(u_i, p_i)`, held as the points and their second derivatives.
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    u: Vec<f64>,
    p: Vec<DVec2>,
    /// The second derivative at each `u_i`.
    m: Vec<DVec2>,
}

impl CubicSpline {
    /// The periodic interpolant: the curve closes at `u_last` onto `p_0` with matching first and
    /// second derivatives. (`p_last` is taken to be `p_0`, as the simulator sets it.) `None`
    /// for fewer than three distinct parameters, parameters that do not strictly increase, or a
    /// non-finite value.
    pub fn periodic(u: &[f64], p: &[DVec2]) -> Option<Self> {
        let n = checked(u, p, 3)?;
        let mut p = p.to_vec();
        p[n - 1] = p[0];
        // Unknowns m_0 … m_{n−2} (m_{n−1} = m_0), row i joins the intervals i − 1 and i.
        let k = n - 1;
        let h = |i: usize| u[(i % k) + 1] - u[i % k];
        let slope = |i: usize| (p[(i % k) + 1] - p[i % k]) / h(i);
        let (mut sub, mut diag, mut sup, mut rhs) = (
            vec![0.0; k],
            vec![0.0; k],
            vec![0.0; k],
            vec![DVec2::ZERO; k],
        );
        for i in 0..k {
            let before = (i + k - 1) % k;
            sub[i] = h(before);
            diag[i] = 2.0 * (h(before) + h(i));
            sup[i] = h(i);
            rhs[i] = 6.0 * (slope(i) - slope(before));
        }
        let mut m = solve_cyclic(&sub, &diag, &sup, &rhs)?;
        m.push(m[0]);
        Some(Self {
            u: u.to_vec(),
            p,
            m,
        })
    }

    /// The not-a-knot interpolant: one cubic across the first two intervals and one across the
    /// last two. `None` for fewer than four points, parameters that do not strictly increase, or
    /// a non-finite value (FITPACK also needs more points than the degree).
    pub fn not_a_knot(u: &[f64], p: &[DVec2]) -> Option<Self> {
        let n = checked(u, p, 4)?;
        let h: Vec<f64> = u.windows(2).map(|w| w[1] - w[0]).collect();
        let slope = |i: usize| (p[i + 1] - p[i]) / h[i];
        // Rows 1 … n−2 of h_{i−1}·m_{i−1} + 2(h_{i−1}+h_i)·m_i + h_i·m_{i+1} = 6(Δ_i − Δ_{i−1}),
        // with m_0 and m_{n−1} eliminated through the not-a-knot conditions
        // (m_1 − m_0)/h_0 = (m_2 − m_1)/h_1 and its mirror at the end.
        let k = n - 2;
        let (mut sub, mut diag, mut sup, mut rhs) = (
            vec![0.0; k],
            vec![0.0; k],
            vec![0.0; k],
            vec![DVec2::ZERO; k],
        );
        for row in 0..k {
            let i = row + 1;
            sub[row] = h[i - 1];
            diag[row] = 2.0 * (h[i - 1] + h[i]);
            sup[row] = h[i];
            rhs[row] = 6.0 * (slope(i) - slope(i - 1));
        }
        // m_0 = ((h0 + h1)·m_1 − h0·m_2) / h1.
        let (h0, h1) = (h[0], h[1]);
        diag[0] += h0 * (h0 + h1) / h1;
        sup[0] -= h0 * h0 / h1;
        // m_{n−1} = ((a + b)·m_{n−2} − a·m_{n−3}) / b with a = h_{n−2}, b = h_{n−3}.
        let (a, b) = (h[n - 2], h[n - 3]);
        diag[k - 1] += a * (a + b) / b;
        sub[k - 1] -= a * a / b;
        // Four points or more: k ≥ 2, so m_1 … m_{n−2} are at least two unknowns.
        let inner = solve_tridiagonal(&sub, &diag, &sup, &rhs)?;
        let mut m = Vec::with_capacity(n);
        m.push(((h0 + h1) * inner[0] - h0 * inner[1]) / h1);
        m.extend_from_slice(&inner);
        m.push(((a + b) * inner[k - 1] - a * inner[k - 2]) / b);
        Some(Self {
            u: u.to_vec(),
            p: p.to_vec(),
            m,
        })
    }

    /// The parameter range `[u_0, u_last]`.
    pub fn range(&self) -> (f64, f64) {
        (self.u[0], self.u[self.u.len() - 1])
    }

    /// The point at parameter `t`, clamped to the range.
    pub fn point(&self, t: f64) -> DVec2 {
        self.point_and_tangent(t).0
    }

    /// The point and the first derivative (with respect to the parameter) at `t`, clamped to the
    /// range.
    pub fn point_and_tangent(&self, t: f64) -> (DVec2, DVec2) {
        let (lo, hi) = self.range();
        let t = t.clamp(lo, hi);
        let last = self.u.len() - 2;
        let i = self
            .u
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(last);
        let h = self.u[i + 1] - self.u[i];
        let (a, b) = (self.u[i + 1] - t, t - self.u[i]);
        let (p0, p1, m0, m1) = (self.p[i], self.p[i + 1], self.m[i], self.m[i + 1]);
        let point = m0 * (a * a * a / (6.0 * h))
            + m1 * (b * b * b / (6.0 * h))
            + (p0 / h - m0 * (h / 6.0)) * a
            + (p1 / h - m1 * (h / 6.0)) * b;
        let tangent = m1 * (b * b / (2.0 * h)) - m0 * (a * a / (2.0 * h)) + (p1 - p0) / h
            - (m1 - m0) * (h / 6.0);
        (point, tangent)
    }
}

/// The number of points when `u` and `p` describe a fit of at least `least` points.
fn checked(u: &[f64], p: &[DVec2], least: usize) -> Option<usize> {
    let n = u.len();
    let fine = n == p.len()
        && n >= least
        && u.iter().all(|x| x.is_finite())
        && p.iter().all(|x| x.is_finite())
        && u.windows(2).all(|w| w[1] > w[0]);
    fine.then_some(n)
}

/// Thomas's algorithm: `sub[i]·x[i−1] + diag[i]·x[i] + sup[i]·x[i+1] = rhs[i]` (`sub[0]` and
/// `sup[last]` unused). `None` on a zero pivot.
fn solve_tridiagonal(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[DVec2]) -> Option<Vec<DVec2>> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut d = vec![DVec2::ZERO; n];
    let mut pivot = diag[0];
    if pivot == 0.0 {
        return None;
    }
    c[0] = sup[0] / pivot;
    d[0] = rhs[0] / pivot;
    for i in 1..n {
        pivot = diag[i] - sub[i] * c[i - 1];
        if pivot == 0.0 || !pivot.is_finite() {
            return None;
        }
        c[i] = sup[i] / pivot;
        d[i] = (rhs[i] - d[i - 1] * sub[i]) / pivot;
    }
    for i in (0..n - 1).rev() {
        d[i] = d[i] - d[i + 1] * c[i];
    }
    Some(d)
}

/// A cyclic tridiagonal system (`sub[0]` couples row 0 to the last unknown, `sup[last]` the
/// last row to the first), by Sherman–Morrison on Thomas's algorithm.
fn solve_cyclic(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[DVec2]) -> Option<Vec<DVec2>> {
    let n = diag.len();
    if n == 1 {
        return None;
    }
    if n == 2 {
        // Both couplings fall on the same neighbour.
        let (a, b, c, d) = (diag[0], sub[0] + sup[0], sub[1] + sup[1], diag[1]);
        let det = a * d - b * c;
        if det == 0.0 {
            return None;
        }
        return Some(vec![
            (rhs[0] * d - rhs[1] * b) / det,
            (rhs[1] * a - rhs[0] * c) / det,
        ]);
    }
    let (alpha, beta) = (sup[n - 1], sub[0]);
    let gamma = -diag[0];
    let mut modified = diag.to_vec();
    modified[0] -= gamma;
    modified[n - 1] -= alpha * beta / gamma;
    let x = solve_tridiagonal(sub, &modified, sup, rhs)?;
    let mut e = vec![DVec2::ZERO; n];
    e[0] = DVec2::splat(gamma);
    e[n - 1] = DVec2::splat(alpha);
    let z = solve_tridiagonal(sub, &modified, sup, &e)?;
    // z solves the same system for each coordinate alike (its right side is the same in x and y).
    let denominator = 1.0 + z[0].x + beta * z[n - 1].x / gamma;
    if denominator == 0.0 {
        return None;
    }
    let factor = (x[0] + x[n - 1] * (beta / gamma)) / denominator;
    Some(
        x.iter()
            .zip(&z)
            .map(|(xi, zi)| *xi - factor * zi.x)
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec2, b: DVec2, tol: f64) -> bool {
        a.distance(b) < tol
    }

    #[test]
    fn a_periodic_spline_through_a_circle_is_smooth_at_the_seam() {
        let n = 24;
        let u: Vec<f64> = (0..=n)
            .map(|i| i as f64 / n as f64 * std::f64::consts::TAU)
            .collect();
        let p: Vec<DVec2> = u.iter().map(|t| DVec2::new(t.cos(), t.sin())).collect();
        let s = CubicSpline::periodic(&u, &p).unwrap();
        for (t, q) in u.iter().zip(&p) {
            assert!(close(s.point(*t), *q, 1e-12));
        }
        // Near the true circle between the points (error ~ h⁴/384), and the same tangent both
        // sides of the seam.
        for k in 0..200 {
            let t = k as f64 / 200.0 * std::f64::consts::TAU;
            assert!((s.point(t).length() - 1.0).abs() < 2e-5, "{t}");
        }
        let (_, start) = s.point_and_tangent(0.0);
        let (_, end) = s.point_and_tangent(std::f64::consts::TAU);
        assert!(close(start, end, 1e-12), "{start} {end}");
        assert!(close(start, DVec2::new(0.0, 1.0), 1e-3));
    }

    #[test]
    fn not_a_knot_reproduces_any_cubic_exactly() {
        // A cubic is its own not-a-knot interpolant, at uneven parameters too.
        let f = |t: f64| DVec2::new(t * t * t - 2.0 * t, 0.5 * t * t + t);
        let df = |t: f64| DVec2::new(3.0 * t * t - 2.0, t + 1.0);
        let u = [0.0, 0.3, 1.1, 1.5, 2.6, 3.0];
        let p: Vec<DVec2> = u.iter().map(|t| f(*t)).collect();
        let s = CubicSpline::not_a_knot(&u, &p).unwrap();
        for k in 0..=30 {
            let t = k as f64 * 0.1;
            let (q, d) = s.point_and_tangent(t);
            assert!(close(q, f(t), 1e-12) && close(d, df(t), 1e-11), "{t}");
        }
        // Four points: the one cubic through them.
        let u = [0.0, 1.0, 2.5, 3.0];
        let p: Vec<DVec2> = u.iter().map(|t| f(*t)).collect();
        let s = CubicSpline::not_a_knot(&u, &p).unwrap();
        assert!(close(s.point(1.7), f(1.7), 1e-12));
    }

    #[test]
    fn degenerate_input_is_refused() {
        let p = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE];
        assert!(CubicSpline::not_a_knot(&[0.0, 1.0, 1.0, 2.0], &p).is_none());
        assert!(CubicSpline::not_a_knot(&[0.0, 1.0, 2.0], &p[..3]).is_none());
        assert!(CubicSpline::periodic(&[0.0, f64::NAN, 2.0, 3.0], &p).is_none());
        assert!(CubicSpline::periodic(&[0.0, 1.0], &p[..2]).is_none());
    }
}
