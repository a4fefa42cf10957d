//! [`PurePursuit`]: steer at a point ahead on a line, at a constant or curvature-based speed.

use std::collections::VecDeque;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::deepracer::objects::rect::{BOX_LENGTH_WIDTH_M, CAR_LENGTH_WIDTH_M};
use crate::deepracer::objects::{Lane, Lanes, Scene};
use crate::geom::polyline::Polyline;
use crate::raceline::{CarLimits, SpeedProfile};
use crate::sim::car::{CarModel, CarState, CarStepper, HeadingCache, REAR_AXLE_IN_CAR_M};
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
    /// A speed command per point of the line (a racing line's profile): the least of those
    /// between the car and `preview_secs` ahead at its speed, so that the lagging speed
    /// brakes before a corner rather than in it.
    Profile {
        speed_mps: Vec<f64>,
        preview_secs: f64,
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
    /// Added to the look-ahead per m/s of the car's speed (0: a fixed look-ahead).
    pub lookahead_secs: f64,
    pub speed_plan: SpeedPlan,
    /// The line to follow (`None`: the track's centre line).
    pub line: Option<Polyline>,
    /// Steer round the boxes on the track. On the centre line: into the free lane before each
    /// and back after it ([`avoiding_path`]); on a given line (the racing line): off it into
    /// the free lane where it would pass a box on the box's side, and back onto it
    /// ([`yielding_line`]). Off, it drives through them (and crashes).
    pub avoid_objects: bool,
    /// The limits a [`SpeedPlan::Profile`]'s speeds were found under (the racing-line
    /// driver's, at its grip share): a path planned round boxes gets its own profile under
    /// them, slower where it swerves. `None`: the line's speeds are kept, point for point.
    pub profile_limits: Option<CarLimits>,
    /// The path round the current boxes.
    planned: Option<Planned>,
    pub prediction_secs: f64,
    pub steering_lead: f64,
    /// The segment of the last projection (a hint for the next).
    last_segment: Option<usize>,
    /// The prediction's car stepper, kept while the model stays the one it steps (built once,
    /// not per predicted step: the same arithmetic as [`CarModel::step`]).
    stepper: Option<CarStepper>,
    /// The last prediction, for the next step's.
    prediction: Prediction,
}

/// A path planned round a scene's boxes.
#[derive(Clone, Debug)]
struct Planned {
    /// The boxes' positions it was planned for.
    positions: Vec<DVec2>,
    path: Polyline,
    /// The speed commands per point of `path` under [`PurePursuit::profile_limits`].
    speed_mps: Option<Vec<f64>>,
}

/// The states a prediction stepped through, and the command it stepped them under.
///
/// When the car keeps its command (a discrete action space holds an action for a few steps),
/// the car the next step starts from is, bit for bit, this prediction's first state — the
/// simulator stepped the same state under the same command with the same stepper — so the
/// next prediction is these states after the first, and one more step: one car step in place
/// of five. The key is the state's bits and the command's, so a prediction is reused only
/// where stepping afresh gives the very same states (a noisy step, a new episode or another
/// command simply misses).
#[derive(Clone, Debug, Default)]
struct Prediction {
    /// The speed's and the steering's bits.
    command: Option<(u64, u64)>,
    /// After each predicted step, in order.
    states: VecDeque<CarState>,
    /// The sine and cosine of the last state's step's end (a memo: any content is exact).
    heading: HeadingCache,
    /// How many predictions were the last one moved on by a step.
    reused: u64,
}

impl Prediction {
    /// The longest prediction kept (4 s at 15 Hz); a longer one is stepped afresh each time.
    const KEPT_STEPS: u32 = 60;

