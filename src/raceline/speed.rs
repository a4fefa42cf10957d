//! The speed profile of a closed line under the car's limits, by a forward–backward pass.
//!
//! The limits are the calibrated car's ([`CarLimits`], built by `sim::car::CarModel::limits`):
//! - **cornering**: at speed v the car turns no tighter than
//!   `κ_max(v) = min(tan δ_max / (L + K_us·v²), a_max / v², ω_max / v)` (steering with
//!   understeer, grip, yaw rate), so a point of curvature κ allows the largest v with
//!   `κ_max(v) ≥ |κ|`, capped at the top speed;
//! - **accelerating and braking**: the speed follows a first-order lag towards the command,
//!   `dv/dt = (v_cmd − v)/τ_v`, so full throttle (`v_cmd` = the top speed) and full braking
//!   (`v_cmd` = the lowest command) are solved exactly over each segment.
//!
//! The model has no friction circle (grip limits only the curvature, as in the simulator's
//! car), and the steering lag is not a speed limit: a driver that follows the line needs
//! the time to turn its wheels, which the estimate does not charge.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::raceline::speed::{CarLimits, SpeedProfile};
//! let limits = CarLimits { top_speed_mps: 4.0, ..CarLimits::example() };
//! // A circle of radius 2 m: the grip allows √(a_max·r) everywhere.
//! let circle: Vec<DVec2> = (0..200)
//!     .map(|i| DVec2::from_angle(i as f64 * std::f64::consts::TAU / 200.0) * 2.0)
//!     .collect();
//! let profile = SpeedProfile::of_loop(&circle, &limits);
//! let v = (limits.max_lateral_accel_mps2 * 2.0).sqrt();
//! assert!(profile.speed_mps.iter().all(|s| (s - v).abs() < 1e-3 * v));
//! let lap = std::f64::consts::TAU * 2.0 / v;
//! assert!((profile.lap_time_secs - lap).abs() < 1e-3 * lap);
//! ```

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::geom::segment::menger_curvature;
use crate::util::math;

/// What the car can do, in the units the profile needs. Speeds are the car's actual speeds
/// (the simulator holds `speed_gain` × the command).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CarLimits {
    /// a_max: the grip limit on v²·|κ|.
    pub max_lateral_accel_mps2: f64,
    /// ω_max: the limit on the yaw rate v·|κ|.
    pub max_yaw_rate_radps: f64,
    pub wheelbase_m: f64,
    /// K_us in `κ = tan δ / (L + K_us·v²)`.
    pub understeer_s2_per_m: f64,
    /// δ_max, the steering clip (30°).
    pub max_steering_rad: f64,
    /// The fastest the car goes: the action space's top command × the speed gain.
    pub top_speed_mps: f64,
    /// The slowest it brakes towards: the lowest command × the speed gain.
    pub floor_speed_mps: f64,
    /// τ_v of the speed lag.
    pub speed_time_constant_secs: f64,
    /// The held speed over the command; the command that holds a speed v is v / gain.
    pub speed_gain: f64,
}

impl CarLimits {
    /// Round numbers near the calibrated car, for examples and tests of this module alone;
    /// the app and the CLI build theirs from the car model.
    pub fn example() -> Self {
        Self {
            max_lateral_accel_mps2: 2.3,
            max_yaw_rate_radps: 27.7,
            wheelbase_m: 0.164,
            understeer_s2_per_m: 0.0636,
            max_steering_rad: 30f64.to_radians(),
            top_speed_mps: 4.0,
            floor_speed_mps: 0.1,
            speed_time_constant_secs: 0.24,
            speed_gain: 1.0,
        }
    }

    /// The largest |κ| the car drives at `speed_mps` with full steering.
    pub fn max_curvature_per_m(&self, speed_mps: f64) -> f64 {
        let v = speed_mps.abs();
        let steering = math::tan(self.max_steering_rad)
            / (self.wheelbase_m + self.understeer_s2_per_m * v * v);
        let grip = self.max_lateral_accel_mps2 / (v * v).max(1e-12);
        let yaw = self.max_yaw_rate_radps / v.max(1e-6);
        steering.min(grip).min(yaw)
    }

