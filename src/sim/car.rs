//! The car: a kinematic single-track (bicycle) model of the DeepRacer with a first-order speed
//! lag, a first-order steering response, understeer and a lateral-acceleration (grip) limit
//! (DEEPRACER.md §9). It owns no UI type and no randomness.
//!
//! Per substep of `dt`:
//! - speed `v += (g·u − v)·(1 − e^(−dt/τ_v))`, with `u = clip(speed command, 0.1, 4)` and the
//!   speed gain g (the simulator's held speed reads a few per cent above the command);
//! - wheel angle `δ += (clip(steering command, ±30°) − δ)·(1 − e^(−dt/τ_δ))`;
//! - path curvature `κ = tan δ / (L + K_us·v²)` (understeer gradient K_us), then limited by the
//!   grip: `|κ| ≤ a_max / v²` — at speed a large steering angle turns wider than the pure
//!   kinematic model, and corners cannot be taken flat out;
//! - the rear-axle point moves along the arc of curvature κ by v·dt (exact arc integration);
//!   base_link sits `REAR_AXLE_IN_CAR_M` ahead of it.
//!
//! ```
//! use reward_studio::sim::car::{CarModel, CarState};
//! use reward_studio::deepracer::params::BasePose;
//! let model = CarModel::default();
//! let mut car = CarState::at_rest(BasePose { position_m: glam::DVec2::ZERO, yaw_rad: 0.0 });
//! for _ in 0..15 {
//!     car = model.step(&car, 1.0, 0.0, 1.0 / 15.0); // one second at 1 m/s, straight
//! }
//! assert!(car.speed_mps > 0.9 && car.pose.position_m.y.abs() < 1e-12);
//! assert!(car.pose.position_m.x > 0.7 && car.pose.position_m.x < 1.0);
//! ```

use crate::util::math;
use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::params::BasePose;
use crate::deepracer::{MAX_STEERING_DEG, clip_command, clip_steering_deg};
use crate::raceline::CarLimits;

/// The rear axle in the base_link frame (SIM urdf: rear wheels at x = −0.081663).
pub const REAR_AXLE_IN_CAR_M: f64 = -0.081663;

/// The car's constants, every one tunable; the defaults are the fit to a real log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CarModel {
    /// Rear to front axle (SIM urdf 0.163974 m).
    pub wheelbase_m: f64,
    /// τ_v of the speed lag.
    pub speed_time_constant_secs: f64,
    /// g: the held speed over the command.
    pub speed_gain: f64,
    /// τ_δ of the steering response.
    pub steering_time_constant_secs: f64,
    /// K_us in `κ = tan δ / (L + K_us·v²)`, s²/m.
    pub understeer_s2_per_m: f64,
    /// a_max: the grip limit on v²·|κ|.
    pub max_lateral_accel_mps2: f64,
    /// ω_max: the limit on the yaw rate v·|κ|.
    pub max_yaw_rate_radps: f64,
    /// Physics substeps per 1/15 s step (the simulator's controllers run at 60 Hz).
    pub substeps: u32,
}

impl Default for CarModel {
    /// Fitted to the console evaluation log (`reward-studio calibrate --log
    /// ../shared/logs/console-evaluation-simtrace-0-iteration.csv`, README "Car model"): the
    /// mean 1-s open-loop position error falls from 0.64 m (plain kinematic bicycle) to 0.089 m.
    fn default() -> Self {
        Self {
            wheelbase_m: 0.163974,
            speed_time_constant_secs: 0.238,
            speed_gain: 1.018,
            steering_time_constant_secs: 0.548,
            understeer_s2_per_m: 0.0636,
            max_lateral_accel_mps2: 2.30,
            max_yaw_rate_radps: 27.7,
            substeps: 4,
        }
    }
}

/// The car's dynamic state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CarState {
    pub pose: BasePose,
    /// Actual forward speed of the rear axle.
    pub speed_mps: f64,
    /// Actual wheel angle (+ = left).
    pub steering_rad: f64,
}

