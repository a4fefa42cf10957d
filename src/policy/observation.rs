//! The observation a policy sees: only what the car could know about itself and the track
//! ahead, scaled to about [−1, 1].
//!
//! | index | name | value |
//! |---|---|---|
//! | 0 | `offset` | signed distance of the front point from the centre line (+ = left) over the local half-width |
//! | 1 | `heading_error` | car yaw minus the centre line's direction at the front point, radians, wrapped to (−π, π], over π/2 |
//! | 2… | `curvature_ahead_<d>m` | signed centre-line curvature d metres ahead of the front point (+ = left), times 0.5 m (one entry per look-ahead distance) |
//! | … | `speed` | the car's speed over 4 m/s |
//! | … | `previous_steering` | the previous commanded steering over 30° |
//! | … | `progress_rate` | the speed along the centre line's direction over 4 m/s (negative when driving backwards) |
//!
//! ```
//! use reward_studio::{deepracer::params::BasePose, sim::car::CarState, track::catalog};
//! use reward_studio::policy::observation::{ObservationSpec, Observer};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let observer = Observer::new(&track, &ObservationSpec::default());
//! let car = CarState::at_rest(BasePose::spawn(&track, 0.0));
//! let obs = observer.observe(&car, None, &mut None);
//! assert_eq!(obs.len(), ObservationSpec::default().len());
//! assert!(obs[0].abs() < 0.5); // spawned on the centre line
//! ```

use crate::util::math;
use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::action_space::Action;
use crate::deepracer::params::FRONT_POINT_OFFSET_M;
use crate::sim::car::{CarState, wrap_angle_rad};
use crate::track::Track;

/// Which curvature look-aheads the observation holds (the rest of the vector is fixed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationSpec {
    pub curvature_ahead_m: Vec<f64>,
}

impl Default for ObservationSpec {
    fn default() -> Self {
        Self {
            curvature_ahead_m: vec![0.3, 0.8, 1.5],
        }
    }
}

impl ObservationSpec {
    pub fn len(&self) -> usize {
        2 + self.curvature_ahead_m.len() + 3
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// The names of the entries, in order.
    pub fn names(&self) -> Vec<String> {
        let mut names = vec!["offset".to_owned(), "heading_error".to_owned()];
        names.extend(
            self.curvature_ahead_m
                .iter()
                .map(|d| format!("curvature_ahead_{d}m")),
        );
        names.extend(["speed", "previous_steering", "progress_rate"].map(str::to_owned));
        names
    }

    /// The first problem with the spec: too many look-aheads, or one not in (0, 20] m.
    pub fn validate(&self) -> Result<(), ObservationProblem> {
        let count = self.curvature_ahead_m.len();
        if count > MAX_LOOK_AHEADS {
            return Err(ObservationProblem::TooManyLookAheads { count });
        }
        match self
            .curvature_ahead_m
            .iter()
            .position(|d| !(*d > 0.0 && *d <= 20.0))
        {
            Some(index) => Err(ObservationProblem::LookAheadOutOfRange {
                index,
                distance_m: self.curvature_ahead_m[index],
            }),
            None => Ok(()),
        }
    }
}

/// The most curvature look-aheads an observation takes.
pub const MAX_LOOK_AHEADS: usize = 16;

/// What is wrong with an observation spec.
#[derive(Clone, Debug, PartialEq)]
pub enum ObservationProblem {
    TooManyLookAheads {
        count: usize,
    },
    /// A look-ahead distance not in (0, 20] m.
    LookAheadOutOfRange {
        index: usize,
        distance_m: f64,
    },
}

impl std::fmt::Display for ObservationProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooManyLookAheads { count } => write!(
                f,
                "observation.curvature_ahead_m has {count} entries, at most {MAX_LOOK_AHEADS}"
            ),
            Self::LookAheadOutOfRange { index, distance_m } => write!(
                f,
                "observation.curvature_ahead_m[{index}] = {distance_m} is outside (0, 20] m"
            ),
        }
    }
}

/// The track-side tables an observation needs, built once per track.
#[derive(Clone, Debug)]
pub struct Observer<'t> {
    track: &'t Track,
    spec: ObservationSpec,
    /// Signed κ per waypoint (window 2).
    curvature_per_m: Vec<f64>,
    /// Half the inner-to-outer distance per waypoint.
    half_width_m: Vec<f64>,
}

impl<'t> Observer<'t> {
    pub fn new(track: &'t Track, spec: &ObservationSpec) -> Self {
        let half_width_m = track
            .inner_border_m()
            .iter()
            .zip(track.outer_border_m())
            .map(|(i, o)| (i.distance(*o) / 2.0).max(1e-3))
            .collect();
        Self {
            track,
            spec: spec.clone(),
            curvature_per_m: track.curvature_per_waypoint(2),
            half_width_m,
        }
    }

    pub fn spec(&self) -> &ObservationSpec {
        &self.spec
    }

    /// The observation of `car`; `hint` keeps the last centre-line segment between calls.
    ///
    /// Every entry is finite.
    pub fn observe(
        &self,
        car: &CarState,
        last_action: Option<Action>,
        hint: &mut Option<usize>,
    ) -> Vec<f64> {
        let centre = self.track.centre_line();
        let points = centre.points_m();
        let front = car
            .pose
            .world_from_car(DVec2::new(FRONT_POINT_OFFSET_M, 0.0));
        let projection = match *hint {
            Some(h) => centre.project_near(front, h),
            None => centre.project(front),
        };
        *hint = Some(projection.segment);
        let j = projection.segment.min(points.len().saturating_sub(2));
        let direction = (points[j + 1] - points[j]).normalize_or_zero();
        let to_car = front - centre.interpolate_near(projection.s_m, j);
        let side = direction.perp_dot(to_car).signum();
        let half_width_m = self.half_width_m[j].min(self.half_width_m[j + 1]);
        let offset = side * projection.distance_m / half_width_m;
        let centre_yaw = math::atan2(direction.y, direction.x);
        let heading_error = wrap_angle_rad(car.pose.yaw_rad - centre_yaw);
        let mut obs = Vec::with_capacity(self.spec.len());
        obs.push(offset);
        obs.push(heading_error / std::f64::consts::FRAC_PI_2);
        let length_m = centre.length_m();
        let arc = centre.arc_length_table_m();
        for d in &self.spec.curvature_ahead_m {
            let s = (projection.s_m + d).rem_euclid(length_m);
            let k = arc.partition_point(|a| *a <= s).clamp(1, arc.len() - 1);
            // Linear in arc length between waypoints k − 1 and k.
            let (s0, s1) = (arc[k - 1], arc[k]);
            let t = if s1 > s0 { (s - s0) / (s1 - s0) } else { 0.0 };
            let kappa = self.curvature_per_m[k - 1] * (1.0 - t) + self.curvature_per_m[k] * t;
            obs.push(kappa * 0.5);
        }
        let velocity =
            DVec2::new(math::cos(car.pose.yaw_rad), math::sin(car.pose.yaw_rad)) * car.speed_mps;
        obs.push(car.speed_mps / 4.0);
        obs.push(last_action.map_or(0.0, |a| a.steering_angle_deg / 30.0));
        obs.push(velocity.dot(direction) / 4.0);
        for x in &mut obs {
            if !x.is_finite() {
                *x = 0.0;
            }
            *x = x.clamp(-10.0, 10.0);
        }
        obs
    }
}
