//! The object keys of `params` (OBJECTS.md §6), computed as the simulator's
//! `TrackData.get_object_reward_params` computes them, and their time-trial defaults.

use std::sync::Arc;

use glam::{DVec2, DVec3};

use crate::geom::polygon::RingWithHole;
use crate::track::Track;

use super::camera::Cameras;
use super::rect::{self, Rect};
use super::{Object, ObjectKind};

/// The object keys of one step's `params`.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectKeys {
    /// `objects_location`: each object's pose position (a box's centre, a bot's base_link),
    /// the one list the steps of an episode share.
    pub objects_location: Arc<[DVec2]>,
    /// `objects_distance`: each object's position along the centre line from waypoint 0 (m,
    /// in [0, L]): not its distance from the car.
    pub objects_distance: Vec<f64>,
    /// `objects_distance_from_center` (m).
    pub objects_distance_from_center: Vec<f64>,
    pub objects_left_of_center: Vec<bool>,
    /// `objects_heading`: each object's yaw in radians when bots are on the track (boxes
    /// too; through the simulator's quaternion, so an ulp may move), else 0.
    pub objects_heading: Vec<f64>,
    /// `objects_speed`: `BOT_CAR_SPEED` for every object when bots are on the track, else 0.
    pub objects_speed: Vec<f64>,
    /// `closest_objects`: `[prev, next]`, the objects that bracket the car along the centre
    /// line (wrapping), not the nearest.
    pub closest_objects: [usize; 2],
    /// `object_in_camera` as the simulator computes it: whether the object *before* `next` in
    /// the list is seen (its index shift, OBJECTS.md §8.2; false when `next` is 0).
    pub object_in_camera: bool,
}

impl ObjectKeys {
    /// A time trial's values (no objects): `closest_objects` [0, 0], empty lists, false;
    /// `no_objects` is the empty location list to share.
    pub fn time_trial(no_objects: Arc<[DVec2]>) -> Self {
        Self {
            objects_location: no_objects,
            objects_distance: Vec::new(),
            objects_distance_from_center: Vec::new(),
            objects_left_of_center: Vec::new(),
            objects_heading: Vec::new(),
            objects_speed: Vec::new(),
            closest_objects: [0, 0],
            object_in_camera: false,
        }
    }
}

/// The objects on a track at one step (a box-only scene holds for a whole episode), with
/// what every step's keys need of them.
#[derive(Clone, Debug)]
pub struct Scene {
    objects: Vec<Object>,
    /// The objects' positions, as every step's `objects_location` shares them.
    locations: Arc<[DVec2]>,
    /// Each object's projection onto the centre line: (arc length from waypoint 0, distance).
    along: Vec<(f64, f64)>,
    left_of_center: Vec<bool>,
    /// The object indices in increasing `objects_distance` (ties in list order).
    by_distance: Vec<usize>,
    /// `NUMBER_OF_BOT_CARS` > 0, and the bots' `BOT_CAR_SPEED` as TrackData keeps it.
    bot_speed_mps: Option<f64>,
    pub cameras: Cameras,
}

/// What placing boxes and reading the object keys need of a track, built once per track (a
/// simulator keeps one for all its episodes): its lanes and its [`inner_side`].
#[derive(Clone, Debug)]
pub struct TrackTables {
    pub lanes: super::Lanes,
    pub inner_side: RingWithHole,
}

impl TrackTables {
    pub fn new(track: &Track) -> Self {
        Self {
            lanes: super::Lanes::new(track),
            inner_side: inner_side(track),
        }
    }
}

/// The ring between a track's centre line and its inner border (strict containment), which
/// `objects_left_of_center` tests: it depends on the track alone, so a caller that builds a
/// scene every step builds it once.
pub fn inner_side(track: &Track) -> RingWithHole {
    RingWithHole::new(
        track.waypoints_m().to_vec(),
        track.inner_border_m().to_vec(),
    )
}

