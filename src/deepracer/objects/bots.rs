//! Bot cars as the simulator drives them (OBJECTS.md §5, SIM `bot_cars_agent_ctrl.py` and
//! `track_geom/spline/*.py`): each on a lane spline at a constant rate of centre-line
//! distance, changing lanes on a random schedule, frozen for a while when one runs into the
//! back of the racecar, and seen by `params` one step late.

use serde::{Deserialize, Serialize};

use glam::DVec2;

use crate::geom::cubic::CubicSpline;
use crate::geom::polygon::RingWithHole;
use crate::geom::polyline::Polyline;
use crate::track::Track;
use crate::util::math;
use crate::util::rng::SplitMix64;

use super::lanes::{Lane, Lanes, Pose};
use super::layout;

/// `DIST_THRESHOLD`: a lane vertex this near a lane change's end point is left out of its
/// spline (m).
pub const DIST_THRESHOLD_M: f64 = 0.02;

/// The bot cars of a head-to-bot scenario, with the simulator's keys (OBJECTS.md §2.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Bots {
    /// `NUMBER_OF_BOT_CARS`.
    pub count: usize,
    /// `BOT_CAR_SPEED`: the rate of each bot's centre-line distance (m/s), not its ground
    /// speed, which is slower on the inner lane and faster on the outer.
    pub speed_mps: f64,
    /// `MIN_DISTANCE_BETWEEN_BOT_CARS`: metres of centre line (no per cent here), the first
    /// bot's start and the least gap of a random start.
    pub min_gap_m: f64,
    /// `RANDOMIZE_BOT_CAR_LOCATIONS`: a random start layout every episode.
    pub randomize: bool,
    /// `IS_LANE_CHANGE`.
    pub lane_change: bool,
    /// `LOWER_LANE_CHANGE_TIME` and `UPPER_LANE_CHANGE_TIME`: the cruise between lane changes
    /// is uniform between them (s).
    pub lane_change_secs: [f64; 2],
    /// `LANE_CHANGE_DISTANCE`: the centre-line distance a lane change covers (m); it takes
    /// that over the speed.
    pub lane_change_distance_m: f64,
    /// `PENALTY_SECONDS`: how long every bot freezes after one runs into the back of the
    /// racecar (s). It is no penalty on the car.
    pub penalty_secs: f64,
    /// Seeds the random start layouts and lane-change times: episode `i` draws from the seed
    /// and `i` (the simulator's own generator is unseeded).
    pub seed: u64,
}

impl Default for Bots {
    /// DeepRacer for Cloud's template: three bots at 0.2 m/s, 2 m apart at least, no lane
    /// changes, with the simulator's lane-change and penalty defaults.
    fn default() -> Self {
        Self {
            count: 3,
            speed_mps: 0.2,
            min_gap_m: 2.0,
            randomize: false,
            lane_change: false,
            lane_change_secs: [3.0, 5.0],
            lane_change_distance_m: 1.0,
            penalty_secs: 2.0,
            seed: 0,
        }
    }
}

