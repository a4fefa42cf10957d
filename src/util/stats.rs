//! Small-sample statistics for comparing trained policies: mean and sample standard deviation,
//! Student's t quantiles, the confidence interval of a mean, and Welch's interval for the
//! difference of two means with unequal variances.
//!
//! ```
//! use reward_studio::util::stats::welch_interval;
//! // Equal spreads and sizes: Welch's degrees of freedom are 2(n − 1) = 8, t₀.₉₇₅(8) = 2.306.
//! let i = welch_interval(&[3.0, 4.0, 5.0, 6.0, 7.0], &[1.0, 2.0, 3.0, 4.0, 5.0], 0.95).unwrap();
//! assert_eq!(i.difference, 2.0);
//! assert!((i.low - (2.0 - 2.306004)).abs() < 1e-6 && (i.high - 4.306004).abs() < 1e-6);
//! ```

use crate::util::math;

/// Mean and sample standard deviation (0 for one value; `None` for none).
pub fn mean_and_spread(values: &[f64]) -> Option<(f64, f64)> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return Some((mean, 0.0));
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some((mean, var.sqrt()))
}

/// A two-sided confidence interval of an estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The estimate: a mean, or a difference of means.
    pub difference: f64,
    pub low: f64,
    pub high: f64,
    /// The degrees of freedom of the t quantile used.
    pub dof: f64,
}

impl Interval {
    pub fn half_width(&self) -> f64 {
        0.5 * (self.high - self.low)
    }

    /// Whether the interval leaves out 0 (the difference is resolved at its confidence).
    pub fn excludes_zero(&self) -> bool {
        self.low > 0.0 || self.high < 0.0
    }
}

/// The interval of the mean of `values`: mean ± t·s/√n (`None` below two values).
pub fn mean_interval(values: &[f64], confidence: f64) -> Option<Interval> {
    let n = values.len();
    if n < 2 {
        return None;
    }
    let (mean, sd) = mean_and_spread(values)?;
    let dof = (n - 1) as f64;
    let half = t_quantile(0.5 + 0.5 * confidence, dof)? * sd / (n as f64).sqrt();
    Some(Interval {
        difference: mean,
        low: mean - half,
        high: mean + half,
        dof,
    })
}

/// Welch's interval of mean(a) − mean(b): the difference ± t·√(s_a²/n_a + s_b²/n_b) with the
/// Welch–Satterthwaite degrees of freedom. `None` below two values on either side; an interval
/// of zero width when both spreads are 0.
pub fn welch_interval(a: &[f64], b: &[f64], confidence: f64) -> Option<Interval> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (mean_a, sd_a) = mean_and_spread(a)?;
    let (mean_b, sd_b) = mean_and_spread(b)?;
    let difference = mean_a - mean_b;
    let (va, vb) = (sd_a * sd_a / a.len() as f64, sd_b * sd_b / b.len() as f64);
    let se2 = va + vb;
    if se2 == 0.0 {
        return Some(Interval {
            difference,
            low: difference,
            high: difference,
            dof: f64::INFINITY,
        });
    }
    let dof = welch_dof(va, a.len(), vb, b.len());
    let half = t_quantile(0.5 + 0.5 * confidence, dof)? * se2.sqrt();
    Some(Interval {
        difference,
        low: difference - half,
        high: difference + half,
        dof,
    })
}

/// The Welch–Satterthwaite degrees of freedom for variances of the means `va`, `vb`.
fn welch_dof(va: f64, na: usize, vb: f64, nb: usize) -> f64 {
    (va + vb).powi(2) / (va * va / (na - 1) as f64 + vb * vb / (nb - 1) as f64)
}