    /// `steps` steps of `stepper` from `car` under `command`, the last state and its heading.
    fn predict(
        &mut self,
        stepper: &CarStepper,
        car: &CarState,
        command: Action,
        steps: u32,
    ) -> (CarState, HeadingCache) {
        let step = |from: &CarState, heading: &mut HeadingCache| {
            stepper.step_carrying(from, command.speed_mps, command.steering_angle_deg, heading)
        };
        if steps > Self::KEPT_STEPS {
            let mut heading = HeadingCache::default();
            let mut state = *car;
            for _ in 0..steps {
                state = step(&state, &mut heading);
            }
            return (state, heading);
        }
        let steps = steps as usize;
        let key = Some((
            command.speed_mps.to_bits(),
            command.steering_angle_deg.to_bits(),
        ));
        let reusable = self.command == key
            && self.states.len() == steps
            && self
                .states
                .front()
                .is_some_and(|first| first.bits() == car.bits());
        if reusable {
            self.states.pop_front();
            self.reused += 1;
        } else {
            self.command = key;
            self.states.clear();
            self.heading = HeadingCache::default();
        }
        while self.states.len() < steps {
            let next = step(self.states.back().unwrap_or(car), &mut self.heading);
            self.states.push_back(next);
        }
        (*self.states.back().unwrap_or(car), self.heading)
    }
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
            lookahead_secs: 0.0,
            speed_plan,
            line: None,
            avoid_objects: true,
            profile_limits: None,
            planned: None,
            // Tuned on the fitted car: with these, pure pursuit laps all 91 built-in tracks from
            // the start line at the default speed plan; without prediction 10 of 24 test laps
            // fail (README "Car model").
            prediction_secs: 0.3,
            steering_lead: 1.5,
            last_segment: None,
            stepper: None,
            prediction: Prediction::default(),
        }
    }

    /// How many of this driver's predictions reused the one before (a step on from it rather
    /// than five afresh).
    pub fn predictions_reused(&self) -> u64 {
        self.prediction.reused
    }

    pub fn with_line(mut self, line: Polyline) -> Self {
        self.line = Some(line);
        self
    }

    /// Plan the path round `scene`'s boxes when they are not those planned for (a step of the
    /// same episode compares the positions and allocates nothing).
    fn plan(&mut self, track: &Track, scene: Option<&Scene>) {
        let Some(scene) = scene.filter(|s| self.avoid_objects && !s.objects().is_empty()) else {
            self.planned = None;
            return;
        };
        let positions = || scene.objects().iter().map(|o| o.pose.position_m);
        if self
            .planned
            .as_ref()
            .is_some_and(|planned| planned.positions.iter().copied().eq(positions()))
        {
            return;
        }
        let path = match &self.line {
            None => avoiding_path(track, scene),
            Some(line) => yielding_line(track, line, scene),
        };
        let speed_mps = match (&self.speed_plan, &self.profile_limits) {
            (SpeedPlan::Profile { .. }, Some(limits)) => profile_commands(path.points_m(), limits),
            _ => None,
        };
        self.planned = Some(Planned {
            positions: positions().collect(),
            path,
            speed_mps,
        });
        self.last_segment = None;
    }

    /// The point the car steers at, for drawing.
    pub fn target_point_m(&mut self, track: &Track, car: &CarState) -> DVec2 {
        let rear = car.pose.world_from_car(DVec2::new(REAR_AXLE_IN_CAR_M, 0.0));
        self.target(track, car, rear).1
    }

    /// (s of the rear axle on the line, the target point), for the car whose rear axle is at
    /// `rear`.
    fn target(&mut self, track: &Track, car: &CarState, rear: DVec2) -> (f64, DVec2) {
        let line = path_of(&self.line, &self.planned, track);
        let projection = match self.last_segment {
            Some(hint) if hint + 1 < line.points_m().len() => line.project_near(rear, hint),
            _ => line.project(rear),
        };
        self.last_segment = Some(projection.segment);
        let length = line.length_m();
        let s = projection.s_m;
        let ahead_m = self.lookahead_m + self.lookahead_secs * car.speed_mps.max(0.0);
        let mut segment = projection.segment;
        let target = line.interpolate_walking(
            math::rem_euclid(s + ahead_m.max(0.05), length),
            &mut segment,
        );
        (s, target)
    }

    fn wanted(
        &mut self,
        track: &Track,
        model: &CarModel,
        car: &CarState,
        heading: &mut HeadingCache,
    ) -> Action {
        // One sine and cosine for the rear axle and the heading (libm's sincos returns sin's
        // and cos's very bits: the same kernels on the same reduced argument).
        let (sin, cos) = heading.sin_cos(car.pose.yaw_rad);
        let rear =
            car.pose.world_from_car_transform_with((sin, cos))(DVec2::new(REAR_AXLE_IN_CAR_M, 0.0));
        let (s, target) = self.target(track, car, rear);
        let to_target = target - rear;
        let heading = DVec2::new(cos, sin);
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
                let line = path_of(&self.line, &self.planned, track);
                let kappa = max_curvature_ahead(line, s, *preview_m);
                if kappa > 1e-9 {
                    (max_lateral_accel_mps2 / kappa).sqrt().min(*max_speed_mps)
                } else {
                    *max_speed_mps
                }
            }
            SpeedPlan::Profile {
                speed_mps,
                preview_secs,
            } => {
                let line = path_of(&self.line, &self.planned, track);
                let speed_mps = self
                    .planned
                    .as_ref()
                    .and_then(|planned| planned.speed_mps.as_deref())
                    .unwrap_or(speed_mps);
                let reach_m = car.speed_mps.max(0.0) * preview_secs.max(0.0);
                least_speed_ahead(line, speed_mps, s, reach_m)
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
        self.plan(view.track, view.builder.scene());
        let mut predicted = *view.car;
        // The prediction's last sine and cosine are the predicted heading's, for `wanted`.
        let mut heading = HeadingCache::default();
        if let Some(last) = view.last_action {
            let steps = (self.prediction_secs.max(0.0) / STEP_SECS).round() as u32;
            if steps > 0 {
                let stepper = match &self.stepper {
                    Some(stepper) if stepper.model() == view.model => stepper,
                    _ => {
                        self.prediction.command = None;
                        self.stepper.insert(view.model.stepper(STEP_SECS))
                    }
                };
                (predicted, heading) = self.prediction.predict(stepper, view.car, last, steps);
            }
        }
        let mut wanted = self.wanted(view.track, view.model, &predicted, &mut heading);
        let now_deg = predicted.steering_rad.to_degrees();
        wanted.steering_angle_deg =
            now_deg + (wanted.steering_angle_deg - now_deg) * self.steering_lead;
        view.action_space.nearest(wanted)
    }
}