    /// The fastest the car takes a point of curvature `curvature_per_m`: the largest v ≤ the
    /// top speed with `κ_max(v) ≥ |κ|`, and never below [`Self::crawl_speed_mps`] (a point
    /// tighter than the car turns at any speed gets that: the car cannot follow it there, and
    /// [`SpeedProfile::too_tight`] counts such points).
    pub fn max_speed_for_curvature(&self, curvature_per_m: f64) -> f64 {
        let k = curvature_per_m.abs();
        let top = self.top_speed_mps.max(self.floor_speed_mps);
        if k < 1e-12 {
            return top;
        }
        let grip = (self.max_lateral_accel_mps2 / k).sqrt();
        let yaw = self.max_yaw_rate_radps / k;
        let reach = math::tan(self.max_steering_rad) / k - self.wheelbase_m;
        let steering = if reach <= 0.0 {
            0.0
        } else if self.understeer_s2_per_m <= 0.0 {
            f64::INFINITY
        } else {
            (reach / self.understeer_s2_per_m).sqrt()
        };
        top.min(grip)
            .min(yaw)
            .min(steering)
            .max(self.crawl_speed_mps())
    }

    /// The limits with `share` of the grip (clamped to 0.05 … 1) for cornering: what a
    /// driver that does not hold a line exactly can use.
    pub fn at_grip_share(&self, share: f64) -> Self {
        Self {
            max_lateral_accel_mps2: self.max_lateral_accel_mps2 * share.clamp(0.05, 1.0),
            ..self.clone()
        }
    }

    /// The least speed of a profile: twice the floor, which braking towards the floor
    /// reaches in a finite distance (the lag only nears the floor itself), or the top speed
    /// when that is lower (a narrow speed range is driven at its top throughout).
    pub fn crawl_speed_mps(&self) -> f64 {
        (2.0 * self.floor_speed_mps).min(self.top_speed_mps.max(self.floor_speed_mps))
    }

    /// Whether the car turns as tight as `curvature_per_m` at some speed.
    pub fn can_turn(&self, curvature_per_m: f64) -> bool {
        curvature_per_m.abs() <= self.max_curvature_per_m(self.floor_speed_mps)
    }

    /// The command (params `speed`) that holds the actual speed `speed_mps`.
    pub fn command_for_speed_mps(&self, speed_mps: f64) -> f64 {
        speed_mps / self.speed_gain.max(1e-9)
    }

    /// The speed after `distance_m` at full throttle from `speed_mps` (exact for the lag).
    fn accelerated_mps(&self, speed_mps: f64, distance_m: f64) -> f64 {
        let top = self.top_speed_mps;
        if speed_mps >= top {
            return speed_mps;
        }
        let tau = self.speed_time_constant_secs.max(1e-6);
        // s(t) = top·t − τ(top − v0)(1 − e^(−t/τ)), increasing; v(t) = top − (top − v0)e^(−t/τ).
        let gap = top - speed_mps;
        let distance = |t: f64| top * t - tau * gap * (1.0 - math::exp(-t / tau));
        let speed = |t: f64| top - gap * math::exp(-t / tau);
        let t = solve_increasing(distance, speed, distance_m);
        top - gap * math::exp(-t / tau)
    }

    /// The fastest the car can go `distance_m` before a point where it must be at no more
    /// than `speed_mps`, braking fully (exact for the lag).
    fn braking_entry_mps(&self, speed_mps: f64, distance_m: f64) -> f64 {
        let floor = self.floor_speed_mps;
        if speed_mps <= floor {
            return speed_mps;
        }
        let tau = self.speed_time_constant_secs.max(1e-6);
        // Backwards in time from the end: v(−t) = floor + (v1 − floor)e^(t/τ),
        // distance floor·t + τ(v1 − floor)(e^(t/τ) − 1).
        let gap = speed_mps - floor;
        let distance = |t: f64| floor * t + tau * gap * (math::exp(t / tau) - 1.0);
        let speed = |t: f64| floor + gap * math::exp(t / tau);
        let t = solve_increasing(distance, speed, distance_m);
        floor + gap * math::exp(t / tau)
    }
}

/// The t ≥ 0 with `f(t) = target` for an increasing convex f with f(0) = 0 and slope
/// `slope(t)`, by Newton's method from t = 0: past the first step the iterates fall
/// monotonically onto the root.
fn solve_increasing(f: impl Fn(f64) -> f64, slope: impl Fn(f64) -> f64, target: f64) -> f64 {
    if target <= 0.0 {
        return 0.0;
    }
    let mut t = 0.0;
    for _ in 0..60 {
        let step = (f(t) - target) / slope(t).max(1e-12);
        let next = (t - step).max(0.0);
        if (next - t).abs() <= 1e-15 * next.max(1e-300) {
            return next;
        }
        t = next;
    }
    t
}

