//! The paper's formulas as small pure functions (`../shared/paper.tex`, "Methods"). Each one is
//! total: degenerate inputs (ΔL = 0, γ = 0, κ = 0, NaN) have a documented result, never a
//! division by zero or a NaN.

/// What the unregularised progress reward (ε = 0) gives when the front point did not move
/// (ΔL = 0), where ΔProgress/ΔL is undefined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZeroDistanceRule {
    /// R = 0: standing still earns nothing.
    Zero,
}

/// `R_progress = ΔProgress / (ΔL + ε)`.
///
/// With `ΔL + ε = 0` (only possible with ε = 0 and a car that did not move) the result follows
/// `rule`. A non-finite input gives 0.
///
/// ```
/// use reward_studio::reward::formulas::{progress_per_distance, ZeroDistanceRule};
/// // 0.5 % of progress over 0.1 m with ε = 0.05: 0.5 / 0.15.
/// let r = progress_per_distance(0.5, 0.1, 0.05, ZeroDistanceRule::Zero);
/// assert!((r - 10.0 / 3.0).abs() < 1e-12);
/// assert_eq!(progress_per_distance(0.5, 0.0, 0.0, ZeroDistanceRule::Zero), 0.0);
/// ```
pub fn progress_per_distance(
    delta_progress: f64,
    delta_distance_m: f64,
    epsilon_m: f64,
    rule: ZeroDistanceRule,
) -> f64 {
    let denominator = delta_distance_m + epsilon_m;
    if !delta_progress.is_finite() || !denominator.is_finite() {
        return 0.0;
    }
    if denominator <= 0.0 {
        return match rule {
            ZeroDistanceRule::Zero => 0.0,
        };
    }
    delta_progress / denominator
}

/// Adaptive regularisation `ε = α · mean(ΔL)` over the recent calls (0 for an empty window).
///
/// ```
/// let eps = reward_studio::reward::formulas::adaptive_epsilon(0.5, &[0.1, 0.2, 0.3]);
/// assert!((eps - 0.1).abs() < 1e-12); // 0.5 · 0.2
/// ```
pub fn adaptive_epsilon(alpha: f64, recent_distances_m: &[f64]) -> f64 {
    if recent_distances_m.is_empty() {
        return 0.0;
    }
    let mean = recent_distances_m.iter().sum::<f64>() / recent_distances_m.len() as f64;
    finite_or_zero(alpha * mean)
}

/// Time-decaying regularisation `ε_t = ε0 · e^(−β t)`, t = calls since the process started.
///
/// ```
/// let eps = reward_studio::reward::formulas::decaying_epsilon(0.2, 0.01, 100.0);
/// assert!((eps - 0.2 * (-1.0f64).exp()).abs() < 1e-15);
/// ```
pub fn decaying_epsilon(epsilon0_m: f64, beta: f64, t: f64) -> f64 {
    finite_or_zero(epsilon0_m * crate::util::math::exp(-beta * t))
}

/// Curvature-aware regularisation `ε = ε0 · (1 + g·|κ|)`: more smoothing in corners, where the
/// paper notes ΔL is small and the ratio unstable.
///
/// ```
/// let eps = reward_studio::reward::formulas::curvature_epsilon(0.05, 2.0, -1.5);
/// assert!((eps - 0.2).abs() < 1e-12); // 0.05 · (1 + 2 · 1.5)
/// ```
pub fn curvature_epsilon(epsilon0_m: f64, gain_m: f64, curvature_per_m: f64) -> f64 {
    finite_or_zero(epsilon0_m * (1.0 + gain_m * curvature_per_m.abs()))
}

/// `R_velocity = e^(−α |v_target − v|)`, in (0, 1].
///
/// ```
/// let r = reward_studio::reward::formulas::velocity_exponential(3.0, 1.0, 0.8);
/// assert!((r - (-0.6f64).exp()).abs() < 1e-15);
/// ```
pub fn velocity_exponential(alpha: f64, target_mps: f64, speed_mps: f64) -> f64 {
    finite_or_zero(crate::util::math::exp(
        -alpha * (target_mps - speed_mps).abs(),
    ))
}

/// The quadratic alternative the paper names beside the exponential:
/// `R = max(0, 1 − α (v_target − v)²)`, in [0, 1], 1 on target.
///
/// ```
/// let r = reward_studio::reward::formulas::velocity_quadratic(3.0, 1.0, 0.8);
/// assert!((r - 0.88).abs() < 1e-12); // 1 − 3 · 0.04
/// assert_eq!(reward_studio::reward::formulas::velocity_quadratic(3.0, 1.0, 0.0), 0.0);
/// ```
pub fn velocity_quadratic(alpha: f64, target_mps: f64, speed_mps: f64) -> f64 {
    let e = target_mps - speed_mps;
    finite_or_zero((1.0 - alpha * e * e).max(0.0))
}