/// The seeds per side for Welch's interval of a difference `difference` between spreads `sd_a`
/// and `sd_b` to leave out 0 (the smallest n with t·√((s_a² + s_b²)/n) < |difference|), up to
/// `cap`; `None` when even `cap` seeds would not (or the difference is 0).
pub fn seeds_to_resolve(
    difference: f64,
    sd_a: f64,
    sd_b: f64,
    confidence: f64,
    cap: usize,
) -> Option<usize> {
    let d = difference.abs();
    if d.is_nan() || d == 0.0 {
        return None;
    }
    let resolved = |n: usize| {
        let (va, vb) = (sd_a * sd_a / n as f64, sd_b * sd_b / n as f64);
        if va + vb == 0.0 {
            return true;
        }
        let dof = welch_dof(va, n, vb, n);
        t_quantile(0.5 + 0.5 * confidence, dof).is_some_and(|t| t * (va + vb).sqrt() < d)
    };
    if cap < 2 || !resolved(cap) {
        return None;
    }
    if resolved(2) {
        return Some(2);
    }
    // The half-width falls as n grows: bisect between an n that does not resolve and one that
    // does.
    let (mut lo, mut hi) = (2usize, cap);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if resolved(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Student's t distribution's quantile: the t with P(T ≤ t) = `p` for `dof` degrees of freedom
/// (`None` outside 0 < p < 1 or for dof ≤ 0). Found by bisection on [`t_cdf`] to 1e-12.
pub fn t_quantile(p: f64, dof: f64) -> Option<f64> {
    if p.is_nan() || p <= 0.0 || p >= 1.0 || dof.is_nan() || dof <= 0.0 {
        return None;
    }
    if p < 0.5 {
        return t_quantile(1.0 - p, dof).map(|t| -t);
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while t_cdf(hi, dof) < p {
        hi *= 2.0;
        if hi > 1e12 {
            return None;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, dof) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 * hi.max(1.0) {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// P(T ≤ t) for Student's t with `dof` degrees of freedom: 1 − ½·I_{ν/(ν+t²)}(ν/2, ½) for
/// t ≥ 0 (the regularised incomplete beta function), and by symmetry below.
pub fn t_cdf(t: f64, dof: f64) -> f64 {
    if dof.is_infinite() {
        return normal_cdf(t);
    }
    let x = dof / (dof + t * t);
    let tail = 0.5 * incomplete_beta(x, 0.5 * dof, 0.5);
    if t >= 0.0 { 1.0 - tail } else { tail }
}

fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// The regularised incomplete beta function I_x(a, b), by its continued fraction (Lentz's
/// method; Numerical Recipes §6.4), on the side where it converges fast.
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front =
        libm::lgamma(a + b) - libm::lgamma(a) - libm::lgamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = math::exp(ln_front);
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_fraction(x, a, b) / a
    } else {
        1.0 - front * beta_fraction(1.0 - x, b, a) / b
    }
}

fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..500 {
        let m = m as f64;
        let even = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        for coefficient in [
            even,
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + coefficient * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + coefficient / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_the_sample_standard_deviation() {
        let (m, s) = mean_and_spread(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(m, 2.5);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_and_spread(&[7.0]), Some((7.0, 0.0)));
        assert_eq!(mean_and_spread(&[]), None);
    }

    /// Two-sided 95 % points from a printed table (e.g. NIST/SEMATECH e-Handbook, Table
    /// 1.3.6.7.2), and the normal limit.
    #[test]
    fn t_quantiles_match_the_printed_table() {
        for (dof, t) in [
            (1.0, 12.706),
            (2.0, 4.303),
            (4.0, 2.776),
            (9.0, 2.262),
            (18.0, 2.101),
            (30.0, 2.042),
            (100.0, 1.984),
        ] {
            let q = t_quantile(0.975, dof).unwrap();
            assert!((q - t).abs() < 5e-4, "dof {dof}: {q} against {t}");
        }
        assert!((t_quantile(0.975, f64::INFINITY).unwrap() - 1.959964).abs() < 1e-6);
        assert!((t_quantile(0.95, 10.0).unwrap() - 1.812).abs() < 5e-4);
        assert!((t_quantile(0.025, 9.0).unwrap() + 2.262).abs() < 5e-4);
        assert!((t_cdf(0.0, 3.0) - 0.5).abs() < 1e-15);
        assert_eq!(t_quantile(1.0, 3.0), None);
        assert_eq!(t_quantile(0.5, 0.0), None);
    }

    /// Worked by hand: a = 10, 12, 14 (mean 12, s² = 4), b = 4, 5, 6, 7, 8 (mean 6, s² = 2.5).
    /// s_a²/n_a = 4/3, s_b²/n_b = 0.5, SE² = 11/6, SE = 1.35401. Welch's ν =
    /// (11/6)² / ((4/3)²/2 + 0.5²/4) = 3.36111 / 0.95139 = 3.53285. t₀.₉₇₅(3.53285) = 2.9253
    /// (between the table's 3.182 for 3 and 2.776 for 4), so 6 ± 3.9609.
    #[test]
    fn welch_interval_matches_a_hand_worked_example() {
        let i = welch_interval(&[10.0, 12.0, 14.0], &[4.0, 5.0, 6.0, 7.0, 8.0], 0.95).unwrap();
        assert_eq!(i.difference, 6.0);
        assert!((i.dof - 3.53285).abs() < 1e-5, "{}", i.dof);
        let t = t_quantile(0.975, i.dof).unwrap();
        assert!(t > 2.776 && t < 3.182, "{t}");
        assert!((i.half_width() - t * (11.0f64 / 6.0).sqrt()).abs() < 1e-12);
        assert!(i.excludes_zero());
        // The other way round: the same width, the sign flipped.
        let j = welch_interval(&[4.0, 5.0, 6.0, 7.0, 8.0], &[10.0, 12.0, 14.0], 0.95).unwrap();
        assert!((j.low + i.high).abs() < 1e-12 && (j.high + i.low).abs() < 1e-12);
        assert_eq!(welch_interval(&[1.0], &[1.0, 2.0], 0.95), None);
        let same = welch_interval(&[1.0, 1.0], &[1.0, 1.0], 0.95).unwrap();
        assert_eq!((same.low, same.high), (0.0, 0.0));
    }

    /// mean 2.5, s = 1.29099, t₀.₉₇₅(3) = 3.18245: 2.5 ± 2.05426.
    #[test]
    fn mean_interval_is_t_times_the_standard_error() {
        let i = mean_interval(&[1.0, 2.0, 3.0, 4.0], 0.95).unwrap();
        assert!((i.low - (2.5 - 2.05426)).abs() < 1e-4 && (i.high - 4.55426).abs() < 1e-4);
        assert_eq!(mean_interval(&[1.0], 0.95), None);
    }

    /// With s = 1 on both sides and a difference of 1 the half-width is t(2n − 2)·√(2/n):
    /// n = 8 gives t(14)·0.5 = 2.145·0.5 = 1.072, n = 9 gives t(16)·0.4714 = 2.120·0.4714 =
    /// 0.9994, so 9 seeds.
    #[test]
    fn seeds_to_resolve_is_the_first_count_whose_interval_leaves_out_zero() {
        assert_eq!(seeds_to_resolve(1.0, 1.0, 1.0, 0.95, 10_000), Some(9));
        assert_eq!(seeds_to_resolve(-1.0, 1.0, 1.0, 0.95, 10_000), Some(9));
        assert_eq!(seeds_to_resolve(1.0, 1.0, 1.0, 0.95, 8), None);
        assert_eq!(seeds_to_resolve(0.0, 1.0, 1.0, 0.95, 100), None);
        assert_eq!(seeds_to_resolve(0.001, 1.0, 1.0, 0.95, 100), None);
        assert_eq!(seeds_to_resolve(1.0, 0.0, 0.0, 0.95, 100), Some(2));
    }
}