impl CarState {
    pub fn at_rest(pose: BasePose) -> Self {
        Self {
            pose,
            speed_mps: 0.0,
            steering_rad: 0.0,
        }
    }

    /// Every field's bits, for comparing states exactly (`==` equates −0 and 0).
    pub fn bits(&self) -> [u64; 5] {
        [
            self.pose.position_m.x,
            self.pose.position_m.y,
            self.pose.yaw_rad,
            self.speed_mps,
            self.steering_rad,
        ]
        .map(f64::to_bits)
    }
}

/// The share of the way a first-order lag of time constant `tau_secs` moves in `h_secs`.
fn lag_blend(h_secs: f64, tau_secs: f64) -> f64 {
    1.0 - math::exp(-h_secs / tau_secs.max(1e-6))
}

impl CarModel {
    /// The path curvature (1/m, + = left) at wheel angle `steering_rad` and speed `speed_mps`.
    pub fn curvature_per_m(&self, steering_rad: f64, speed_mps: f64) -> f64 {
        let v2 = speed_mps * speed_mps;
        let kappa = math::tan(steering_rad) / (self.wheelbase_m + self.understeer_s2_per_m * v2);
        let grip_limit = self.max_lateral_accel_mps2 / v2.max(1e-12);
        let yaw_limit = self.max_yaw_rate_radps / speed_mps.abs().max(1e-6);
        let limit = grip_limit.min(yaw_limit);
        kappa.clamp(-limit, limit)
    }

    /// The wheel angle after `dt_secs` of steering towards `steering_command_deg` (clipped)
    /// from `steering_rad`: the steering part of [`Self::step`] alone.
    pub fn steering_response(
        &self,
        steering_rad: f64,
        steering_command_deg: f64,
        dt_secs: f64,
    ) -> f64 {
        let target = clip_steering_deg(steering_command_deg).to_radians();
        let substeps = self.substeps.max(1);
        let h = dt_secs / f64::from(substeps);
        let blend = lag_blend(h, self.steering_time_constant_secs);
        let mut delta = steering_rad;
        for _ in 0..substeps {
            delta += (target - delta) * blend;
        }
        delta
    }

    /// The largest |κ| the car drives at `speed_mps` with full steering (±30°): the tightest
    /// turn it can make at that speed is `1 / max_curvature_per_m`.
    pub fn max_curvature_per_m(&self, speed_mps: f64) -> f64 {
        self.curvature_per_m(MAX_STEERING_DEG.to_radians(), speed_mps)
            .abs()
    }

    /// What the racing line's speed profile needs of this car, with commands between
    /// `floor_command_mps` and `top_command_mps` (an action space's range; both clipped to
    /// DeepRacer's 0.1–4 m/s).
    pub fn limits(&self, floor_command_mps: f64, top_command_mps: f64) -> CarLimits {
        let (floor, _) = clip_command(floor_command_mps, 0.0);
        let (top, _) = clip_command(top_command_mps, 0.0);
        CarLimits {
            max_lateral_accel_mps2: self.max_lateral_accel_mps2,
            max_yaw_rate_radps: self.max_yaw_rate_radps,
            wheelbase_m: self.wheelbase_m,
            understeer_s2_per_m: self.understeer_s2_per_m,
            max_steering_rad: MAX_STEERING_DEG.to_radians(),
            top_speed_mps: self.speed_gain * top.max(floor),
            floor_speed_mps: self.speed_gain * floor,
            speed_time_constant_secs: self.speed_time_constant_secs,
            speed_gain: self.speed_gain,
        }
    }

    /// Advance `state` by `dt_secs` under the commanded speed and steering (clipped here).
    pub fn step(
        &self,
        state: &CarState,
        speed_command_mps: f64,
        steering_command_deg: f64,
        dt_secs: f64,
    ) -> CarState {
        self.stepper(dt_secs)
            .step(state, speed_command_mps, steering_command_deg)
    }