/// The line the car follows: the path round the boxes, else the given line, else the centre
/// line (from the driver's fields, so that a caller may borrow others beside them).
fn path_of<'a>(
    line: &'a Option<Polyline>,
    planned: &'a Option<Planned>,
    track: &'a Track,
) -> &'a Polyline {
    planned
        .as_ref()
        .map(|planned| &planned.path)
        .or(line.as_ref())
        .unwrap_or(track.centre_line())
}

/// The speed commands of the profile of the closed line through `closed_points_m` (the first
/// point repeated at the end) under `limits`, one per point, the closing copy included: the
/// commands that hold the profile's speeds. `None` for fewer than three distinct points.
pub fn profile_commands(closed_points_m: &[DVec2], limits: &CarLimits) -> Option<Vec<f64>> {
    let points = closed_points_m.split_last()?.1;
    if points.len() < 3 {
        return None;
    }
    let mut speed_mps: Vec<f64> = SpeedProfile::of_loop(points, limits)
        .speed_mps
        .iter()
        .map(|v| limits.command_for_speed_mps(*v))
        .collect();
    speed_mps.extend(speed_mps.first().copied());
    Some(speed_mps)
}

/// How far before a box the path has reached the free lane, from how far before it leaves the
/// centre line, and how far after the box it stays and comes back (m of centre line).
const AVOID_REACHED_BEFORE_M: f64 = 1.0;
const AVOID_LEAVE_BEFORE_M: f64 = 1.6;
const AVOID_STAY_AFTER_M: f64 = 0.6;
const AVOID_BACK_AFTER_M: f64 = 1.2;
/// The path runs this far out beyond the free lane's line (a share of the lane's offset): the
/// car's base_link must keep 0.2 − w/4 + 0.098 m beyond the centre line to pass a lane box
/// (0.108 m on a 0.76 m track, OBJECTS.md §7.1), and the lane sits w/4 out.
const AVOID_LANE_SHARE: f64 = 1.3;

