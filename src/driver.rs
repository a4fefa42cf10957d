//! Drivers: what chooses the action at each step. One small trait, so that policies plug in.
//!
//! - [`PurePursuit`]: steer at a point `lookahead_m` ahead on a line (the centre line unless a
//!   racing line is given), with a constant speed or a curvature-based speed plan, mapped onto
//!   the action space in use.
//! - [`Greedy`]: the action with the highest reward over this call and the next (one step of
//!   look-ahead, the action held) — it shows what the reward literally pays for.
//!
//! Replaying a log is not a driver (the poses come from the log): see [`crate::replay`].

use crate::math;
use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::action_space::{Action, ActionSpace};
use crate::car::{CarModel, CarState, REAR_AXLE_IN_CAR_M};
use crate::params::ParamsBuilder;
use crate::polyline::Polyline;
use crate::reward::RewardEngine;
use crate::simulator::STEP_SECS;
use crate::track::Track;

/// What a driver may look at when it chooses the action of a step.
pub struct DriverView<'a> {
    pub track: &'a Track,
    pub model: &'a CarModel,
    pub action_space: &'a ActionSpace,
    /// The car as it will be read at this step.
    pub car: &'a CarState,
    /// The episode's params state before this step (clone it to look ahead).
    pub builder: &'a ParamsBuilder<'a>,
    /// The reward function's state before this step (clone it to look ahead).
    pub engine: &'a RewardEngine,
    /// This step's `steps` (1 on PREPARE).
    pub steps: f64,
    /// The action of the previous moving step.
    pub last_action: Option<Action>,
}

pub trait Driver {
    fn act(&mut self, view: &DriverView<'_>) -> Action;
}

/// Plays back a list of actions, one per step, from the first (cycling when it runs out): a
/// recorded episode driven again, e.g. under another car model or for benchmarks.
#[derive(Clone, Debug)]
pub struct Recorded {
    pub actions: Vec<Action>,
    next: usize,
}

impl Recorded {
    pub fn new(actions: Vec<Action>) -> Self {
        Self { actions, next: 0 }
    }
}

impl Driver for Recorded {
    fn act(&mut self, _: &DriverView<'_>) -> Action {
        let action = self
            .actions
            .get(self.next % self.actions.len().max(1))
            .copied()
            .unwrap_or(Action {
                steering_angle_deg: 0.0,
                speed_mps: 0.0,
            });
        self.next += 1;
        action
    }
}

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
            crate::geometry::menger_curvature(at(s - SPACING_M), at(s), at(s + SPACING_M))
                .map_or(0.0, f64::abs)
        })
        .fold(0.0, f64::max)
}

/// The action with the highest reward over the next `horizon_steps` calls when held (this call
/// included): what the reward literally pays for, a short look-ahead deep. Ties go to the
/// action closest to the previous steering, then to the earlier candidate. Continuous spaces
/// are searched on a grid.
#[derive(Clone, Debug)]
pub struct Greedy {
    pub steering_count: usize,
    pub speed_count: usize,
    pub horizon_steps: u32,
}

impl Default for Greedy {
    fn default() -> Self {
        Self {
            steering_count: 11,
            speed_count: 3,
            horizon_steps: 5,
        }
    }
}

impl Greedy {
    /// The summed reward of holding `action` from this step.
    fn score(&self, view: &DriverView<'_>, action: Action) -> f64 {
        let mut builder = view.builder.clone();
        let mut engine = view.engine.clone();
        let mut car = *view.car;
        let mut steps = view.steps;
        let mut total = 0.0;
        for _ in 0..self.horizon_steps.max(1) {
            let params = builder.params(
                &car.pose,
                action.speed_mps,
                action.steering_angle_deg,
                steps,
                None,
            );
            if steps >= 2.0 {
                total += engine.reward(&params).total;
                car = view
                    .model
                    .step(&car, action.speed_mps, action.steering_angle_deg, STEP_SECS);
            }
            if params.is_offtrack {
                break;
            }
            steps += 1.0;
        }
        total
    }
}

impl Driver for Greedy {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        let previous_steering = view.last_action.map_or(0.0, |a| a.steering_angle_deg);
        let mut best: Option<(f64, f64, Action)> = None;
        for action in view
            .action_space
            .candidates(self.steering_count, self.speed_count)
        {
            let score = self.score(view, action);
            let change = (action.steering_angle_deg - previous_steering).abs();
            let better = match best {
                None => true,
                Some((best_score, best_change, _)) => {
                    score > best_score + 1e-12
                        || ((score - best_score).abs() <= 1e-12 && change < best_change)
                }
            };
            if better {
                best = Some((score, change, action));
            }
        }
        best.map_or(
            Action {
                steering_angle_deg: 0.0,
                speed_mps: 1.0,
            },
            |(_, _, a)| a,
        )
    }
}