    /// [`Self::step`] for a fixed `dt_secs`, with what depends only on the model and the step
    /// worked out once (the simulator's 15 Hz loop makes one per episode).
    pub fn stepper(&self, dt_secs: f64) -> CarStepper {
        let substeps = self.substeps.max(1);
        let h_secs = dt_secs / f64::from(substeps);
        CarStepper {
            model: self.clone(),
            substeps,
            h_secs,
            speed_blend: lag_blend(h_secs, self.speed_time_constant_secs),
            steering_blend: lag_blend(h_secs, self.steering_time_constant_secs),
        }
    }
}

/// A [`CarModel`] bound to one step length.
#[derive(Clone, Debug, PartialEq)]
pub struct CarStepper {
    model: CarModel,
    substeps: u32,
    h_secs: f64,
    speed_blend: f64,
    steering_blend: f64,
}

impl CarStepper {
    /// The model this stepper steps.
    pub fn model(&self) -> &CarModel {
        &self.model
    }

    /// Advance `state` by one step under the commanded speed and steering (clipped here).
    pub fn step(
        &self,
        state: &CarState,
        speed_command_mps: f64,
        steering_command_deg: f64,
    ) -> CarState {
        self.step_carrying(
            state,
            speed_command_mps,
            steering_command_deg,
            &mut HeadingCache::default(),
        )
    }

    /// [`Self::step`], the same bits, for a caller that steps one car on: `heading` keeps the
    /// sine and cosine the step ended on, which are the next step's start whenever wrapping
    /// left the yaw's bits alone (one `sin_cos` of a step's five).
    pub fn step_carrying(
        &self,
        state: &CarState,
        speed_command_mps: f64,
        steering_command_deg: f64,
        heading: &mut HeadingCache,
    ) -> CarState {
        let (speed_cmd, steering_cmd_deg) = clip_command(speed_command_mps, steering_command_deg);
        let target_speed = self.model.speed_gain * speed_cmd;
        let target_steering = steering_cmd_deg.to_radians();
        let mut s = *state;
        // The heading's sine and cosine carry from one substep's end to the next's start.
        let mut sin_cos = heading.sin_cos(s.pose.yaw_rad);
        let mut end_yaw_rad = s.pose.yaw_rad;
        for _ in 0..self.substeps {
            s.speed_mps += (target_speed - s.speed_mps) * self.speed_blend;
            s.steering_rad += (target_steering - s.steering_rad) * self.steering_blend;
            let kappa = self.model.curvature_per_m(s.steering_rad, s.speed_mps);
            (s.pose, sin_cos, end_yaw_rad) =
                arc_step(s.pose, sin_cos, kappa, s.speed_mps * self.h_secs);
        }
        heading.remember(end_yaw_rad, sin_cos);
        s
    }
}

/// The sine and cosine of one yaw, known by its bits: a step's last `sin_cos` is of the yaw it
/// ends on before wrapping, and the next step starts from the wrapped yaw — the same bits
/// except when the car crosses ±π, so [`CarStepper::step_carrying`] asks `sin_cos` again only
/// then (the same function of the same bits gives the same bits).
#[derive(Clone, Copy, Debug, Default)]
pub struct HeadingCache(Option<(u64, (f64, f64))>);

impl HeadingCache {
    /// `math::sin_cos(yaw_rad)`, from the cache when it holds this very yaw.
    pub fn sin_cos(&mut self, yaw_rad: f64) -> (f64, f64) {
        match self.0 {
            Some((bits, sin_cos)) if bits == yaw_rad.to_bits() => sin_cos,
            _ => {
                let sin_cos = math::sin_cos(yaw_rad);
                self.remember(yaw_rad, sin_cos);
                sin_cos
            }
        }
    }

    fn remember(&mut self, yaw_rad: f64, sin_cos: (f64, f64)) {
        self.0 = Some((yaw_rad.to_bits(), sin_cos));
    }
}

