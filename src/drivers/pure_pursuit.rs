//! [`PurePursuit`]: steer at a point ahead on a line, at a constant or curvature-based speed.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::geom::polyline::Polyline;
use crate::sim::car::{CarModel, CarState, REAR_AXLE_IN_CAR_M};
use crate::sim::{Driver, DriverView};
use crate::track::Track;
use crate::util::math;

/// How pure pursuit chooses its speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
pub enum SpeedPlan {
    Constant {
        speed_mps: f64,
    },
    /// v = min(max_speed, √(a_lat / κ_max)) with κ_max the largest |κ| of the line within
    /// `preview_m` ahead.
    Curvature {
        max_speed_mps: f64,
        max_lateral_accel_mps2: f64,
        preview_m: f64,
    },
}

/// Pure pursuit on a closed line, with delay compensation: the geometry is computed from the
/// pose the car will have after `prediction_secs` under its last command (the real car's
/// steering responds slowly, [`CarModel::steering_time_constant_secs`]), and the command leads
/// the wheel angle by `steering_lead` (1 = none) so that the lagging wheels reach the wanted
/// angle sooner.
#[derive(Clone, Debug)]
pub struct PurePursuit {
    pub lookahead_m: f64,
    pub speed_plan: SpeedPlan,
    /// The line to follow (`None`: the track's centre line).
    pub line: Option<Polyline>,
    pub prediction_secs: f64,
    pub steering_lead: f64,
    /// The segment of the last projection (a hint for the next).
    last_segment: Option<usize>,
}

impl Default for PurePursuit {
    fn default() -> Self {
        Self::new(
            0.5,
            SpeedPlan::Curvature {
                max_speed_mps: 4.0,
                max_lateral_accel_mps2: 2.0,
                preview_m: 1.0,
            },
        )
    }
}

impl PurePursuit {
    pub fn new(lookahead_m: f64, speed_plan: SpeedPlan) -> Self {
        Self {
            lookahead_m,
            speed_plan,
            line: None,
            // Tuned on the fitted car: with these, pure pursuit laps all 91 built-in tracks from
            // the start line at the default speed plan; without prediction 10 of 24 test laps
            // fail (README "Car model").
            prediction_secs: 0.3,
            steering_lead: 1.5,
            last_segment: None,
        }
    }

    pub fn with_line(mut self, line: Polyline) -> Self {
        self.line = Some(line);
        self
    }

    /// The point the car steers at, for drawing.
    pub fn target_point_m(&mut self, track: &Track, car: &CarState) -> DVec2 {
        self.target(track, car).1
    }

    /// (s of the rear axle on the line, the target point).
    fn target(&mut self, track: &Track, car: &CarState) -> (f64, DVec2) {
        let line = self.line.as_ref().unwrap_or(track.centre_line());
        let rear = car.pose.world_from_car(DVec2::new(REAR_AXLE_IN_CAR_M, 0.0));
        let projection = match self.last_segment {
            Some(hint) if hint + 1 < line.points_m().len() => line.project_near(rear, hint),
            _ => line.project(rear),
        };
        self.last_segment = Some(projection.segment);
        let length = line.length_m();
        let s = projection.s_m;
        let target = line.interpolate((s + self.lookahead_m.max(0.05)).rem_euclid(length));
        (s, target)
    }

    fn wanted(&mut self, track: &Track, model: &CarModel, car: &CarState) -> Action {
        let (s, target) = self.target(track, car);
        let rear = car.pose.world_from_car(DVec2::new(REAR_AXLE_IN_CAR_M, 0.0));
        let to_target = target - rear;
        let heading = DVec2::new(math::cos(car.pose.yaw_rad), math::sin(car.pose.yaw_rad));
        // Angle from the heading to the target: perp_dot/dot atan2 (exact, unlike angle_to).
        let alpha = math::atan2(heading.perp_dot(to_target), heading.dot(to_target));
        let distance = to_target.length().max(1e-6);
        let steering_rad = math::atan2(2.0 * model.wheelbase_m * math::sin(alpha), distance);
        let speed_mps = match &self.speed_plan {
            SpeedPlan::Constant { speed_mps } => *speed_mps,
            SpeedPlan::Curvature {
                max_speed_mps,
                max_lateral_accel_mps2,
                preview_m,
            } => {
                let line = self.line.as_ref().unwrap_or(track.centre_line());
                let kappa = max_curvature_ahead(line, s, *preview_m);
                if kappa > 1e-9 {
                    (max_lateral_accel_mps2 / kappa).sqrt().min(*max_speed_mps)
                } else {
                    *max_speed_mps
                }
            }
        };
        Action {
            steering_angle_deg: steering_rad.to_degrees(),
            speed_mps,
        }
    }
}

impl Driver for PurePursuit {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        let mut predicted = *view.car;
        if let Some(last) = view.last_action {
            let steps = (self.prediction_secs.max(0.0) / STEP_SECS).round() as u32;
            for _ in 0..steps {
                predicted = view.model.step(
                    &predicted,
                    last.speed_mps,
                    last.steering_angle_deg,
                    STEP_SECS,
                );
            }
        }
        let mut wanted = self.wanted(view.track, view.model, &predicted);
        let now_deg = predicted.steering_rad.to_degrees();
        wanted.steering_angle_deg =
            now_deg + (wanted.steering_angle_deg - now_deg) * self.steering_lead;
        view.action_space.nearest(wanted)
    }
}

/// The largest |κ| of a closed line between `s_m` and `s_m + preview_m`, from circles through
/// points 0.25 m apart along it.
pub fn max_curvature_ahead(line: &Polyline, s_m: f64, preview_m: f64) -> f64 {
    const SPACING_M: f64 = 0.25;
    let length = line.length_m();
    let at = |s: f64| line.interpolate(s.rem_euclid(length));
    let samples = (preview_m.max(0.0) / SPACING_M).ceil() as usize + 1;
    (0..samples)
        .map(|i| {
            let s = s_m + i as f64 * SPACING_M;
            crate::geom::segment::menger_curvature(at(s - SPACING_M), at(s), at(s + SPACING_M))
                .map_or(0.0, f64::abs)
        })
        .fold(0.0, f64::max)
}