impl Bots {
    /// The bots' start layout in episode `episode`: centre-line distances (m) and lanes
    /// (OBJECTS.md §5.1), and the generator the episode's lane changes then draw from.
    pub fn start(&self, length_m: f64, episode: u64) -> (Vec<(f64, Lane)>, SplitMix64) {
        let mut rng = SplitMix64::new(
            self.seed
                ^ 0xb07c_a25e_u64
                ^ episode.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        let start = if self.randomize {
            layout::random(self.count, self.min_gap_m, length_m, &mut rng)
        } else {
            layout::even(self.count, self.min_gap_m, length_m)
        };
        (start, rng)
    }

    /// How long a lane change takes (s): its distance over the speed.
    pub fn lane_change_duration_secs(&self) -> f64 {
        self.lane_change_distance_m / self.speed_mps
    }
}

/// A lane as a bot drives it (SIM `TrackSpline`): its vertices, each vertex's centre-line
/// distance made monotonic at the ends, and the periodic spline through them over those
/// distances.
#[derive(Clone, Debug)]
pub struct LanePath {
    /// The lane's vertices, the closing one included.
    points_m: Vec<DVec2>,
    /// Each vertex's projection onto the centre line (m), less L at the start and plus L at
    /// the end where it wraps.
    dists_m: Vec<f64>,
    spline: Option<CubicSpline>,
}

impl LanePath {
    fn new(track: &Track, line: &Polyline) -> Self {
        let centre = track.centre_line();
        let length_m = centre.length_m();
        let mut points_m = line.points_m().to_vec();
        if points_m.first() != points_m.last() {
            // A shapely LinearRing closes itself.
            points_m.push(points_m[0]);
        }
        let mut dists_m: Vec<f64> = points_m.iter().map(|p| centre.project(*p).s_m).collect();
        for d in dists_m.iter_mut() {
            if *d < 0.5 * length_m {
                break;
            }
            *d -= length_m;
        }
        for d in dists_m.iter_mut().skip(1).rev() {
            if *d > 0.5 * length_m {
                break;
            }
            *d += length_m;
        }
        let (mut u, mut x) = unique_sorted(&dists_m, &points_m);
        let lane = Polyline::new(points_m.clone());
        let centre_points = centre.points_m();
        if u[0] > 0.0 {
            u[0] = 0.0;
            x[0] = lane.interpolate(lane.project(centre_points[0]).s_m);
        }
        let last = u.len() - 1;
        if u[last] < length_m {
            u[last] = length_m;
            x[last] = lane.interpolate(lane.project(centre_points[centre_points.len() - 1]).s_m);
        }
        x[last] = x[0];
        Self {
            spline: CubicSpline::periodic(&u, &x),
            points_m,
            dists_m,
        }
    }