impl Scene {
    /// `objects` in list order on `track`; `bot_speed_mps` is `Some` when bot cars are on the
    /// track ("bot mode": headings and speeds are then reported for every object).
    pub fn new(track: &Track, objects: Vec<Object>, bot_speed_mps: Option<f64>) -> Self {
        Self::with_inner_side(track, objects, bot_speed_mps, &inner_side(track))
    }

    /// [`Self::new`] with the track's [`inner_side`] already built.
    pub fn with_inner_side(
        track: &Track,
        objects: Vec<Object>,
        bot_speed_mps: Option<f64>,
        inner_side: &RingWithHole,
    ) -> Self {
        let centre = track.centre_line();
        let along: Vec<(f64, f64)> = objects
            .iter()
            .map(|o| {
                let projection = centre.project(o.pose.position_m);
                (projection.s_m, projection.distance_m)
            })
            .collect();
        // Inside the ring between the centre line and the inner border, XOR not is_ccw: inside
        // it is left when driving counter-clockwise.
        let left_of_center = objects
            .iter()
            .map(|o| inner_side.contains(o.pose.position_m) == track.is_ccw())
            .collect();
        let mut by_distance: Vec<usize> = (0..objects.len()).collect();
        by_distance.sort_by(|a, b| along[*a].0.total_cmp(&along[*b].0));
        Self {
            locations: objects.iter().map(|o| o.pose.position_m).collect(),
            objects,
            along,
            left_of_center,
            by_distance,
            bot_speed_mps,
            cameras: Cameras::default(),
        }
    }

    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// `BOT_CAR_SPEED` when bots are on the track.
    pub fn bot_speed_mps(&self) -> Option<f64> {
        self.bot_speed_mps
    }

    /// Object `i`'s position along the centre line from waypoint 0 (its `objects_distance`).
    pub fn distance_along_m(&self, i: usize) -> f64 {
        self.along[i].0
    }

    /// `closest_objects` for a car whose front point projects `p_m` along the centre line:
    /// `next` is the first object strictly beyond it in distance order (one exactly level
    /// counts as behind), wrapping to the first; `prev` the one before, wrapping to the last.
    pub fn closest(&self, p_m: f64) -> [usize; 2] {
        let n = self.by_distance.len();
        if n == 0 {
            return [0, 0];
        }
        let k = self
            .by_distance
            .partition_point(|&i| self.along[i].0 <= p_m);
        [self.by_distance[(k + n - 1) % n], self.by_distance[k % n]]
    }

    /// The objects whose signed gap along the centre line from `p_m` (on a lap of `length_m`)
    /// is in [−`behind_m`, `ahead_m`], nearest first (list order on ties): `(index, gap_m)`.
    ///
    /// ```
    /// # use reward_studio::deepracer::objects::{keys::boxes, Lane, Scene};
    /// # use reward_studio::track::catalog;
    /// let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    /// let l = track.length_m();
    /// let scene = Scene::new(&track, boxes(&track, &[(2.0, Lane::Inner), (0.5, Lane::Outer)]), None);
    /// let near = scene.near(l - 0.5, l, 0.5, 2.0);
    /// // Across the start line: box 1 first, 1 m ahead; box 0 is 2.5 m ahead, out of range.
    /// assert_eq!(near.len(), 1);
    /// assert_eq!(near[0].0, 1);
    /// assert!((near[0].1 - 1.0).abs() < 0.01);
    /// ```
    pub fn near(&self, p_m: f64, length_m: f64, behind_m: f64, ahead_m: f64) -> Vec<(usize, f64)> {
        let mut near: Vec<(usize, f64)> = self
            .along
            .iter()
            .enumerate()
            .filter_map(|(i, &(s_m, _))| {
                // The signed gap in [−L/2, L/2).
                let gap_m = crate::util::math::rem_euclid(s_m - p_m + 0.5 * length_m, length_m)
                    - 0.5 * length_m;
                (-behind_m..=ahead_m).contains(&gap_m).then_some((i, gap_m))
            })
            .collect();
        near.sort_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        near
    }

