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
//! | … | `object_<k>_proximity` | with `objects` in the spec: 1 − the gap along the centre line from the front point to the k-th nearest object in the window (from `behind_m` behind to `range_m` ahead) over `range_m`, 1 while alongside it; 0 for none |
//! | … | `object_<k>_side` | that proximity times the object's signed offset from the centre line (+ = left) over the local half-width |
//! | … | `object_<k>_free_lane` | with `free_lane` in the spec: that proximity times the lateral way from the car to the lane the object leaves free — the centre of the other lane, a quarter of the width from the centre line on the side away from the object — over the local half-width (+ = to the left) |
//!
//! The object entries read the objects as the step's `params` see them (a bot one step late),
//! nearest first. A spec without `objects`, as every policy file before objects
//! were seen, is blind to them.
//! ```
//! use reward_studio::{deepracer::params::BasePose, sim::car::CarState, track::catalog};
//! use reward_studio::policy::observation::{ObservationSpec, Observer};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let observer = Observer::new(&track, &ObservationSpec::default());
//! let car = CarState::at_rest(BasePose::spawn(&track, 0.0));
//! let obs = observer.observe(&car, None, &mut None, None);
//! assert_eq!(obs.len(), ObservationSpec::default().len());
//! assert!(obs[0].abs() < 0.5); // spawned on the centre line
//! ```

use crate::util::math;
use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::action_space::Action;
use crate::deepracer::objects::Scene;
use crate::deepracer::params::FRONT_POINT_OFFSET_M;
use crate::sim::car::{CarState, wrap_angle_rad};
use crate::track::Track;

/// Which curvature look-aheads the observation holds, and whether it sees objects (the rest
/// of the vector is fixed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationSpec {
    pub curvature_ahead_m: Vec<f64>,
    /// The objects the policy sees; `None` (and absent from older files): none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objects: Option<ObjectsSeen>,
}

/// How many of the objects near the car the observation holds, and how far it looks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectsSeen {
    /// Objects held (the nearest in the window first), 1 to [`MAX_OBJECTS_SEEN`].
    pub count: usize,
    /// How far ahead along the centre line an object is seen (m, in (0, 20]).
    pub range_m: f64,
    /// How far behind the front point an object still counts as alongside (m, in [0, 2]).
    pub behind_m: f64,
    /// Each object also gives `object_<k>_free_lane`, the way to the free lane (absent from
    /// files written before it: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub free_lane: bool,
}

impl Default for ObjectsSeen {
    /// The next two objects within 2.5 m ahead, and one being passed (the car's body is about
    /// 0.45 m behind its front point's 0.14 m lead, a box 0.4 m long), with the way to each
    /// one's free lane.
    fn default() -> Self {
        Self {
            count: 2,
            range_m: 2.5,
            behind_m: 0.5,
            free_lane: true,
        }
    }
}

impl ObjectsSeen {
    /// The entries of each object.
    pub fn per_object(&self) -> usize {
        if self.free_lane { 3 } else { 2 }
    }
}

/// The most objects an observation holds.
pub const MAX_OBJECTS_SEEN: usize = 4;

impl Default for ObservationSpec {
    fn default() -> Self {
        Self {
            curvature_ahead_m: vec![0.3, 0.8, 1.5],
            objects: None,
        }
    }
}

impl ObservationSpec {
    /// The default spec, seeing objects when `sees_objects` (a track with boxes or bots).
    pub fn seeing_objects(sees_objects: bool) -> Self {
        Self {
            objects: sees_objects.then(ObjectsSeen::default),
            ..Self::default()
        }
    }

    pub fn len(&self) -> usize {
        2 + self.curvature_ahead_m.len() + 3 + self.objects.map_or(0, |o| o.count * o.per_object())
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
        if let Some(seen) = self.objects {
            for k in 0..seen.count {
                names.push(format!("object_{k}_proximity"));
                names.push(format!("object_{k}_side"));
                if seen.free_lane {
                    names.push(format!("object_{k}_free_lane"));
                }
            }
        }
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
            None => match self.objects {
                Some(o) if !(1..=MAX_OBJECTS_SEEN).contains(&o.count) => {
                    Err(ObservationProblem::ObjectCount { count: o.count })
                }
                Some(o) if !(o.range_m > 0.0 && o.range_m <= 20.0) => {
                    Err(ObservationProblem::ObjectRange { range_m: o.range_m })
                }
                Some(o) if !(o.behind_m >= 0.0 && o.behind_m <= 2.0) => {
                    Err(ObservationProblem::ObjectBehind {
                        behind_m: o.behind_m,
                    })
                }
                _ => Ok(()),
            },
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
    /// `objects.count` not in 1..=[`MAX_OBJECTS_SEEN`].
    ObjectCount {
        count: usize,
    },
    /// `objects.range_m` not in (0, 20] m.
    ObjectRange {
        range_m: f64,
    },
    /// `objects.behind_m` not in [0, 2] m.
    ObjectBehind {
        behind_m: f64,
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
            Self::ObjectCount { count } => write!(
                f,
                "observation.objects.count is {count}, not 1 to {MAX_OBJECTS_SEEN}"
            ),
            Self::ObjectRange { range_m } => write!(
                f,
                "observation.objects.range_m = {range_m} is outside (0, 20] m"
            ),
            Self::ObjectBehind { behind_m } => write!(
                f,
                "observation.objects.behind_m = {behind_m} is outside [0, 2] m"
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

    /// The observation of `car` among the objects of `scene` (what the step's `params` see;
    /// `None` on an empty track); `hint` keeps the last centre-line segment between calls.
    ///
    /// Every entry is finite.
    pub fn observe(
        &self,
        car: &CarState,
        last_action: Option<Action>,
        hint: &mut Option<usize>,
        scene: Option<&Scene>,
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
        if let Some(seen) = self.spec.objects {
            // (gap, signed offset) of each object in the window, nearest first.
            let near: Vec<(f64, f64)> = scene.map_or_else(Vec::new, |scene| {
                scene
                    .near(projection.s_m, length_m, seen.behind_m, seen.range_m)
                    .into_iter()
                    .map(|(i, gap_m)| (gap_m, scene.offset_m(i)))
                    .collect()
            });
            for k in 0..seen.count {
                match near.get(k) {
                    Some(&(gap_m, offset_m)) => {
                        let proximity = 1.0 - gap_m.max(0.0) / seen.range_m;
                        let object = offset_m / half_width_m;
                        obs.push(proximity);
                        obs.push(proximity * object);
                        if seen.free_lane {
                            // The lanes are a quarter of the width (half the half-width) out.
                            let free = if object > 0.0 || (object == 0.0 && offset < 0.0) {
                                -0.5
                            } else {
                                0.5
                            };
                            obs.push(proximity * (free - offset));
                        }
                    }
                    None => obs.extend(std::iter::repeat_n(0.0, seen.per_object())),
                }
            }
        }
        for x in &mut obs {
            if !x.is_finite() {
                *x = 0.0;
            }
            *x = x.clamp(-10.0, 10.0);
        }
        obs
    }
}
