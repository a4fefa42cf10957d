//! The AWS sample reward functions (DEEPRACER.md §11), on [`Params`].

use crate::deepracer::params::Params;

/// The AWS sample object-avoidance reward, as DeepRacer-on-AWS offers it for a new
/// object-avoidance model (OBJECTS.md §10): a lane term and an avoid term that reads
/// `objects_distance[next]` as the distance to the next object. It is the box's position along
/// the track, so with DeepRacer-on-AWS's default layout the avoid term never fires.
pub const AWS_OBJECT_AVOIDANCE_PY: &str = include_str!("aws_object_avoidance.py");

/// Sample 1, "follow the centre line" — also the simulator's default reward and the one every
/// evaluation is scored with. Markers at 0.1, 0.25 and 0.5 × track_width give 1.0, 0.5 and 0.1;
/// beyond them 1e-3.
///
/// ```
/// # use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, reward::samples::centre_line, track::catalog};
/// # let track = catalog::find("reinvent_base").unwrap().load().unwrap();
/// # let mut builder = ParamsBuilder::new(&track, 0.0);
/// let mut params = builder.params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
/// params.distance_from_center = 0.2 * params.track_width;
/// assert_eq!(centre_line(&params), 0.5);
/// ```
pub fn centre_line(params: &Params) -> f64 {
    let marker_1 = 0.1 * params.track_width;
    let marker_2 = 0.25 * params.track_width;
    let marker_3 = 0.5 * params.track_width;
    let d = params.distance_from_center;
    if d <= marker_1 {
        1.0
    } else if d <= marker_2 {
        0.5
    } else if d <= marker_3 {
        0.1
    } else {
        1e-3
    }
}

/// Sample 2, "stay inside the two borders": 1.0 with all wheels on the track and at least
/// `margin_m` between the front point and the nearer border (0.05 m in the sample), else 1e-3.
///
/// ```
/// # use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, reward::samples::borders, track::catalog};
/// # let track = catalog::find("reinvent_base").unwrap().load().unwrap();
/// # let mut builder = ParamsBuilder::new(&track, 0.0);
/// let mut params = builder.params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
/// params.distance_from_center = 0.5 * params.track_width - 0.06;
/// assert_eq!(borders(&params, 0.05), 1.0);
/// params.distance_from_center = 0.5 * params.track_width - 0.04;
/// assert_eq!(borders(&params, 0.05), 1e-3);
/// ```
pub fn borders(params: &Params, margin_m: f64) -> f64 {
    let clearance_m = 0.5 * params.track_width - params.distance_from_center;
    if params.all_wheels_on_track && clearance_m >= margin_m {
        1.0
    } else {
        1e-3
    }
}

/// The avoid term of [`AWS_OBJECT_AVOIDANCE_PY`], as written: 1.0, or 0.5 / 0.2 / 1e-3 when
/// the object `closest_objects[1]` names is on the car's side of the centre line
/// (`objects_left_of_center[next] == is_left_of_center`) and `objects_distance[next]` is in
/// [0.5, 0.8) / [0.3, 0.5) / below 0.3. `objects_distance` is the object's place along the
/// centre line from waypoint 0 (OBJECTS.md §6.3), so only a box within 0.8 m past the start
/// line ever lowers it. Where the sample would raise (no objects: the time trial's empty
/// lists, or an index outside them) it is 1.0.
///
/// ```
/// # use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, reward::samples::aws_avoid, track::catalog};
/// # let track = catalog::find("reinvent_base").unwrap().load().unwrap();
/// # let mut builder = ParamsBuilder::new(&track, 0.0);
/// let mut params = builder.params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
/// assert_eq!(aws_avoid(&params), 1.0); // a time trial: no objects
/// params.closest_objects = [0, 1];
/// params.objects_distance = vec![0.2, 5.0];
/// params.objects_left_of_center = vec![true, params.is_left_of_center];
/// assert_eq!(aws_avoid(&params), 1.0); // the next box is 5 m along the track: never near
/// params.objects_distance[1] = 0.6;
/// assert_eq!(aws_avoid(&params), 0.5); // only a box 0.6 m past the start line counts
/// ```
pub fn aws_avoid(params: &Params) -> f64 {
    let next = params.closest_objects[1];
    let (Some(distance), Some(left)) = (
        params.objects_distance.get(next),
        params.objects_left_of_center.get(next),
    ) else {
        return 1.0;
    };
    if *left != params.is_left_of_center {
        1.0
    } else if (0.5..0.8).contains(distance) {
        0.5
    } else if (0.3..0.5).contains(distance) {
        0.2
    } else if *distance < 0.3 {
        1e-3
    } else {
        1.0
    }
}

/// Sample 3, "prevent zig-zag": the centre-line sample, ×0.8 when |steering_angle| > 15°.
pub fn zig_zag(params: &Params) -> f64 {
    let reward = centre_line(params);
    if params.steering_angle.abs() > 15.0 {
        reward * 0.8
    } else {
        reward
    }
}

/// The direction of the centre line at the car, waypoints `prev → next`, in degrees
/// (`atan2` convention, (−180, 180]); `None` when the two waypoints coincide.
pub fn track_direction_deg(params: &Params) -> Option<f64> {
    let [prev, next] = params.closest_waypoints;
    let from = *params.waypoints.get(prev)?;
    let to = *params.waypoints.get(next)?;
    let d = to - from;
    (d.x != 0.0 || d.y != 0.0).then(|| crate::util::math::atan2(d.y, d.x).to_degrees())
}

/// |a − b| for two angles in degrees, wrapped to [0, 180].
///
/// ```
/// use reward_studio::reward::samples::angle_difference_deg;
/// assert!((angle_difference_deg(359.9, 0.0) - 0.1).abs() < 1e-9);
/// assert_eq!(angle_difference_deg(-170.0, 170.0), 20.0);
/// assert_eq!(angle_difference_deg(90.0, -90.0), 180.0);
/// ```
pub fn angle_difference_deg(a_deg: f64, b_deg: f64) -> f64 {
    let d = (a_deg - b_deg).abs() % 360.0;
    if d > 180.0 { 360.0 - d } else { d }
}