/// Move base_link so that the rear axle travels `distance_m` along an arc of curvature
/// `kappa_per_m` (a straight line for κ ≈ 0).
pub fn advance_on_arc(pose: BasePose, kappa_per_m: f64, distance_m: f64) -> BasePose {
    arc_step(pose, math::sin_cos(pose.yaw_rad), kappa_per_m, distance_m).0
}

/// [`advance_on_arc`] given the sine and cosine of the start yaw; also returns those of the
/// end yaw before wrapping, and that yaw, for the next substep.
fn arc_step(
    pose: BasePose,
    (sin0, cos0): (f64, f64),
    kappa_per_m: f64,
    distance_m: f64,
) -> (BasePose, (f64, f64), f64) {
    let yaw = pose.yaw_rad;
    let dyaw = kappa_per_m * distance_m;
    let end_yaw = yaw + dyaw;
    let (sin1, cos1) = math::sin_cos(end_yaw);
    // The rear axle: base_link + R(yaw)·(REAR_AXLE_IN_CAR_M, 0).
    let rear = pose.position_m + DVec2::new(cos0, sin0) * REAR_AXLE_IN_CAR_M;
    let rear_next = if dyaw.abs() < 1e-9 {
        // The chord of a tiny arc: the direction of the mid-heading (to second order).
        rear + DVec2::new(cos0 + cos1, sin0 + sin1).normalize_or_zero() * distance_m
    } else {
        rear + DVec2::new(sin1 - sin0, cos0 - cos1) / kappa_per_m
    };
    let next = BasePose {
        position_m: rear_next - DVec2::new(cos1, sin1) * REAR_AXLE_IN_CAR_M,
        yaw_rad: wrap_angle_rad(end_yaw),
    };
    (next, (sin1, cos1), end_yaw)
}

