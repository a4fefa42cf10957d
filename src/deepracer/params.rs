//! The DeepRacer `params` dict, computed from a car pose exactly as the simulator computes it
//! (DEEPRACER.md §4; SIM `agent_ctrl/utils.py` `set_reward_and_metrics`).
//!
//! [`ParamsBuilder`] keeps what the simulator keeps between steps of one episode (the start
//! point, the previous progress, the last projection segment) and turns each step's pose and
//! commanded action into a [`Params`] value that serialises to the very dict a reward function
//! receives.
//!
//! ```
//! use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, track::catalog};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let mut builder = ParamsBuilder::new(&track, 0.0);
//! // The car at spawn: base_link on waypoint 0, pointing at waypoint 1.
//! let pose = BasePose::spawn(&track, 0.0);
//! let params = builder.params(&pose, 1.0, -30.0, 2.0, None);
//! assert_eq!(params.closest_waypoints, [0, 1]);
//! assert!((params.progress.value() - 100.0 * 0.14 / track.length_m()).abs() < 1e-9);
//! ```

use crate::util::math;
use std::sync::Arc;

use glam::DVec2;
use serde::{Serialize, Serializer};

use crate::deepracer::objects::{ObjectKeys, Scene};
use crate::track::Track;

/// Distance from base_link to the front point P that supplies `x`, `y` and every
/// track-relative param (SIM `agent_ctrl/constants.py`).
pub const FRONT_POINT_OFFSET_M: f64 = 0.14;

/// Wheel centres in the base_link frame (x forward, y left), on the hinge axes (SIM urdf):
/// rear left, rear right, front left, front right.
pub const WHEEL_CENTRES_IN_CAR_M: [DVec2; 4] = [
    DVec2::new(-0.081663, 0.08105),
    DVec2::new(-0.081663, -0.08105),
    DVec2::new(0.082311, 0.079601),
    DVec2::new(0.082311, -0.079601),
];

/// The pose of the car's base_link (about midway between the axles) in world metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct BasePose {
    pub position_m: DVec2,
    pub yaw_rad: f64,
}

impl BasePose {
    /// The pose whose front point is `front_m` (what the logs' X, Y record) at yaw `yaw_rad`.
    pub fn from_front_point(front_m: DVec2, yaw_rad: f64) -> Self {
        let (sin, cos) = math::sin_cos(yaw_rad);
        Self {
            position_m: front_m - DVec2::new(cos, sin) * FRONT_POINT_OFFSET_M,
            yaw_rad,
        }
    }

    /// The front point P: base_link + R(yaw)·(0.14, 0).
    pub fn front_point_m(&self) -> DVec2 {
        self.world_from_car(DVec2::new(FRONT_POINT_OFFSET_M, 0.0))
    }

    /// A point given in the car frame (x forward, y left), in world coordinates.
    pub fn world_from_car(&self, point_in_car_m: DVec2) -> DVec2 {
        self.world_from_car_transform()(point_in_car_m)
    }

    /// [`Self::world_from_car`] as a function, for many points (one `sin_cos`).
    pub fn world_from_car_transform(&self) -> impl Fn(DVec2) -> DVec2 + use<> {
        self.world_from_car_transform_with(math::sin_cos(self.yaw_rad))
    }

    /// [`Self::world_from_car_transform`] from the yaw's `(sin, cos)`, for a caller that has
    /// them already.
    pub fn world_from_car_transform_with(
        &self,
        (sin, cos): (f64, f64),
    ) -> impl Fn(DVec2) -> DVec2 + use<> {
        let position_m = self.position_m;
        // Same operation order as the simulator's `x + cos·dx − sin·dy`.
        move |p: DVec2| {
            DVec2::new(
                position_m.x + cos * p.x - sin * p.y,
                position_m.y + sin * p.x + cos * p.y,
            )
        }
    }