    /// The point and direction of travel at centre-line distance `dist_m` (SIM
    /// `eval_spline`: wrapped once into the spline's range, then clamped to it).
    fn eval(&self, dist_m: f64, length_m: f64) -> Option<(DVec2, DVec2)> {
        eval_wrapped(self.spline.as_ref()?, dist_m, length_m)
    }
}

/// The spline's point and tangent at `dist_m`, moved by ±L into its range and clamped there.
fn eval_wrapped(spline: &CubicSpline, dist_m: f64, length_m: f64) -> Option<(DVec2, DVec2)> {
    let (lo, hi) = spline.range();
    let mut d = dist_m;
    if d < lo {
        d += length_m;
    }
    if d > hi {
        d -= length_m;
    }
    Some(spline.point_and_tangent(d))
}

/// `numpy.unique(u, return_index=True)` applied to the points: sorted distinct parameters,
/// each with the point of its first occurrence.
fn unique_sorted(u: &[f64], points: &[DVec2]) -> (Vec<f64>, Vec<DVec2>) {
    let mut order: Vec<usize> = (0..u.len()).collect();
    order.sort_by(|a, b| u[*a].total_cmp(&u[*b]).then(a.cmp(b)));
    order.dedup_by(|b, a| u[*a] == u[*b]);
    (
        order.iter().map(|&i| u[i]).collect(),
        order.iter().map(|&i| points[i]).collect(),
    )
}

/// Python's `bisect_left`, step for step (the lists it searches are not always sorted, so the
/// exact probing matters).
fn bisect_left(a: &[f64], x: f64) -> usize {
    let (mut lo, mut hi) = (0, a.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if a[mid] < x {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Python's `bisect_right`, step for step.
fn bisect_right(a: &[f64], x: f64) -> usize {
    let (mut lo, mut hi) = (0, a.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if x < a[mid] {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// Both lanes' paths on a track, in its driving direction, and the ring the scenes of every
/// step test `objects_left_of_center` against (all of it the track's alone).
#[derive(Clone, Debug)]
pub struct BotPaths {
    inner: LanePath,
    outer: LanePath,
    length_m: f64,
    inner_side: RingWithHole,
}

impl BotPaths {
    pub fn new(track: &Track) -> Self {
        let lanes = Lanes::new(track);
        Self {
            inner: LanePath::new(track, lanes.line(Lane::Inner)),
            outer: LanePath::new(track, lanes.line(Lane::Outer)),
            length_m: track.centre_line().length_m(),
            inner_side: super::keys::inner_side(track),
        }
    }

    /// The track's [`super::keys::inner_side`].
    pub fn inner_side(&self) -> &RingWithHole {
        &self.inner_side
    }

    fn lane(&self, lane: Lane) -> &LanePath {
        match lane {
            Lane::Inner => &self.inner,
            Lane::Outer => &self.outer,
        }
    }

    /// The not-a-knot spline a bot follows from `current_m` to the end of a lane change that
    /// leaves `from` at `start_m` and reaches the other lane at `end_m` (SIM
    /// `LaneChangeSpline`): the old lane's vertices from three before the bot, the start point,
    /// the end point, and four of the new lane's vertices after it.
    fn lane_change(
        &self,
        from: Lane,
        current_m: f64,
        start_m: f64,
        end_m: f64,
    ) -> Option<CubicSpline> {
        let length_m = self.length_m;
        let (old, new) = (self.lane(from), self.lane(from.other()));
        let start_point = old.eval(start_m, length_m)?.0;
        let end_point = new.eval(end_m, length_m)?.0;
        let end_offset = if start_m < end_m { 0.0 } else { length_m };
        let wrap = |i: isize, n: usize| i.rem_euclid(n as isize) as usize;
        let current_prev = bisect_left(&old.dists_m, current_m) as isize - 1;
        let start_prev = bisect_left(&old.dists_m, start_m) as isize - 1;
        let end_next = bisect_right(&new.dists_m, end_m);
        // A loop's closing vertex is its first.
        let (n_old, n_new) = (old.points_m.len() - 1, new.points_m.len() - 1);
        let start_0 = wrap(current_prev - 3, n_old) as isize;
        let start_1 = start_prev;
        let end_0 = end_next;
        let end_1 = (end_next + 3) % n_new;
        let mut starts: Vec<(usize, f64)> = if start_0 < start_1 {
            (start_0..=start_1).map(|i| (i as usize, 0.0)).collect()
        } else {
            (start_0 as usize..n_old)
                .map(|i| (i, -length_m))
                .chain((0..(start_1 + 1).max(0) as usize).map(|i| (i, 0.0)))
                .collect()
        };
        let mut ends: Vec<(usize, f64)> = if end_0 < end_1 {
            (end_0..=end_1).map(|i| (i, end_offset)).collect()
        } else {
            (end_0..n_new)
                .map(|i| (i, end_offset))
                .chain((0..=end_1).map(|i| (i, end_offset + length_m)))
                .collect()
        };
        if starts
            .last()
            .is_some_and(|&(i, _)| old.points_m[i].distance(start_point) < DIST_THRESHOLD_M)
        {
            starts.pop();
        }
        if ends
            .first()
            .is_some_and(|&(i, _)| new.points_m[i].distance(end_point) < DIST_THRESHOLD_M)
        {
            ends.remove(0);
        }
        let mut u = Vec::with_capacity(starts.len() + ends.len() + 2);
        let mut x = Vec::with_capacity(u.capacity());
        for &(i, offset) in &starts {
            u.push(old.dists_m[i] + offset);
            x.push(old.points_m[i]);
        }
        u.extend([start_m, end_m + end_offset]);
        x.extend([start_point, end_point]);
        for &(i, offset) in &ends {
            u.push(new.dists_m[i] + offset);
            x.push(new.points_m[i]);
        }
        let (u, x) = unique_sorted(&u, &x);
        CubicSpline::not_a_knot(&u, &x)
    }
}

/// What a bot follows: its lane, or the spline of a lane change (cruise, change, arrive).
#[derive(Clone, Debug)]
enum Trajectory {
    Lane(Lane),
    Change(CubicSpline),
}

#[derive(Clone, Debug)]
struct Bot {
    initial_m: f64,
    /// The lane it is on, or leaving.
    lane: Lane,
    /// When its current lane change ends (s from the reset); infinite without lane changes,
    /// 0 before the first is planned.
    change_end_secs: f64,
    trajectory: Trajectory,
}

/// The bots of one episode: where they are, and what `params` sees of them.
#[derive(Clone, Debug)]
pub struct Traffic {
    config: Bots,
    bots: Vec<Bot>,
    rng: SplitMix64,
    /// Counted rear-end contacts: each delays every bot by the penalty.
    crashes: u32,
    /// Frozen until this time (s), after a bot ran into the racecar.
    frozen_until_secs: Option<f64>,
    /// Bots start in PREPARE and move from the first judged step on.
    running: bool,
    /// The poses computed at the last step the bots moved (sent to Gazebo: the camera's).
    sent: Vec<Pose>,
    /// The poses `params` and the crash test read: the previous step's (OBJECTS.md §5.5).
    tracked: Vec<Pose>,
}

impl Traffic {
    /// The bots of episode `episode` on a track with these lane paths, at their start.
    pub fn new(paths: &BotPaths, config: &Bots, episode: u64) -> Self {
        let (start, rng) = config.start(paths.length_m, episode);
        let bots = start
            .into_iter()
            .map(|(initial_m, lane)| Bot {
                initial_m,
                lane,
                change_end_secs: if config.lane_change {
                    0.0
                } else {
                    f64::INFINITY
                },
                trajectory: Trajectory::Lane(lane),
            })
            .collect();
        let mut traffic = Self {
            config: config.clone(),
            bots,
            rng,
            crashes: 0,
            frozen_until_secs: None,
            running: false,
            sent: Vec::new(),
            tracked: Vec::new(),
        };
        traffic.sent = traffic.poses(paths, 0.0);
        traffic.tracked = traffic.sent.clone();
        traffic
    }

    /// The bots' poses as `params` and the crash test see them this step.
    pub fn tracked(&self) -> &[Pose] {
        &self.tracked
    }

    /// The bots' poses as computed this step (what the camera sees).
    pub fn sent(&self) -> &[Pose] {
        &self.sent
    }

    /// `BOT_CAR_SPEED` as `params` reports it.
    pub fn speed_mps(&self) -> f64 {
        self.config.speed_mps
    }

    /// Whether the bots are frozen (after running into the racecar).
    pub fn is_frozen(&self) -> bool {
        self.frozen_until_secs.is_some()
    }

    /// The centre-line distance of a bot that started at `initial_m`, at `time_secs` from the
    /// reset: its rate times the time less the freezes, from its start, modulo L.
    fn distance_m(&self, initial_m: f64, time_secs: f64, length_m: f64) -> f64 {
        let elapsed = (time_secs - f64::from(self.crashes) * self.config.penalty_secs).max(0.0);
        math::rem_euclid(initial_m + self.config.speed_mps * elapsed, length_m)
    }

    fn poses(&self, paths: &BotPaths, time_secs: f64) -> Vec<Pose> {
        self.bots
            .iter()
            .enumerate()
            .map(|(i, bot)| {
                let d = self.distance_m(bot.initial_m, time_secs, paths.length_m);
                let evaluated = match &bot.trajectory {
                    Trajectory::Lane(lane) => paths.lane(*lane).eval(d, paths.length_m),
                    Trajectory::Change(spline) => eval_wrapped(spline, d, paths.length_m),
                };
                match evaluated {
                    Some((position_m, tangent)) => Pose {
                        position_m,
                        yaw_rad: math::atan2(tangent.y, tangent.x),
                    },
                    // A lane with too few distinct vertices for a spline: the bot stays put.
                    None => self.sent.get(i).copied().unwrap_or(Pose {
                        position_m: DVec2::ZERO,
                        yaw_rad: 0.0,
                    }),
                }
            })
            .collect()
    }

    /// The step's move, before the racecar reads its state (SIM `send_action`): running bots
    /// plan any lane change due and compute their new poses at `time_secs`.
    pub fn send_action(&mut self, paths: &BotPaths, time_secs: f64) {
        if !self.running || self.frozen_until_secs.is_some() {
            return;
        }
        let duration = self.config.lane_change_duration_secs();
        let length_m = paths.length_m;
        for i in 0..self.bots.len() {
            if time_secs < self.bots[i].change_end_secs {
                continue;
            }
            if self.bots[i].change_end_secs > 0.0 {
                self.bots[i].lane = self.bots[i].lane.other();
            }
            let [lower, upper] = self.config.lane_change_secs;
            let end_secs = time_secs + self.rng.uniform(lower, upper) + duration;
            let initial = self.bots[i].initial_m;
            let current_m = self.distance_m(initial, time_secs, length_m);
            let start_m = self.distance_m(initial, end_secs - duration, length_m);
            let end_m = self.distance_m(initial, end_secs, length_m);
            let bot = &mut self.bots[i];
            bot.change_end_secs = end_secs;
            bot.trajectory = match paths.lane_change(bot.lane, current_m, start_m, end_m) {
                Some(spline) => Trajectory::Change(spline),
                None => Trajectory::Lane(bot.lane),
            };
        }
        self.sent = self.poses(paths, time_secs);
    }

    /// After the racecar's reading (SIM `update_agent`): `params` sees this step's poses from
    /// the next step on.
    pub fn update_agent(&mut self) {
        self.tracked.clone_from(&self.sent);
    }

    /// A bot's progress as the rear-end rule reads it: 100 × its pose's position along the
    /// centre line from waypoint 0 (the simulator's `get_norm_dist` of the bot's pose).
    pub fn progress_of(&self, track: &Track, bot: usize) -> f64 {
        let centre = track.centre_line();
        centre.project(self.sent[bot].position_m).s_m / centre.length_m() * 100.0
    }

    /// The step's judgement (SIM `judge_action`): the first judged step starts the bots; a bot
    /// that ran into the back of the racecar (`rear_ended`) freezes them all for the penalty
    /// and delays their lane changes; frozen bots run again once the penalty has passed.
    pub fn judge(&mut self, time_secs: f64, rear_ended: bool) {
        self.running = true;
        match self.frozen_until_secs {
            Some(until) if time_secs >= until => self.frozen_until_secs = None,
            Some(_) => {}
            None if rear_ended => {
                let penalty = self.config.penalty_secs;
                for bot in &mut self.bots {
                    bot.change_end_secs += penalty;
                }
                self.crashes += 1;
                self.frozen_until_secs = Some(time_secs + penalty);
            }
            None => {}
        }
    }
}

/// A yaw as `params` reports it in bot mode: through the quaternion the simulator stores
/// and back (SIM `euler_to_quaternion`, then yaw = atan2(2(wz + xy), 1 − 2(y² + z²))), which
/// can move it by an ulp.
///
/// ```
/// use reward_studio::deepracer::objects::bots::yaw_through_quaternion;
/// assert_eq!(yaw_through_quaternion(std::f64::consts::FRAC_PI_2), 1.5707963267948963);
/// ```
pub fn yaw_through_quaternion(yaw_rad: f64) -> f64 {
    let (sy, cy) = math::sin_cos(yaw_rad * 0.5);
    // Roll and pitch are 0: x = y = 0, z = sin(yaw/2), w = cos(yaw/2).
    let (z, w) = (sy, cy);
    math::atan2(2.0 * (w * z), 1.0 - 2.0 * (z * z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_bisect_on_sorted_lists() {
        let a = [0.0, 1.0, 1.0, 2.0];
        assert_eq!(bisect_left(&a, 1.0), 1);
        assert_eq!(bisect_right(&a, 1.0), 3);
        assert_eq!(bisect_left(&a, -1.0), 0);
        assert_eq!(bisect_right(&a, 5.0), 4);
    }

    #[test]
    fn unique_keeps_the_first_point_of_a_repeated_parameter() {
        let (u, x) = unique_sorted(
            &[2.0, 0.0, 2.0, 1.0],
            &[DVec2::X, DVec2::Y, DVec2::ONE, DVec2::ZERO],
        );
        assert_eq!(u, vec![0.0, 1.0, 2.0]);
        assert_eq!(x, vec![DVec2::Y, DVec2::ZERO, DVec2::X]);
    }
}