/// How `w_curve` is computed from the curvature magnitude κ = |κ| and γ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveWeighting {
    /// w = 0: the unweighted penalty `−k·|Δθ|`.
    None,
    /// `w = min(γ·κ, 1)`.
    Linear,
    /// `w = κ / (κ + γ)` (0 when κ = γ = 0).
    Ratio,
}

/// `w_curve` in [0, 1].
///
/// ```
/// use reward_studio::reward::formulas::{curve_weight, CurveWeighting};
/// assert_eq!(curve_weight(CurveWeighting::Linear, 0.5, 1.2), 0.6);
/// assert_eq!(curve_weight(CurveWeighting::Linear, 0.5, 3.0), 1.0);
/// assert_eq!(curve_weight(CurveWeighting::Ratio, 0.5, 1.5), 0.75);
/// assert_eq!(curve_weight(CurveWeighting::Ratio, 0.0, 0.0), 0.0);
/// ```
pub fn curve_weight(mode: CurveWeighting, gamma: f64, curvature_per_m: f64) -> f64 {
    let kappa = curvature_per_m.abs();
    let w = match mode {
        CurveWeighting::None => 0.0,
        // γ·κ is NaN only for ∞·0 (or a NaN input): no weight then.
        CurveWeighting::Linear => {
            let w = gamma * kappa;
            if w.is_nan() { 0.0 } else { w.min(1.0) }
        }
        CurveWeighting::Ratio => {
            if kappa + gamma > 0.0 {
                kappa / (kappa + gamma)
            } else {
                0.0
            }
        }
    };
    finite_or_zero(w).clamp(0.0, 1.0)
}

/// Adaptive `γ = α · mean(κ)` over curvature magnitudes (0 for none).
///
/// ```
/// let g = reward_studio::reward::formulas::adaptive_gamma(2.0, &[0.5, -1.5]);
/// assert_eq!(g, 2.0); // 2 · mean(0.5, 1.5)
/// ```
pub fn adaptive_gamma(alpha: f64, curvatures_per_m: &[f64]) -> f64 {
    if curvatures_per_m.is_empty() {
        return 0.0;
    }
    let mean =
        curvatures_per_m.iter().map(|k| k.abs()).sum::<f64>() / curvatures_per_m.len() as f64;
    finite_or_zero(alpha * mean)
}

/// `R_steer = −k · |Δθ_steer| · (1 − w_curve) · v_scale`, Δθ in degrees. Never positive.
///
/// ```
/// let r = reward_studio::reward::formulas::steering_penalty(0.01, 10.0, 0.25, 1.0);
/// assert!((r + 0.075).abs() < 1e-15); // −0.01 · 10 · 0.75
/// ```
pub fn steering_penalty(
    k: f64,
    delta_steering_deg: f64,
    curve_weight: f64,
    speed_scale: f64,
) -> f64 {
    let r = -k * delta_steering_deg.abs() * (1.0 - curve_weight) * speed_scale;
    // `+ 0.0` turns −0.0 (no change of steering) into 0.0.
    finite_or_zero(r).min(0.0) + 0.0
}

/// NaN and ±∞ become 0.
pub fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_inputs_are_finite() {
        assert_eq!(
            progress_per_distance(f64::NAN, 0.1, 0.0, ZeroDistanceRule::Zero),
            0.0
        );
        assert_eq!(
            progress_per_distance(1.0, f64::INFINITY, 0.0, ZeroDistanceRule::Zero),
            0.0
        );
        // Negative progress (driving backwards) is a negative reward, not an error.
        assert_eq!(
            progress_per_distance(-0.2, 0.1, 0.1, ZeroDistanceRule::Zero),
            -1.0
        );
        assert_eq!(velocity_exponential(f64::INFINITY, 1.0, 1.0), 0.0);
        assert_eq!(
            curve_weight(CurveWeighting::Linear, f64::INFINITY, 0.0),
            0.0
        );
        assert_eq!(
            curve_weight(CurveWeighting::Linear, f64::INFINITY, 0.1),
            1.0
        );
        assert_eq!(steering_penalty(0.01, f64::NAN, 0.0, 1.0), 0.0);
        assert_eq!(adaptive_epsilon(0.5, &[]), 0.0);
        assert_eq!(adaptive_gamma(0.5, &[]), 0.0);
    }

    #[test]
    fn velocity_reward_is_one_on_target_and_falls_with_alpha() {
        // The paper's figure: larger α decays faster. e^(−1·0.5) > e^(−3·0.5).
        assert_eq!(velocity_exponential(3.0, 1.0, 1.0), 1.0);
        assert!(velocity_exponential(1.0, 1.0, 0.5) > velocity_exponential(3.0, 1.0, 0.5));
        assert!((velocity_exponential(1.0, 1.0, 0.5) - 0.6065306597126334).abs() < 1e-15);
    }
}