/// Signed curvature at each point of a closed loop (`points_m` without a closing copy): the
/// Menger curvature through the points `k` before and after, with `k·spacing ≈ window_m`.
pub fn loop_curvature_per_m(points_m: &[DVec2], window_m: f64) -> Vec<f64> {
    let n = points_m.len();
    if n < 3 {
        return vec![0.0; n];
    }
    let length_m: f64 = (0..n)
        .map(|i| points_m[i].distance(points_m[(i + 1) % n]))
        .sum();
    let spacing_m = length_m / n as f64;
    let k = ((window_m / spacing_m.max(1e-9)).round() as usize).clamp(1, (n - 1) / 2);
    (0..n)
        .map(|i| {
            let a = points_m[(i + n - k) % n];
            let c = points_m[(i + k) % n];
            menger_curvature(a, points_m[i], c).unwrap_or(0.0)
        })
        .collect()
}

/// The curvature window the profile uses: the car's wheelbase and steering lag make a kink
/// shorter than this a blur.
pub const CURVATURE_WINDOW_M: f64 = 0.2;

/// Speeds along a closed line and the lap they make.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedProfile {
    /// The car's speed at each point.
    pub speed_mps: Vec<f64>,
    /// The signed curvature each point's speed limit came from.
    pub curvature_per_m: Vec<f64>,
    /// A flying lap: the car arrives at the start at the profile's speed.
    pub lap_time_secs: f64,
    /// From rest at point 0, as DeepRacer's laps start (the same profile, with the start's
    /// acceleration and the braking it allows).
    pub lap_from_rest_secs: f64,
    /// Points tighter than the car turns at any speed.
    pub too_tight: usize,
}

impl SpeedProfile {
    /// The profile of the closed loop through `points_m` (no closing copy; at least 3 points).
    pub fn of_loop(points_m: &[DVec2], limits: &CarLimits) -> Self {
        let curvature_per_m = loop_curvature_per_m(points_m, CURVATURE_WINDOW_M);
        let n = points_m.len();
        let segment_m: Vec<f64> = (0..n)
            .map(|i| points_m[i].distance(points_m[(i + 1) % n]))
            .collect();
        let cap: Vec<f64> = curvature_per_m
            .iter()
            .map(|k| limits.max_speed_for_curvature(*k))
            .collect();
        // Start both passes at the slowest point: nothing can make it slower than its cap, so
        // one lap round from there closes the loop.
        let start = (0..n)
            .min_by(|a, b| cap[*a].total_cmp(&cap[*b]))
            .unwrap_or(0);
        let mut speed = cap.clone();
        for step in 0..n {
            let i = (start + step) % n;
            let j = (i + 1) % n;
            speed[j] = speed[j].min(limits.accelerated_mps(speed[i], segment_m[i]));
        }
        for step in 0..n {
            let j = (start + n - step) % n;
            let i = (j + n - 1) % n;
            speed[i] = speed[i].min(limits.braking_entry_mps(speed[j], segment_m[i]));
        }
        let lap_time_secs = lap_time(&speed, &segment_m, true);
        // From rest: point 0 at zero, then the same caps round to the finish (point 0 again,
        // crossed at no more than its cap), no wrap.
        let mut rest = cap.clone();
        rest.push(cap[0]);
        rest[0] = 0.0;
        for i in 0..n {
            rest[i + 1] = rest[i + 1].min(limits.accelerated_mps(rest[i], segment_m[i]));
        }
        for i in (0..n).rev() {
            rest[i] = rest[i].min(limits.braking_entry_mps(rest[i + 1], segment_m[i]));
        }
        let with_finish = rest;
        let lap_from_rest_secs = lap_time(&with_finish, &segment_m, false);
        let too_tight = curvature_per_m
            .iter()
            .filter(|k| !limits.can_turn(**k))
            .count();
        Self {
            too_tight,
            speed_mps: speed,
            curvature_per_m,
            lap_time_secs,
            lap_from_rest_secs,
        }
    }

    pub fn min_speed_mps(&self) -> f64 {
        self.speed_mps.iter().copied().fold(f64::INFINITY, f64::min)
    }