    /// Spawn (DEEPRACER.md §5.3): base_link on the centre line at `start_fraction · L`, yaw
    /// pointing at the `next` waypoint of that point.
    pub fn spawn(track: &Track, start_fraction: f64) -> Self {
        let centre = track.centre_line();
        let s_m = start_fraction * track.length_m();
        let position_m = centre.interpolate(s_m);
        let [_, next] = track.closest_waypoints(start_fraction);
        let to_next = track.waypoints_m()[next] - position_m;
        let yaw_rad = if to_next == DVec2::ZERO {
            0.0
        } else {
            math::atan2(to_next.y, to_next.x)
        };
        Self {
            position_m,
            yaw_rad,
        }
    }
}

/// `progress` as the simulator sends it: a float, or the **int** 100 when capped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    Percent(f64),
    /// `min(raw, 100)` returned the int literal: the lap is complete.
    Capped,
}

impl Progress {
    pub fn value(self) -> f64 {
        match self {
            Self::Percent(p) => p,
            Self::Capped => 100.0,
        }
    }
}

impl Serialize for Progress {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Percent(p) => s.serialize_f64(*p),
            Self::Capped => s.serialize_u64(100),
        }
    }
}

/// The `params` dict. Field names and types are the simulator's; serialising with serde gives
/// the dict as JSON (tuples become arrays).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Params {
    pub all_wheels_on_track: bool,
    pub x: f64,
    pub y: f64,
    /// Body yaw in degrees, in [-180, 180].
    pub heading: f64,
    pub distance_from_center: f64,
    pub is_left_of_center: bool,
    pub is_offtrack: bool,
    pub is_crashed: bool,
    pub is_reversed: bool,
    pub progress: Progress,
    /// nd·L, from waypoint 0 (not from the start point).
    pub projection_distance: f64,
    /// Commanded speed, unclipped (m/s).
    pub speed: f64,
    /// Commanded steering, unclipped (degrees, + = left).
    pub steering_angle: f64,
    /// A float: 2.0 on the first call.
    pub steps: f64,
    pub track_length: f64,
    /// Local width |I* − O*| at the car (m).
    pub track_width: f64,
    #[serde(serialize_with = "serialize_points")]
    pub waypoints: Arc<[DVec2]>,
    pub closest_waypoints: [usize; 2],
    pub closest_objects: [usize; 2],
    #[serde(serialize_with = "serialize_points")]
    pub objects_location: Arc<[DVec2]>,
    pub objects_left_of_center: Vec<bool>,
    pub objects_distance: Vec<f64>,
    pub objects_distance_from_center: Vec<f64>,
    pub objects_heading: Vec<f64>,
    pub objects_speed: Vec<f64>,
    pub object_in_camera: bool,
}

/// The next object ahead of the car, as a reward should read the keys (OBJECTS.md §6):
/// `closest_objects[1]`, its gap measured from the car's own projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NextObject {
    /// Its index in the object lists.
    pub index: usize,
    /// How far ahead along the centre line: (objects_distance − projection_distance) mod
    /// track_length (m; objects_distance is a position, not a distance from the car).
    pub gap_m: f64,
    /// Its distance from the centre line, + on the left (m).
    pub offset_m: f64,
    pub left_of_center: bool,
}

impl Params {
    /// The next object ahead, `None` without objects (a time trial).
    pub fn next_object(&self) -> Option<NextObject> {
        let index = self.closest_objects[1];
        let distance_m = *self.objects_distance.get(index)?;
        let from_centre_m = *self.objects_distance_from_center.get(index)?;
        let left_of_center = *self.objects_left_of_center.get(index)?;
        Some(NextObject {
            index,
            gap_m: crate::util::math::rem_euclid(
                distance_m - self.projection_distance,
                self.track_length,
            ),
            offset_m: if left_of_center {
                from_centre_m
            } else {
                -from_centre_m
            },
            left_of_center,
        })
    }
}

fn serialize_points<S: Serializer>(points: &Arc<[DVec2]>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq as _;
    let mut seq = s.serialize_seq(Some(points.len()))?;
    for p in points.iter() {
        seq.serialize_element(&[p.x, p.y])?;
    }
    seq.end()
}

