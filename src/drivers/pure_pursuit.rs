//! [`PurePursuit`]: steer at a point ahead on a line, at a constant or curvature-based speed.

use std::collections::VecDeque;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::deepracer::objects::{Lane, Lanes, Scene};
use crate::geom::polyline::Polyline;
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
    /// On the centre line, steer round the boxes on the track: into the free lane before each
    /// and back after it ([`avoiding_path`]). Off, it drives through them (and crashes).
    pub avoid_objects: bool,
    /// The path round the current boxes, and their positions it was planned for.
    planned: Option<(Vec<DVec2>, Polyline)>,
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
        let Some(scene) =
            scene.filter(|s| self.avoid_objects && self.line.is_none() && !s.objects().is_empty())
        else {
            self.planned = None;
            return;
        };
        let positions = || scene.objects().iter().map(|o| o.pose.position_m);
        if self
            .planned
            .as_ref()
            .is_some_and(|(planned, _)| planned.iter().copied().eq(positions()))
        {
            return;
        }
        self.planned = Some((positions().collect(), avoiding_path(track, scene)));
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

/// The line the car follows: the given one, else the path round the boxes, else the centre
/// line (from the driver's fields, so that a caller may borrow others beside them).
fn path_of<'a>(
    line: &'a Option<Polyline>,
    planned: &'a Option<(Vec<DVec2>, Polyline)>,
    track: &'a Track,
) -> &'a Polyline {
    line.as_ref()
        .or(planned.as_ref().map(|(_, path)| path))
        .unwrap_or(track.centre_line())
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
    let length = centre.length_m();
    let lanes = Lanes::new(track);
    // Each box's place along the track, and the free lane beside it.
    let boxes: Vec<(f64, Lane)> = scene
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
    let smooth = |t: f64| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let weight = |ds: f64| {
        if ds < -AVOID_REACHED_BEFORE_M {
            smooth((ds + AVOID_LEAVE_BEFORE_M) / (AVOID_LEAVE_BEFORE_M - AVOID_REACHED_BEFORE_M))
        } else if ds <= AVOID_STAY_AFTER_M {
            1.0
        } else {
            smooth((AVOID_BACK_AFTER_M - ds) / (AVOID_BACK_AFTER_M - AVOID_STAY_AFTER_M))
        }
    };
    let arc = centre.arc_length_table_m();
    let points = centre
        .points_m()
        .iter()
        .zip(arc)
        .enumerate()
        .map(|(i, (c, s))| {
            // The nearest box along the track (wrapping), and how much it pulls.
            let pull = boxes
                .iter()
                .map(|(s_box, free)| {
                    let ds = math::rem_euclid(s - s_box + length / 2.0, length) - length / 2.0;
                    (weight(ds), ds.abs(), *free)
                })
                .filter(|(w, _, _)| *w > 0.0)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match pull {
                Some((w, _, free)) => {
                    let lane_point = lanes.line(free).points_m()[i];
                    *c + (lane_point - *c) * (w * AVOID_LANE_SHARE)
                }
                None => *c,
            }
        })
        .collect();
    Polyline::new(points)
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