/// The centre line with each vertex moved towards the free lane near every box: the lane other
/// than the box's, reached [`AVOID_REACHED_BEFORE_M`] before it and kept until
/// [`AVOID_STAY_AFTER_M`] past it, with smooth ramps either side; where two boxes' stretches
/// meet, the nearer box decides.
pub fn avoiding_path(track: &Track, scene: &Scene) -> Polyline {
    let centre = track.centre_line();
    let lanes = Lanes::new(track);
    let pulls = Pulls::new(track, scene, &lanes);
    let points = centre
        .points_m()
        .iter()
        .zip(centre.arc_length_table_m())
        .enumerate()
        .map(|(i, (c, s))| match pulls.at(*s) {
            Some((w, free)) => {
                let lane_point = lanes.line(free).points_m()[i];
                *c + (lane_point - *c) * (w * AVOID_LANE_SHARE)
            }
            None => *c,
        })
        .collect();
    Polyline::new(points)
}

/// `line` (the racing line) yielding to the boxes. At each point of the line, with `d` its
/// offset from the centre line towards the inner side, a box pulls with a weight `w` that
/// ramps up over [`YIELD_RAMP_M`] to 1 at [`AVOID_REACHED_BEFORE_M`] before it, holds to
/// [`AVOID_STAY_AFTER_M`] past it and ramps back down over [`YIELD_RAMP_M`]: the point's offset
/// under that box is `d + w·(r − d)`, `r` the least offset on the free side that clears the
/// box's rectangle by [`YIELD_MARGIN_M`] (or `d` itself where the line already runs farther
/// out on that side). The two boxes
/// nearest along the track share the point, the nearer alone until the two are within half
/// of [`YIELD_HANDOVER_M`] of the same distance, then smoothly the other: so the point keeps
/// the free lane beside a box, and the line changes lanes between two boxes whose stretches
/// meet. The ramps are twice the centre line's ([`avoiding_path`]): the line may have to
/// cross the whole road. The same number of points, in the same order.
pub fn yielding_line(track: &Track, line: &Polyline, scene: &Scene) -> Polyline {
    let centre = track.centre_line();
    let lanes = Lanes::new(track);
    let pulls = Pulls::new(track, scene, &lanes);
    let arc = centre.arc_length_table_m();
    let weight = |ds_m: f64| {
        ramp_weight(
            ds_m,
            AVOID_REACHED_BEFORE_M + YIELD_RAMP_M,
            AVOID_STAY_AFTER_M + YIELD_RAMP_M,
        )
    };
    let points = line
        .points_m()
        .iter()
        .map(|p| {
            let projection = centre.project(*p);
            // The two boxes nearest along the track.
            let mut nearest: [Option<(f64, Lane)>; 2] = [None, None];
            for (ds, free) in pulls.gaps(projection.s_m) {
                match nearest {
                    [Some(a), _] if ds.abs() >= a.0.abs() => {
                        if nearest[1].is_none_or(|b| ds.abs() < b.0.abs()) {
                            nearest[1] = Some((ds, free));
                        }
                    }
                    _ => nearest = [Some((ds, free)), nearest[0]],
                }
            }
            let [Some(a), second] = nearest else {
                return *p;
            };
            if weight(a.0) <= 0.0 && second.is_none_or(|b| weight(b.0) <= 0.0) {
                return *p;
            }
            // The centre and the lanes at the point's place (the lane lines' rows are the
            // centre line's).
            let j = projection.segment.min(arc.len().saturating_sub(2));
            let span = arc.get(j + 1).map_or(0.0, |end| end - arc[j]);
            let t = if span > 0.0 {
                ((projection.s_m - arc[j]) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let on = |points: &[DVec2]| match (points.get(j), points.get(j + 1)) {
                (Some(a), Some(b)) => *a + (*b - *a) * t,
                (Some(a), None) => *a,
                _ => *p,
            };
            let c = on(centre.points_m());
            let inner = on(lanes.line(Lane::Inner).points_m()) - c;
            let outer = on(lanes.line(Lane::Outer).points_m()) - c;
            let Some(n) = inner.try_normalize() else {
                return *p;
            };
            let d = (*p - c).dot(n);
            let under = |(ds, free): (f64, Lane)| {
                let r = match free {
                    Lane::Inner => d.max(YIELD_CLEAR_M - outer.length()),
                    Lane::Outer => d.min(inner.length() - YIELD_CLEAR_M),
                };
                d + weight(ds) * (r - d)
            };
            let moved = match second {
                None => under(a),
                Some(b) => {
                    let share = smooth_step((a.0.abs() - b.0.abs()) / YIELD_HANDOVER_M + 0.5);
                    under(a) * (1.0 - share) + under(b) * share
                }
            };
            *p + n * (moved - d)
        })
        .collect();
    Polyline::new(points)
}

/// How far beyond the least offset that clears a box the yielding line passes it (m): the
/// driver's error at speed (the centre-line path runs 1.3 lane offsets out instead).
const YIELD_MARGIN_M: f64 = 0.15;

/// How far beyond a box's lane the yielding line passes it (m): the box rectangle's half width
/// and the car's, and [`YIELD_MARGIN_M`].
const YIELD_CLEAR_M: f64 = BOX_LENGTH_WIDTH_M.1 / 2.0 + CAR_LENGTH_WIDTH_M.1 / 2.0 + YIELD_MARGIN_M;

/// The length of each of the yielding line's ramps (m): twice the centre line's.
const YIELD_RAMP_M: f64 = 1.2;

/// Over how much difference between its distances to two boxes a point of the yielding line
/// passes from the nearer box's lane to the other's (m).
const YIELD_HANDOVER_M: f64 = 1.0;

/// 3t² − 2t³ of t clamped to [0, 1].
fn smooth_step(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Each box's place along the centre line and the free lane beside it: where the paths round
/// the boxes pull, and to which side.
struct Pulls {
    boxes: Vec<(f64, Lane)>,
    length_m: f64,
}

impl Pulls {
    fn new(track: &Track, scene: &Scene, lanes: &Lanes) -> Self {
        let boxes = scene
            .objects()
            .iter()
            .enumerate()
            .map(|(i, o)| {
                (
                    scene.distance_along_m(i),
                    lanes.nearest(o.pose.position_m).other(),
                )
            })
            .collect();
        Self {
            boxes,
            length_m: track.centre_line().length_m(),
        }
    }

    /// How much the nearest box along the track (wrapping) pulls at `s_m` along the centre
    /// line (0–1), and to which lane; `None` where none does.
    fn at(&self, s_m: f64) -> Option<(f64, Lane)> {
        self.gaps(s_m)
            .map(|(ds, free)| (avoid_weight(ds), ds.abs(), free))
            .filter(|(w, _, _)| *w > 0.0)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(w, _, free)| (w, free))
    }

    /// The signed gap from `s_m` to each box along the track (wrapping: within half a lap),
    /// with its free lane.
    fn gaps(&self, s_m: f64) -> impl Iterator<Item = (f64, Lane)> + '_ {
        let length = self.length_m;
        self.boxes.iter().map(move |(s_box, free)| {
            (
                math::rem_euclid(s_m - s_box + length / 2.0, length) - length / 2.0,
                *free,
            )
        })
    }
}

/// How much a box `ds_m` ahead of a point (negative: behind it) pulls it into the free lane:
/// 0 before [`AVOID_LEAVE_BEFORE_M`], a smooth ramp to 1 at [`AVOID_REACHED_BEFORE_M`], 1 to
/// [`AVOID_STAY_AFTER_M`] past the box, and a ramp back to 0 at [`AVOID_BACK_AFTER_M`].
fn avoid_weight(ds_m: f64) -> f64 {
    ramp_weight(ds_m, AVOID_LEAVE_BEFORE_M, AVOID_BACK_AFTER_M)
}

/// [`avoid_weight`] with the ramps leaving `leave_before_m` before the box and back at
/// `back_after_m` past it.
fn ramp_weight(ds_m: f64, leave_before_m: f64, back_after_m: f64) -> f64 {
    if ds_m < -AVOID_REACHED_BEFORE_M {
        smooth_step((ds_m + leave_before_m) / (leave_before_m - AVOID_REACHED_BEFORE_M))
    } else if ds_m <= AVOID_STAY_AFTER_M {
        1.0
    } else {
        smooth_step((back_after_m - ds_m) / (back_after_m - AVOID_STAY_AFTER_M))
    }
}

/// The least of the per-point speeds `speed_mps` of a closed line (one per point, the
/// closing copy included) between `s_m` and `reach_m` beyond it, the ends interpolated.
fn least_speed_ahead(line: &Polyline, speed_mps: &[f64], s_m: f64, reach_m: f64) -> f64 {
    let arc = line.arc_length_table_m();
    let n = arc.len().min(speed_mps.len());
    if n < 2 {
        return speed_mps.first().copied().unwrap_or(0.0);
    }
    let length = line.length_m();
    let at = |s: f64| {
        let s = math::rem_euclid(s, length);
        let j = arc[..n].partition_point(|a| *a <= s).clamp(1, n - 1) - 1;
        let span = arc[j + 1] - arc[j];
        let f = if span > 0.0 { (s - arc[j]) / span } else { 0.0 };
        (j, speed_mps[j] + (speed_mps[j + 1] - speed_mps[j]) * f)
    };
    let (first, start) = at(s_m);
    let (last, end) = at(s_m + reach_m);
    let mut least = start.min(end);
    // The points strictly after the first segment's start, up to the last one's, round the
    // loop (point n − 1 is the closing copy of point 0).
    let mut j = first;
    while j != last {
        j = (j + 1) % (n - 1);
        least = least.min(speed_mps[j]);
    }
    least
}

/// The largest |κ| of a closed line between `s_m` and `s_m + preview_m`, from circles through
/// points 0.25 m apart along it.
pub fn max_curvature_ahead(line: &Polyline, s_m: f64, preview_m: f64) -> f64 {
    const SPACING_M: f64 = 0.25;
    let length = line.length_m();
    // The samples' points come in (mostly) increasing s: each search walks on from the last
    // (the first bisects: a hint past the end is no hint).
    let mut segment = usize::MAX;
    let mut at = |s: f64| line.interpolate_walking(math::rem_euclid(s, length), &mut segment);
    // Two of a sample's three points are mostly the last sample's, at the very same arc
    // length (bits): those are not looked up again.
    let mut last: [Option<(u64, DVec2)>; 3] = [None; 3];
    let samples = (preview_m.max(0.0) / SPACING_M).ceil() as usize + 1;
    let mut largest = 0.0;
    for i in 0..samples {
        let s = s_m + i as f64 * SPACING_M;
        let here = [s - SPACING_M, s, s + SPACING_M].map(|arc_m| {
            let known = last
                .iter()
                .flatten()
                .find(|(bits, _)| *bits == arc_m.to_bits());
            (
                arc_m.to_bits(),
                known.map_or_else(|| at(arc_m), |(_, point)| *point),
            )
        });
        let kappa = crate::geom::segment::menger_curvature(here[0].1, here[1].1, here[2].1)
            .map_or(0.0, f64::abs);
        largest = f64::max(largest, kappa);
        last = here.map(Some);
    }
    largest
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reusing the last prediction changes no bit: every action of laps driven with it equals
    /// the action a driver stepping its prediction afresh chooses from the same car — in a
    /// discrete space (reused on a quarter of the steps), a continuous one, and with steering
    /// noise (the car is never where the prediction put it, so never reused).
    #[test]
    fn a_reused_prediction_chooses_the_very_actions_of_a_fresh_one() {
        use crate::deepracer::action_space::ActionSpace;
        use crate::deepracer::params::ParamsBuilder;
        use crate::reward::{RewardEngine, presets};
        use crate::sim::Simulator;
        let track = crate::track::catalog::find("reinvent_base")
            .and_then(|entry| entry.load().ok())
            .expect("the embedded track");
        let engine = RewardEngine::new(presets::preset("centerline").expect("a preset"));
        let builder = ParamsBuilder::new(&track, 0.0);
        let bits = |a: Action| (a.speed_mps.to_bits(), a.steering_angle_deg.to_bits());
        let discrete = ActionSpace::discrete_grid(30.0, 7, 2.0, 2);
        for (space, noise_deg, least_share) in [
            (discrete.clone(), 0.0, 0.2),
            (ActionSpace::default(), 0.0, 0.0),
            (discrete, 2.0, 0.0),
        ] {
            let mut sim = Simulator::new(&track);
            sim.action_space = space;
            sim.steering_noise_deg = noise_deg;
            sim.max_steps = 500;
            let mut driver = PurePursuit::default();
            let episode = sim.run_episode(&mut driver, &mut engine.clone(), 0.25);
            let steps = &episode.steps;
            let mut fresh = PurePursuit::default();
            for (i, step) in steps.iter().enumerate() {
                fresh.prediction = Prediction::default();
                // The simulator hands step 3 on the action of the step before (PREPARE and
                // step 2 have none).
                let last_action = (i >= 2).then(|| steps[i - 1].action);
                let view = DriverView {
                    track: &track,
                    model: &sim.model,
                    action_space: &sim.action_space,
                    car: &step.car,
                    builder: &builder,
                    reward: &engine,
                    steps: (i + 1) as f64,
                    last_action,
                };
                assert_eq!(bits(fresh.act(&view)), bits(step.action), "step {}", i + 1);
                assert_eq!(fresh.predictions_reused(), 0);
            }
            // A discrete space keeps its action on a quarter of the steps here; a noisy step
            // never lands where the prediction put the car.
            let reused = driver.predictions_reused();
            let share = reused as f64 / steps.len() as f64;
            assert!(
                share >= least_share && (noise_deg == 0.0 || reused == 0),
                "{reused} of {} steps reused (noise {noise_deg}°)",
                steps.len()
            );
        }
    }

    #[test]
    fn the_profile_speed_is_the_least_between_here_and_the_preview() {
        // A square of side 1 (closing copy included) with a speed per point.
        let line = Polyline::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.0, 0.0),
        ]);
        let speed = [2.0, 3.0, 1.0, 4.0, 2.0];
        // Half way along the first side, no preview: between 2 and 3.
        assert_eq!(least_speed_ahead(&line, &speed, 0.5, 0.0), 2.5);
        // Reaching past point 2 (speed 1).
        assert_eq!(least_speed_ahead(&line, &speed, 0.5, 1.6), 1.0);
        // On the last side (4 → 2), then round the closing point (2) onto the first (2 → 3).
        assert_eq!(least_speed_ahead(&line, &speed, 3.5, 0.25), 2.5);
        assert_eq!(least_speed_ahead(&line, &speed, 3.5, 0.75), 2.0);
    }

    /// The preview's reuse of its neighbours' points and the range shortcut change no bit:
    /// against every point looked up afresh with `f64::rem_euclid`, along the whole centre
    /// line (and past its ends, and before its start) at odd steps, for several previews.
    #[test]
    fn the_curvature_preview_equals_looking_up_every_point() {
        let by_lookups = |line: &Polyline, s_m: f64, preview_m: f64| {
            let length = line.length_m();
            let at = |s: f64| line.interpolate(s.rem_euclid(length));
            let samples = (preview_m.max(0.0) / 0.25).ceil() as usize + 1;
            (0..samples)
                .map(|i| {
                    let s = s_m + i as f64 * 0.25;
                    crate::geom::segment::menger_curvature(at(s - 0.25), at(s), at(s + 0.25))
                        .map_or(0.0, f64::abs)
                })
                .fold(0.0, f64::max)
        };
        let track = crate::track::catalog::find("reinvent_base")
            .and_then(|entry| entry.load().ok())
            .expect("the embedded track");
        let line = track.centre_line();
        let length = line.length_m();
        let mut count = 0;
        for k in -40..4000 {
            let s_m = f64::from(k) * length / 3989.0;
            for preview_m in [0.0, 0.3, 1.0, 2.7] {
                assert_eq!(
                    max_curvature_ahead(line, s_m, preview_m).to_bits(),
                    by_lookups(line, s_m, preview_m).to_bits(),
                    "s {s_m}, preview {preview_m}"
                );
                count += 1;
            }
        }
        assert_eq!(count, 16_160);
    }
}