    pub fn max_speed_mps(&self) -> f64 {
        self.speed_mps.iter().copied().fold(0.0, f64::max)
    }
}

/// Σ ds / mean(v) over the segments; `wrap`: the last segment ends at point 0, otherwise
/// `speed_mps` holds one more (the finish) speed.
fn lap_time(speed_mps: &[f64], segment_m: &[f64], wrap: bool) -> f64 {
    let n = segment_m.len();
    (0..n)
        .map(|i| {
            let next = if wrap {
                speed_mps[(i + 1) % n]
            } else {
                speed_mps[i + 1]
            };
            let mean = 0.5 * (speed_mps[i] + next);
            segment_m[i] / mean.max(1e-9)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_throttle_matches_the_lag_solved_by_hand() {
        // From 1 m/s towards 4 m/s with τ = 0.25 s for t = 0.25 s: v = 4 − 3/e, and the
        // distance s = 4·0.25 − 0.25·3·(1 − 1/e).
        let limits = CarLimits {
            speed_time_constant_secs: 0.25,
            ..CarLimits::example()
        };
        let e = std::f64::consts::E;
        let s = 1.0 - 0.75 * (1.0 - 1.0 / e);
        let v = limits.accelerated_mps(1.0, s);
        assert!((v - (4.0 - 3.0 / e)).abs() < 1e-12, "{v}");
        // Braking from v0 = 0.1 + 2e towards 0.1 for 0.25 s ends at 0.1 + 2 and covers
        // 0.1·0.25 + 0.25·2·(e − 1).
        let d = 0.025 + 0.5 * (e - 1.0);
        let entry = limits.braking_entry_mps(2.1, d);
        assert!((entry - (0.1 + 2.0 * e)).abs() < 1e-12, "{entry}");
    }

    #[test]
    fn the_cap_inverts_the_cornering_limit() {
        let limits = CarLimits::example();
        for k in [0.05, 0.3, 1.0, 2.0, 3.0] {
            let v = limits.max_speed_for_curvature(k);
            if v < limits.top_speed_mps {
                assert!(
                    (limits.max_curvature_per_m(v) - k).abs() < 1e-9 * k,
                    "κ {k} v {v}"
                );
            }
        }
        // tan 30° / 0.164 = 3.52 /m: tighter than that, no speed will do.
        assert_eq!(
            limits.max_speed_for_curvature(4.0),
            2.0 * limits.floor_speed_mps
        );
        assert!(!limits.can_turn(4.0) && limits.can_turn(3.0));
        assert_eq!(limits.max_speed_for_curvature(0.0), 4.0);
    }

    #[test]
    fn a_straight_between_hairpins_accelerates_and_brakes() {
        // A stadium: two half circles of radius 0.5 m joined by 6 m straights.
        let mut points = Vec::new();
        let r = 0.5;
        for i in 0..60 {
            points.push(DVec2::new(-3.0 + 6.0 * i as f64 / 60.0, -r));
        }
        for i in 0..30 {
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 30.0;
            points.push(DVec2::new(3.0, 0.0) + DVec2::from_angle(a) * r);
        }
        for i in 0..60 {
            points.push(DVec2::new(3.0 - 6.0 * i as f64 / 60.0, r));
        }
        for i in 0..30 {
            let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 30.0;
            points.push(DVec2::new(-3.0, 0.0) + DVec2::from_angle(a) * r);
        }
        let limits = CarLimits::example();
        let profile = SpeedProfile::of_loop(&points, &limits);
        let corner = limits.max_speed_for_curvature(2.0);
        let mid_straight = profile.speed_mps[30];
        assert!(mid_straight > corner + 1.0, "{mid_straight} vs {corner}");
        assert!(mid_straight < limits.top_speed_mps);
        // Every step respects the lag both ways.
        let n = points.len();
        for i in 0..n {
            let j = (i + 1) % n;
            let ds = points[i].distance(points[j]);
            assert!(
                profile.speed_mps[j] <= limits.accelerated_mps(profile.speed_mps[i], ds) + 1e-9
            );
            assert!(
                profile.speed_mps[i] <= limits.braking_entry_mps(profile.speed_mps[j], ds) + 1e-9
            );
        }
        assert!(profile.lap_from_rest_secs > profile.lap_time_secs);
    }
}