/// What the simulator keeps between the steps of one episode.
#[derive(Clone, Debug)]
pub struct ParamsBuilder<'t> {
    track: &'t Track,
    waypoints: Arc<[DVec2]>,
    /// The objects on the track (none in a time trial).
    scene: Option<Arc<Scene>>,
    /// The time trial's empty `objects_location`, shared by every step.
    no_objects: Arc<[DVec2]>,
    /// s0: the episode's start as a fraction of the lap.
    start_fraction: f64,
    /// Progress after the previous step (0 at the start and after a completed lap).
    prev_progress: f64,
    /// The centre-line segment of the previous projection: where the next search starts.
    last_segment: Option<usize>,
    is_reversed: bool,
}

impl<'t> ParamsBuilder<'t> {
    pub fn new(track: &'t Track, start_fraction: f64) -> Self {
        Self {
            track,
            waypoints: track.shared_waypoints_m().clone(),
            scene: None,
            no_objects: Arc::from([]),
            start_fraction,
            prev_progress: 0.0,
            last_segment: None,
            is_reversed: false,
        }
    }

    /// Mark the track as driven with `REVERSE_DIR` (the track itself must already be the
    /// reversed one; this sets the `is_reversed` flag).
    pub fn with_is_reversed(mut self, is_reversed: bool) -> Self {
        self.is_reversed = is_reversed;
        self
    }

    /// Put `scene`'s objects on the track: every step's object keys then describe them
    /// (OBJECTS.md §6).
    pub fn with_scene(mut self, scene: Option<Arc<Scene>>) -> Self {
        self.scene = scene;
        self
    }

    /// Move the objects to `scene` from this step on (bots move every step).
    pub fn set_scene(&mut self, scene: Option<Arc<Scene>>) {
        self.scene = scene;
    }