/// An angle wrapped to (−π, π].
pub fn wrap_angle_rad(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = math::rem_euclid(angle_rad, TAU);
    if wrapped > PI { wrapped - TAU } else { wrapped }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_steering_is_limited_by_the_wheels_when_slow_and_by_the_grip_at_speed() {
        let model = CarModel::default();
        let slow = (30.0f64).to_radians().tan() / (0.163974 + 0.0636 * 0.25);
        assert!((model.max_curvature_per_m(0.5) - slow).abs() < 1e-12);
        assert!((model.max_curvature_per_m(4.0) - 2.3 / 16.0).abs() < 1e-15);
    }

    #[test]
    fn steady_turn_has_the_kinematic_radius_at_low_speed() {
        // δ = 10°, no understeer, grip not reached at 0.5 m/s: R = L / tan δ = 0.92995 m.
        let model = CarModel {
            speed_time_constant_secs: 1e-6,
            steering_time_constant_secs: 1e-6,
            understeer_s2_per_m: 0.0,
            max_lateral_accel_mps2: 100.0,
            ..CarModel::default()
        };
        let r = model.wheelbase_m / 10f64.to_radians().tan();
        let mut car = CarState::at_rest(BasePose {
            position_m: DVec2::ZERO,
            yaw_rad: 0.0,
        });
        // Drive a quarter turn and compare the rear axle's position with the circle.
        let mut rear_points = Vec::new();
        for _ in 0..60 {
            car = model.step(&car, 0.5, 10.0, 1.0 / 15.0);
            rear_points.push(car.pose.world_from_car(DVec2::new(REAR_AXLE_IN_CAR_M, 0.0)));
        }
        let centre = DVec2::new(REAR_AXLE_IN_CAR_M, r);
        for p in &rear_points[2..] {
            assert!(
                (p.distance(centre) - r).abs() < 1e-3,
                "{}",
                p.distance(centre)
            );
        }
    }

    #[test]
    fn grip_limits_the_turn_at_speed() {
        // At 3 m/s with a_max = 4: |κ| ≤ 4/9, R ≥ 2.25 m however hard the wheels turn.
        let model = CarModel {
            max_lateral_accel_mps2: 4.0,
            ..CarModel::default()
        };
        let kappa = model.curvature_per_m(30f64.to_radians(), 3.0);
        assert!((kappa - 4.0 / 9.0).abs() < 1e-12);
        // Understeer widens the turn: κ = tan 10° / (L + 0.05·1).
        let model = CarModel {
            understeer_s2_per_m: 0.05,
            max_lateral_accel_mps2: 100.0,
            ..CarModel::default()
        };
        let kappa = model.curvature_per_m(10f64.to_radians(), 1.0);
        assert!((kappa - 10f64.to_radians().tan() / (0.163974 + 0.05)).abs() < 1e-12);
    }

    #[test]
    fn commands_are_clipped_like_the_simulator() {
        assert_eq!(clip_command(5.0, 45.0), (4.0, 30.0));
        assert_eq!(clip_command(0.0, -45.0), (0.1, -30.0));
        assert_eq!(clip_command(f64::NAN, f64::INFINITY), (0.1, 0.0));
        assert!((wrap_angle_rad(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    /// Stepping on with the heading carried gives every bit that stepping afresh gives: turns
    /// both ways at full and partial lock with changing commands, through dozens of
    /// crossings of ±π (where wrapping changes the yaw's bits and the cache must miss).
    #[test]
    fn carrying_the_heading_changes_no_bit() {
        let stepper = CarModel::default().stepper(1.0 / 15.0);
        let mut afresh = CarState::at_rest(BasePose {
            position_m: DVec2::new(0.3, -1.2),
            yaw_rad: 3.1,
        });
        let mut carried = afresh;
        let mut heading = HeadingCache::default();
        let mut crossings = 0;
        for k in 0..6000 {
            let steering_deg = [30.0, 17.5, -30.0, -4.25][k / 1500] + (k % 7) as f64 * 0.1;
            let speed_mps = 0.5 + (k % 11) as f64 * 0.3;
            let next = stepper.step(&afresh, speed_mps, steering_deg);
            carried = stepper.step_carrying(&carried, speed_mps, steering_deg, &mut heading);
            assert_eq!(carried.bits(), next.bits(), "step {k}");
            if (next.pose.yaw_rad - afresh.pose.yaw_rad).abs() > std::f64::consts::PI {
                crossings += 1;
            }
            afresh = next;
        }
        assert!(crossings >= 50, "{crossings} crossings of ±π");
        // A yaw the cache holds comes back as sin_cos's own bits; another is asked for.
        let mut cache = HeadingCache::default();
        for yaw in [0.7, 0.7, -2.9, 0.7] {
            let (sin, cos) = cache.sin_cos(yaw);
            let (want_sin, want_cos) = math::sin_cos(yaw);
            assert_eq!(
                (sin.to_bits(), cos.to_bits()),
                (want_sin.to_bits(), want_cos.to_bits())
            );
        }
    }

    #[test]
    fn wrapping_gives_the_bits_rem_euclid_gives() {
        use std::f64::consts::{PI, TAU};
        let by_rem_euclid = |x: f64| {
            let w = x.rem_euclid(TAU);
            if w > PI { w - TAU } else { w }
        };
        let mut angles = vec![
            0.0,
            -0.0,
            PI,
            -PI,
            TAU,
            -TAU,
            TAU.next_down(),
            (-TAU).next_up(),
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut x = 0.1234_f64;
        for _ in 0..10_000 {
            x = (x * 7919.0 + 0.577).fract();
            angles.push((x - 0.5) * 8.0 * TAU);
            angles.push((x - 0.5) * 2.0 * PI);
        }
        for a in angles {
            assert_eq!(
                wrap_angle_rad(a).to_bits(),
                by_rem_euclid(a).to_bits(),
                "{a:e}"
            );
        }
    }
}