    /// Object `i`'s signed offset from the centre line (m, + = left of the driving direction).
    pub fn offset_m(&self, i: usize) -> f64 {
        let (_, distance_m) = self.along[i];
        if self.left_of_center[i] {
            distance_m
        } else {
            -distance_m
        }
    }

    /// Whether the car (front point, heading) sees object `i`: one of its corners or its pose
    /// point strictly inside a frustum.
    pub fn sees(&self, front_m: DVec2, heading_rad: f64, i: usize) -> bool {
        let car = Rect::of_car(front_m, heading_rad);
        let object = &self.objects[i];
        let height = object.height_m();
        let point = |p: DVec2| DVec3::new(p.x, p.y, height);
        let corners = object.rect().corners_m();
        corners
            .iter()
            .copied()
            .chain([object.pose.position_m])
            .any(|p| self.cameras.sees(car.centre_m, heading_rad, point(p)))
    }

    /// What `object_in_camera` was meant to say: whether the next object is seen.
    pub fn next_in_camera(&self, track: &Track, front_m: DVec2, heading_rad: f64) -> bool {
        if self.objects.is_empty() {
            return false;
        }
        let p_m = track.centre_line().project(front_m).s_m;
        self.sees(front_m, heading_rad, self.closest(p_m)[1])
    }

    /// The first object, in list order, the car's rectangle runs into (OBJECTS.md §7.1).
    pub fn collided(&self, front_m: DVec2, heading_rad: f64) -> Option<usize> {
        let car = Rect::of_car(front_m, heading_rad);
        rect::first_hit(&car, self.objects.iter().map(Object::rect))
    }

    /// The keys of a step whose car has its front point at `front_m`, heading `heading_rad`.
    pub fn keys(&self, track: &Track, front_m: DVec2, heading_rad: f64) -> ObjectKeys {
        self.keys_at(
            track.centre_line().project(front_m).s_m,
            front_m,
            heading_rad,
        )
    }

    /// [`Self::keys`] for a front point that projects `p_m` along the centre line.
    pub fn keys_at(&self, p_m: f64, front_m: DVec2, heading_rad: f64) -> ObjectKeys {
        if self.objects.is_empty() {
            return ObjectKeys::time_trial(self.locations.clone());
        }
        let closest = self.closest(p_m);
        let bot_mode = self.bot_speed_mps.is_some();
        ObjectKeys {
            objects_location: self.locations.clone(),
            objects_distance: self.along.iter().map(|a| a.0).collect(),
            objects_distance_from_center: self.along.iter().map(|a| a.1).collect(),
            objects_left_of_center: self.left_of_center.clone(),
            objects_heading: self
                .objects
                .iter()
                .map(|o| {
                    if bot_mode {
                        super::bots::yaw_through_quaternion(o.pose.yaw_rad)
                    } else {
                        0.0
                    }
                })
                .collect(),
            objects_speed: vec![self.bot_speed_mps.unwrap_or(0.0); self.objects.len()],
            closest_objects: closest,
            // The full list starts with the racecar (never seen), so `next` names object
            // next − 1.
            object_in_camera: closest[1] >= 1 && self.sees(front_m, heading_rad, closest[1] - 1),
        }
    }
}

/// Two scenes are equal when they hold the same objects at the same poses, with the same bot
/// speed (the rest is derived from those).
impl PartialEq for Scene {
    fn eq(&self, other: &Self) -> bool {
        self.objects == other.objects && self.bot_speed_mps == other.bot_speed_mps
    }
}

/// Boxes at fixed positions, as [`super::layout`] and [`super::Lanes`] place them.
pub fn boxes(track: &Track, positions: &[(f64, super::Lane)]) -> Vec<Object> {
    boxes_on(track, &super::Lanes::new(track), positions)
}

/// [`boxes`] on the track's `lanes`, already built.
pub fn boxes_on(
    track: &Track,
    lanes: &super::Lanes,
    positions: &[(f64, super::Lane)],
) -> Vec<Object> {
    positions
        .iter()
        .map(|&(distance_m, lane)| Object {
            kind: ObjectKind::Box,
            pose: lanes.place(track, distance_m, lane),
        })
        .collect()
}