    /// The objects on the track, if any.
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_deref()
    }

    pub fn start_fraction(&self) -> f64 {
        self.start_fraction
    }

    /// An episode under way: `pct` was the progress after the previous step (it tells a lap
    /// behind the start from one far into the lap).
    pub fn with_prev_progress(mut self, pct: f64) -> Self {
        self.prev_progress = pct;
        self
    }

    pub fn prev_progress(&self) -> f64 {
        self.prev_progress
    }

    /// The params of one step for the car at `pose` with commanded `speed_mps` and
    /// `steering_deg`. `all_wheels_on_track` overrides the wheel test (log replay copies the
    /// logged flag; `None` computes it). Updates the episode state (prev_progress) as the
    /// simulator does after the reward call.
    pub fn params(
        &mut self,
        pose: &BasePose,
        speed_mps: f64,
        steering_deg: f64,
        steps: f64,
        all_wheels_on_track: Option<bool>,
    ) -> Params {
        let heading = math::sin_cos(pose.yaw_rad);
        self.params_with_heading(
            pose,
            heading,
            speed_mps,
            steering_deg,
            steps,
            all_wheels_on_track,
        )
    }

    /// [`Self::params`] given `math::sin_cos(pose.yaw_rad)`, for a caller that has it already
    /// (the simulator: the car step before ended on it).
    pub fn params_with_heading(
        &mut self,
        pose: &BasePose,
        (sin, cos): (f64, f64),
        speed_mps: f64,
        steering_deg: f64,
        steps: f64,
        all_wheels_on_track: Option<bool>,
    ) -> Params {
        let world_from_car = pose.world_from_car_transform_with((sin, cos));
        let front = world_from_car(DVec2::new(FRONT_POINT_OFFSET_M, 0.0));
        let wheels = WHEEL_CENTRES_IN_CAR_M.map(&world_from_car);
        let wheels_in = wheels
            .iter()
            .filter(|w| self.track.road_contains(**w))
            .count();
        let all_wheels_on_track = all_wheels_on_track.unwrap_or(wheels_in == 4);
        let is_offtrack = wheels_in == 0;
        self.params_at_front_point(
            front,
            pose.yaw_rad.to_degrees(),
            speed_mps,
            steering_deg,
            steps,
            all_wheels_on_track,
            is_offtrack,
        )
    }

    /// As [`Self::params`], from the front point P and the heading in degrees (what logs
    /// record), with the wheel flags given.
    #[expect(clippy::too_many_arguments, reason = "one argument per logged column")]
    pub fn params_at_front_point(
        &mut self,
        front_m: DVec2,
        heading_deg: f64,
        speed_mps: f64,
        steering_deg: f64,
        steps: f64,
        all_wheels_on_track: bool,
        is_offtrack: bool,
    ) -> Params {
        let track = self.track;
        let centre = track.centre_line();
        let projection = match self.last_segment {
            Some(hint) => centre.project_near(front_m, hint),
            None => centre.project(front_m),
        };
        self.last_segment = Some(projection.segment);
        let length_m = track.length_m();
        let d_m = projection.s_m;
        let nd = d_m / length_m;
        let closest_waypoints = track.closest_waypoints(nd);
        let centre_point = centre.interpolate_near(d_m, projection.segment);
        let (inner_point, outer_point) = track.border_points_m(centre_point, projection.segment);
        let d_in = front_m.distance(inner_point);
        let d_out = front_m.distance(outer_point);
        let is_ccw = track.is_ccw() != self.is_reversed;
        let objects = match &self.scene {
            Some(scene) => scene.keys_at(d_m, front_m, heading_deg.to_radians()),
            None => ObjectKeys::time_trial(self.no_objects.clone()),
        };
        let progress = progress(nd, self.start_fraction, self.prev_progress);
        self.prev_progress = match progress {
            Progress::Capped => 0.0,
            Progress::Percent(p) => p,
        };
        Params {
            all_wheels_on_track,
            x: front_m.x,
            y: front_m.y,
            heading: heading_deg,
            distance_from_center: front_m.distance(centre_point),
            // (d_in < d_out) XOR (not is_ccw).
            is_left_of_center: (d_in < d_out) == is_ccw,
            is_offtrack,
            is_crashed: false,
            is_reversed: self.is_reversed,
            progress,
            projection_distance: nd * length_m,
            speed: speed_mps,
            steering_angle: steering_deg,
            steps,
            track_length: length_m,
            track_width: inner_point.distance(outer_point),
            waypoints: self.waypoints.clone(),
            closest_waypoints,
            closest_objects: objects.closest_objects,
            objects_location: objects.objects_location,
            objects_left_of_center: objects.objects_left_of_center,
            objects_distance: objects.objects_distance,
            objects_distance_from_center: objects.objects_distance_from_center,
            objects_heading: objects.objects_heading,
            objects_speed: objects.objects_speed,
            object_in_camera: objects.object_in_camera,
        }
    }
}

/// DEEPRACER.md §4.1: progress in per cent from the start point `s0`, with the wrap rules and
/// the cap.
///
/// ```
/// use reward_studio::deepracer::params::{progress, Progress};
/// // Just past the start line on a lap that began at 95 %: wraps forward.
/// assert_eq!(progress(0.02, 0.95, 6.0).value(), 100.0 * (0.02 - 0.95) + 100.0);
/// // Backing over the start line goes negative.
/// assert!(progress(0.99, 0.0, 0.5).value() < 0.0);
/// // Crossing the line at the end of a lap caps at the int 100.
/// assert_eq!(progress(0.01, 0.0, 99.5), Progress::Capped);
/// ```
pub fn progress(nd: f64, start_fraction: f64, prev_progress: f64) -> Progress {
    let mut raw = 100.0 * (nd - start_fraction);
    if raw <= 0.0 {
        raw += 100.0;
    }
    if prev_progress > raw + 50.0 {
        raw += 100.0;
    }
    if raw > prev_progress + 50.0 {
        raw -= 100.0;
    }
    // Python's min(raw, 100) returns the int 100 only when raw > 100.
    if raw > 100.0 {
        Progress::Capped
    } else {
        Progress::Percent(raw)
    }
}
