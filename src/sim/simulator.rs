//! Episodes exactly as DeepRacer runs them (DEEPRACER.md §5), at 15 Hz, deterministic.
//!
//! Each step t: the driver chooses a_t from the current state; the state is read *before* a_t
//! acts and `params` are built with a_t's commanded values; the status is judged on that
//! state; the reward is called (from step 2 on — step 1 is PREPARE: no call, the car is held);
//! then the car moves for 1/15 s under a_t.
//!
//! Termination: lap complete (progress ≥ 100) > crashed (the car's rectangle runs into an
//! obstacle's, OBJECTS.md §7) > off track (all four wheels off) > immobilised
//! (base_link moved ≤ 0.3 mm for 15 consecutive steps) > reversed (progress fell for 15
//! consecutive steps) > the step cap. A reward call that fails ([`RewardFailure`]) ends the
//! episode at that step with [`Status::RewardError`] (and a run of episodes with it), as it
//! fails a DeepRacer job.
//!
//! ```
//! use reward_studio::{drivers::PurePursuit, sim::{Simulator, Status}, track::catalog};
//! use reward_studio::reward::{RewardEngine, presets};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let sim = Simulator::new(&track);
//! let mut engine = RewardEngine::new(presets::preset("centerline").unwrap());
//! let episode = sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0);
//! assert_eq!(episode.status, Status::LapComplete);
//! assert!(episode.steps[0].reward.is_none()); // PREPARE
//! ```

use crate::deepracer::STEP_SECS;
use std::sync::Arc;

use glam::DVec2;

use crate::deepracer::action_space::{Action, ActionSpace};
use crate::deepracer::objects::{
    BotPaths, Bots, Object, ObjectKind, Obstacles, Scene, TrackTables, Traffic,
};
use crate::deepracer::params::{BasePose, Params, ParamsBuilder, Progress};
use crate::reward::{RewardFailure, RewardFunction};
use crate::sim::car::{CarModel, CarState, HeadingCache};
use crate::sim::{Driver, DriverView, Episode, EpisodeSummary, Status, TraceStep};
use crate::track::Track;
use crate::util::rng::SplitMix64;

/// `NUMBER_OF_REVERSE_COUNTS` and the immobilised count.
pub const TERMINATION_COUNT: u32 = 15;
/// base_link moving at most this far in a step counts as immobile.
pub const IMMOBILE_DISTANCE_M: f64 = 0.0003;
/// `CLOSEST_OBJ_GAP`: an object this near the start (m of centre line) moves the car's
/// spawn onto the other lane.
pub const START_OBJECT_GAP_M: f64 = 1.0;
/// The default step cap of an episode (200 s of driving).
pub const DEFAULT_MAX_STEPS: u32 = 3000;

/// DeepRacer's evaluation after a crash (OBJECTS.md §7): while resets are left, a crash does
/// not end the episode. The crash's step is logged `crashed` (the reward sees `is_crashed`),
/// the car then pauses for `COLLISION_PENALTY` seconds (steps logged `pause`, no reward call,
/// not collidable; the clock and the step count run on, so the lap time holds the penalty),
/// and starts again from rest `RESET_BEHIND_DIST` behind the box it hit, on the lane away
/// from it — or, after a bot, where it stands. Training has none (`NUMBER_OF_RESETS` 0).
/// An off-track still ends the episode here: DEEPRACER.md does not say where DeepRacer's
/// evaluation puts the car back after one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrashResets {
    /// `NUMBER_OF_RESETS`: the crashes the car may restart after.
    pub resets: u32,
    /// `COLLISION_PENALTY`: the pause after each (s).
    pub penalty_secs: f64,
    /// `RESET_BEHIND_DIST`: how far behind the box it restarts (m of centre line).
    pub behind_m: f64,
}

impl Default for CrashResets {
    /// DeepRacer for Cloud's evaluation: 100 resets (`DR_EVAL_MAX_RESETS`), 5 s
    /// (`DR_COLLISION_PENALTY`), 1 m (`DR_EVAL_RESET_BEHIND_DIST`).
    fn default() -> Self {
        Self {
            resets: 100,
            penalty_secs: 5.0,
            behind_m: 1.0,
        }
    }
}

/// How far along the centre line from the car a box may be to be the one a crash restarts
/// behind (m, OBJECTS.md §7).
pub const RESET_OBJECT_GAP_M: f64 = 1.0;

/// A track, a car and an action space.
#[derive(Clone, Debug)]
pub struct Simulator<'t> {
    pub track: &'t Track,
    pub model: CarModel,
    pub action_space: ActionSpace,
    /// `is_reversed` in params (the track must already be the reversed one).
    pub is_reversed: bool,
    pub max_steps: u32,
    /// Actuator noise: the executed steering is the command plus N(0, σ²) degrees (the params
    /// still report the command, as DeepRacer's do). 0 for none.
    pub steering_noise_deg: f64,
    /// Seeds the noise; each episode draws from `seed` mixed with its start.
    pub seed: u64,
    /// Added to the spawn yaw (π starts the car facing backwards: a what-if, not DeepRacer).
    pub start_yaw_offset_rad: f64,
    /// Boxes on the track (object avoidance); `None` is a time trial.
    pub obstacles: Option<Obstacles>,
    /// Bot cars on the track (head-to-bot); `None` (or none of them) for no bots.
    pub bots: Option<Bots>,
    /// The evaluation's restarts after a crash; `None` (training): a crash ends the episode.
    pub crash_resets: Option<CrashResets>,
    /// The bots' lane splines on this track, fitted on the first episode with bots (they
    /// depend on the track alone), shared by the simulator's clones.
    bot_paths: Arc<std::sync::OnceLock<Arc<BotPaths>>>,
    /// The track's lanes and inner side, built on the first episode with objects and shared
    /// by the clones (a trainer drives each candidate on a clone).
    tables: Arc<std::sync::OnceLock<TrackTables>>,
}

impl<'t> Simulator<'t> {
    pub fn new(track: &'t Track) -> Self {
        Self {
            track,
            model: CarModel::default(),
            action_space: ActionSpace::default(),
            is_reversed: false,
            max_steps: DEFAULT_MAX_STEPS,
            steering_noise_deg: 0.0,
            seed: 0,
            start_yaw_offset_rad: 0.0,
            obstacles: None,
            bots: None,
            crash_resets: None,
            bot_paths: Arc::default(),
            tables: Arc::default(),
        }
    }

    /// The track's tables for placing and reading objects (built on the first call).
    fn tables(&self) -> &TrackTables {
        self.tables.get_or_init(|| TrackTables::new(self.track))
    }

    /// What is on its track.
    pub fn scenario(&self) -> crate::deepracer::objects::Scenario {
        crate::deepracer::objects::Scenario {
            obstacles: self.obstacles.clone(),
            bots: self.bots.clone(),
        }
    }

    /// The objects as the first step of episode `index` sees them: its boxes, then its bots
    /// where they start (`None` in a time trial). What a probe of the track that is not
    /// driven (the audit's standing still, its landscape) puts on it.
    pub fn scene_at_start(&self, index: u64) -> Option<Arc<crate::deepracer::objects::Scene>> {
        ObjectsOnTrack::new(self, index).scene(self.track)
    }

    /// Run one episode from `start_fraction` of the lap.
    pub fn run_episode(
        &self,
        driver: &mut dyn Driver,
        reward: &mut dyn RewardFunction,
        start_fraction: f64,
    ) -> Episode {
        self.run_numbered_episode(driver, reward, start_fraction, 0)
    }

    /// As [`Self::run_episode`], as the `index`-th episode of a run (it seeds the noise).
    pub fn run_numbered_episode(
        &self,
        driver: &mut dyn Driver,
        reward: &mut dyn RewardFunction,
        start_fraction: f64,
        index: u64,
    ) -> Episode {
        let mut steps = Vec::with_capacity(256);
        let ending = self.drive(driver, reward, start_fraction, index, &mut |step| {
            steps.push(step)
        });
        let (status, failure) = match ending {
            Ok(status) => (status, None),
            Err(failure) => (Status::RewardError, Some(failure)),
        };
        Episode {
            start_fraction,
            steps,
            status,
            failure,
        }
    }

    /// The same episode as [`Self::run_numbered_episode`] without keeping its steps: only the
    /// summary a trainer needs (what it costs to keep a trace is then not paid).
    pub fn rollout(
        &self,
        driver: &mut dyn Driver,
        reward: &mut dyn RewardFunction,
        start_fraction: f64,
        index: u64,
    ) -> Result<EpisodeSummary, RewardFailure> {
        let mut summary = EpisodeSummary::default();
        summary.status = self.drive(driver, reward, start_fraction, index, &mut |step| {
            summary.add(&step)
        })?;
        Ok(summary)
    }

    /// The episode loop: every step goes to `visit`, in order; returns the final status. (What
    /// [`Self::run_numbered_episode`] and [`Self::rollout`] are built on; a learner that needs
    /// every step's reward without the kept trace calls it directly.) A failed reward call is
    /// visited as a [`Status::RewardError`] step without a reward, then returned.
    pub fn drive(
        &self,
        driver: &mut dyn Driver,
        reward: &mut dyn RewardFunction,
        start_fraction: f64,
        index: u64,
        visit: &mut dyn FnMut(TraceStep),
    ) -> Result<Status, RewardFailure> {
        let mut objects = ObjectsOnTrack::new(self, index);
        let mut scene = objects.scene(self.track);
        let mut spawn = match scene
            .as_deref()
            .and_then(|scene| self.lane_start(scene, start_fraction))
        {
            Some(on_lane) => on_lane,
            None => BasePose::spawn(self.track, start_fraction),
        };
        spawn.yaw_rad = crate::sim::car::wrap_angle_rad(spawn.yaw_rad + self.start_yaw_offset_rad);
        let mut car = CarState::at_rest(spawn);
        let mut builder = ParamsBuilder::new(self.track, start_fraction)
            .with_is_reversed(self.is_reversed)
            .with_scene(scene.clone());
        let mut counters = Counters::default();
        let mut previous_base_m = car.pose.position_m;
        let mut last_action = None;
        let mut rng = SplitMix64::new(
            self.seed ^ start_fraction.to_bits() ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        let stepper = self.model.stepper(STEP_SECS);
        let mut heading = HeadingCache::default();
        // The evaluation's restarts: how many were used, and the pause under way (the pause
        // steps left, and the pose the car restarts from once none are).
        let mut resets_used = 0;
        let mut paused: Option<(u32, BasePose)> = None;
        for step in 1..=self.max_steps.max(2) {
            let steps_f = f64::from(step);
            let time_secs = f64::from(step - 1) * STEP_SECS;
            // Bots move first; `params` sees where they were a step ago (OBJECTS.md §5.5).
            if objects.send_action(time_secs) {
                scene = objects.scene(self.track);
                builder.set_scene(scene.clone());
            }
            if let Some((0, restart)) = paused {
                car = CarState::at_rest(restart);
                counters = Counters::default();
                previous_base_m = car.pose.position_m;
                last_action = None;
                heading = HeadingCache::default();
                paused = None;
            }
            if let Some((left, restart)) = paused {
                // The pause sends zeros and calls no reward; nothing collides.
                let params = builder.params_with_heading(
                    &car.pose,
                    heading.sin_cos(car.pose.yaw_rad),
                    0.0,
                    0.0,
                    steps_f,
                    None,
                );
                objects.update_agent();
                objects.judge(time_secs, false);
                let status = if step >= self.max_steps {
                    Status::StepLimit
                } else {
                    Status::Pause
                };
                visit(TraceStep {
                    car,
                    action: Action {
                        steering_angle_deg: 0.0,
                        speed_mps: 0.0,
                    },
                    params,
                    reward: None,
                    status,
                    time_secs,
                    scene: scene.clone(),
                });
                if status.is_terminal() {
                    return Ok(status);
                }
                paused = Some((left - 1, restart));
                continue;
            }
            let action = driver.act(&DriverView {
                track: self.track,
                model: &self.model,
                action_space: &self.action_space,
                car: &car,
                builder: &builder,
                reward: &*reward,
                steps: steps_f,
                last_action,
            });
            let prev_progress = builder.prev_progress();
            // The heading's sine and cosine are those the car step ended on (a `sin_cos` fewer).
            let mut params = builder.params_with_heading(
                &car.pose,
                heading.sin_cos(car.pose.yaw_rad),
                action.speed_mps,
                action.steering_angle_deg,
                steps_f,
                None,
            );
            // The crash test runs on every step, but a contact counts only in RUN (not in
            // PREPARE), and `is_crashed` is true only on the step it ends (OBJECTS.md §7). A
            // bot that runs into the car from behind is no crash: it freezes the bots (§5.4).
            let contact = match (&scene, step >= 2) {
                (Some(scene), true) => {
                    objects.contact(self.track, scene, &params, car.pose.yaw_rad, start_fraction)
                }
                _ => Contact::None,
            };
            objects.update_agent();
            let crashed = contact == Contact::Crash;
            let status = if step == 1 {
                Status::Prepare
            } else {
                counters.judge(
                    &params,
                    prev_progress,
                    car.pose.position_m.distance(previous_base_m),
                    crashed,
                    step >= self.max_steps,
                )
            };
            params.is_crashed = status == Status::Crashed;
            objects.judge(time_secs, contact == Contact::RearEnded);
            // The step is built once and the reward moved into it: a trace step is most of a
            // kilobyte, and copies of it and its parts were an eighth of a step's cost. (Moving
            // it whole into `visit` costs no copy so long as nothing borrows into it mutably
            // across a call: a `&mut trace_step.reward` handed to the reward made one.)
            let mut trace_step = TraceStep {
                car,
                action,
                params,
                reward: None,
                status,
                time_secs,
                scene: scene.clone(),
            };
            // PREPARE (step 1) calls no reward; a failed call is the episode's last step.
            let mut failure = None;
            if step >= 2 {
                match reward.call(&trace_step.params) {
                    Ok(breakdown) => trace_step.reward = Some(breakdown),
                    Err(failed) => {
                        failure = Some(failed.at_call(&trace_step.params));
                        trace_step.status = Status::RewardError;
                    }
                }
            }
            let front_m = DVec2::new(trace_step.params.x, trace_step.params.y);
            visit(trace_step);
            if let Some(failure) = failure {
                return Err(failure);
            }
            if status == Status::Crashed
                && let Some(rules) = self.crash_resets.filter(|r| resets_used < r.resets)
                && let Some(scene) = scene.as_deref()
            {
                resets_used += 1;
                let restart = self
                    .crash_restart(scene, front_m, rules.behind_m)
                    .unwrap_or(car.pose);
                let pause_steps = (rules.penalty_secs.max(0.0) / STEP_SECS).round() as u32;
                paused = Some((pause_steps, restart));
                continue;
            }
            if status.is_terminal() {
                return Ok(status);
            }
            previous_base_m = car.pose.position_m;
            // PREPARE sends zeros: the car is held at spawn.
            if step >= 2 {
                let noise_deg = if self.steering_noise_deg > 0.0 {
                    self.steering_noise_deg * rng.normal()
                } else {
                    0.0
                };
                car = stepper.step_carrying(
                    &car,
                    action.speed_mps,
                    action.steering_angle_deg + noise_deg,
                    &mut heading,
                );
                last_action = Some(action);
            }
        }
        // The last step is at the cap, which is terminal.
        Ok(Status::StepLimit)
    }

    /// The training spawn's test (OBJECTS.md §4.6): with an object within 1 m of the start
    /// along the centre line (|d_object − d_start|, no wrap at the line, as the simulator has
    /// it), the car starts on the lane away from the nearest such object instead of on the
    /// centre line. (The simulator reads the previous episode's poses there, which for random
    /// layouts are stale; this reads the episode's own.)
    fn lane_start(&self, scene: &Scene, start_fraction: f64) -> Option<BasePose> {
        let start_m = start_fraction * self.track.length_m();
        let nearest = (0..scene.objects().len())
            .map(|i| (i, (scene.distance_along_m(i) - start_m).abs()))
            .filter(|(_, gap)| *gap <= START_OBJECT_GAP_M)
            .min_by(|a, b| a.1.total_cmp(&b.1))?
            .0;
        Some(self.away_from(scene, nearest, start_m))
    }

    /// The pose `at_m` along the centre line on the lane away from `scene`'s object `object`,
    /// heading along the lane.
    fn away_from(&self, scene: &Scene, object: usize, at_m: f64) -> BasePose {
        let lanes = &self.tables().lanes;
        let away = lanes
            .nearest(scene.objects()[object].pose.position_m)
            .other();
        let pose = lanes.place(self.track, at_m, away);
        BasePose {
            position_m: pose.position_m,
            yaw_rad: pose.yaw_rad,
        }
    }

    /// Where the car restarts after a crash whose front point was at `front_m` (OBJECTS.md
    /// §7): `behind_m` of centre line behind the nearest box within [`RESET_OBJECT_GAP_M`] of
    /// its own place along the centre line, on the lane away from that box, heading along the
    /// lane. `None` when no box is that near (a bot: the car restarts where it stands).
    fn crash_restart(&self, scene: &Scene, front_m: DVec2, behind_m: f64) -> Option<BasePose> {
        let centre = self.track.centre_line();
        let length_m = centre.length_m();
        let s_m = centre.project(front_m).s_m;
        let (nearest, _) = scene
            .near(s_m, length_m, RESET_OBJECT_GAP_M, RESET_OBJECT_GAP_M)
            .into_iter()
            .find(|(i, _)| scene.objects()[*i].kind == ObjectKind::Box)?;
        let at_m =
            crate::util::math::rem_euclid(scene.distance_along_m(nearest) - behind_m, length_m);
        Some(self.away_from(scene, nearest, at_m))
    }

    /// `count` episodes in a row with one reward function (one worker process), the start
    /// advancing by `advance` of the lap each episode (DeepRacer's round robin; 0 for a fixed
    /// start). A failed reward call ends the run: its episode is the last.
    pub fn run_episodes(
        &self,
        driver: &mut dyn Driver,
        reward: &mut dyn RewardFunction,
        first_start_fraction: f64,
        advance: f64,
        count: usize,
    ) -> Vec<Episode> {
        let mut start = first_start_fraction;
        let mut episodes = Vec::with_capacity(count);
        for index in 0..count {
            let episode = self.run_numbered_episode(driver, reward, start, index as u64);
            let failed = episode.failure.is_some();
            episodes.push(episode);
            if failed {
                break;
            }
            start = (start + advance) % 1.0;
        }
        episodes
    }
}

/// What the crash test found at a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Contact {
    None,
    /// A box, or a bot the car ran into from behind: the episode ends.
    Crash,
    /// A bot ran into the back of the car: no crash, the bots freeze.
    RearEnded,
}

/// An episode's boxes and bots: the boxes stand still, the bots move every step.
struct ObjectsOnTrack {
    /// The episode's boxes, as a scene of their own (the whole episode's when no bots move).
    boxes: Option<Arc<Scene>>,
    /// The bots and their lane paths.
    traffic: Option<(Arc<BotPaths>, Traffic)>,
}

impl ObjectsOnTrack {
    fn new(sim: &Simulator<'_>, episode: u64) -> Self {
        let track = sim.track;
        let boxes = sim
            .obstacles
            .as_ref()
            .map(|obstacles| Arc::new(obstacles.scene_on(track, sim.tables(), episode)));
        let traffic = sim.bots.as_ref().filter(|bots| bots.count > 0).map(|bots| {
            let paths = sim
                .bot_paths
                .get_or_init(|| Arc::new(BotPaths::new(track)))
                .clone();
            let traffic = Traffic::new(&paths, bots, episode);
            (paths, traffic)
        });
        Self { boxes, traffic }
    }

    /// The boxes, in list order (none without obstacles).
    fn boxes(&self) -> &[Object] {
        self.boxes.as_deref().map_or(&[], Scene::objects)
    }

    /// The objects as `params` sees them now: the boxes, then the bots (OBJECTS.md §4.7).
    fn scene(&self, track: &Track) -> Option<Arc<Scene>> {
        let Some((paths, traffic)) = &self.traffic else {
            return self.boxes.clone();
        };
        let objects = self
            .boxes()
            .iter()
            .copied()
            .chain(traffic.tracked().iter().map(|pose| Object {
                kind: ObjectKind::BotCar,
                pose: *pose,
            }))
            .collect();
        Some(Arc::new(Scene::with_inner_side(
            track,
            objects,
            Some(traffic.speed_mps()),
            paths.inner_side(),
        )))
    }

    /// The bots' move at `time_secs`; whether the objects `params` sees may have moved (they
    /// show last step's move).
    fn send_action(&mut self, time_secs: f64) -> bool {
        match &mut self.traffic {
            Some((paths, traffic)) => {
                traffic.send_action(paths, time_secs);
                true
            }
            None => false,
        }
    }

    fn update_agent(&mut self) {
        if let Some((_, traffic)) = &mut self.traffic {
            traffic.update_agent();
        }
    }

    fn judge(&mut self, time_secs: f64, rear_ended: bool) {
        if let Some((_, traffic)) = &mut self.traffic {
            traffic.judge(time_secs, rear_ended);
        }
    }

    /// The crash test on `scene` for the car whose front point and progress `params` hold: the
    /// first object in list order the car's rectangle runs into. A bot is a crash only when
    /// the car is behind it: the car's progress from the start line's own origin against the
    /// bot's (its pose along the centre line); ahead, the bot ran into it; level, neither.
    fn contact(
        &self,
        track: &Track,
        scene: &Scene,
        params: &Params,
        heading_rad: f64,
        start_fraction: f64,
    ) -> Contact {
        let Some(hit) = scene.collided(DVec2::new(params.x, params.y), heading_rad) else {
            return Contact::None;
        };
        let Some(bot) = hit.checked_sub(self.boxes().len()) else {
            return Contact::Crash;
        };
        let Some((_, traffic)) = &self.traffic else {
            return Contact::Crash;
        };
        let car =
            crate::util::math::rem_euclid(params.progress.value() + 100.0 * start_fraction, 100.0);
        let bot = traffic.progress_of(track, bot);
        if car < bot {
            Contact::Crash
        } else if car > bot {
            Contact::RearEnded
        } else {
            Contact::None
        }
    }
}

/// The reset rules' counters.
#[derive(Default)]
struct Counters {
    immobile: u32,
    reversed: u32,
}

impl Counters {
    /// The step's status, by the simulator's precedence: lap complete > crashed > off track >
    /// immobilised > reversed > the step cap.
    fn judge(
        &mut self,
        params: &Params,
        prev_progress: f64,
        moved_m: f64,
        crashed: bool,
        at_cap: bool,
    ) -> Status {
        self.immobile = if moved_m <= IMMOBILE_DISTANCE_M {
            self.immobile + 1
        } else {
            0
        };
        let progress = params.progress.value();
        self.reversed = if progress < prev_progress {
            self.reversed + 1
        } else {
            0
        };
        if params.progress == Progress::Capped || progress >= 100.0 {
            Status::LapComplete
        } else if crashed {
            Status::Crashed
        } else if params.is_offtrack {
            Status::OffTrack
        } else if self.immobile >= TERMINATION_COUNT {
            Status::Immobilized
        } else if self.reversed >= TERMINATION_COUNT {
            Status::Reversed
        } else if at_cap {
            Status::StepLimit
        } else {
            Status::InProgress
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::catalog;
    use std::f64::consts::PI;

    fn params_with_progress(progress: Progress, is_offtrack: bool) -> Params {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let mut p = ParamsBuilder::new(&track, 0.0).params(
            &BasePose::spawn(&track, 0.0),
            1.0,
            0.0,
            2.0,
            None,
        );
        p.progress = progress;
        p.is_offtrack = is_offtrack;
        p
    }

    #[test]
    fn immobilised_after_fifteen_still_steps_and_reversed_after_fifteen_falls() {
        let mut c = Counters::default();
        let p = params_with_progress(Progress::Percent(5.0), false);
        for k in 1..TERMINATION_COUNT {
            assert_eq!(
                c.judge(&p, 5.0, 0.0003, false, false),
                Status::InProgress,
                "{k}"
            );
        }
        assert_eq!(c.judge(&p, 5.0, 0.0, false, false), Status::Immobilized);
        // A step that moves resets the count.
        let mut c = Counters::default();
        for _ in 1..TERMINATION_COUNT {
            c.judge(&p, 5.0, 0.0, false, false);
        }
        assert_eq!(c.judge(&p, 5.0, 0.01, false, false), Status::InProgress);

        let mut c = Counters::default();
        for _ in 1..TERMINATION_COUNT {
            assert_eq!(c.judge(&p, 5.1, 0.01, false, false), Status::InProgress);
        }
        assert_eq!(c.judge(&p, 5.1, 0.01, false, false), Status::Reversed);
    }

    #[test]
    fn the_params_of_a_lap_are_those_built_afresh_from_its_poses() {
        // The simulator hands the params the sine and cosine its car step ended on; a fresh
        // builder fed the same poses in turn computes its own. A lap turns through ±π (the
        // yaw's wrap, where the step's unwrapped end yaw is not the pose's): checked below.
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let sim = Simulator::new(&track);
        let design = crate::reward::presets::preset("paper").unwrap();
        let lap = sim.run_episode(
            &mut crate::drivers::PurePursuit::default(),
            &mut crate::reward::RewardEngine::new(design),
            0.0,
        );
        assert_eq!(lap.status, Status::LapComplete);
        let crossings = lap
            .steps
            .windows(2)
            .filter(|w| (w[1].car.pose.yaw_rad - w[0].car.pose.yaw_rad).abs() > PI)
            .count();
        assert!(crossings >= 1, "the lap never crosses ±π");
        let mut builder = ParamsBuilder::new(&track, 0.0);
        for (k, step) in lap.steps.iter().enumerate() {
            let afresh = builder.params(
                &step.car.pose,
                step.action.speed_mps,
                step.action.steering_angle_deg,
                step.params.steps,
                None,
            );
            assert_eq!(afresh, step.params, "step {}", k + 1);
        }
    }

    #[test]
    fn precedence_lap_then_crash_then_offtrack_then_the_cap() {
        let mut c = Counters::default();
        let lap = params_with_progress(Progress::Capped, true);
        // A crash on the finishing step still counts as a lap (OBJECTS.md §7.2).
        assert_eq!(c.judge(&lap, 99.0, 0.01, true, true), Status::LapComplete);
        let off = params_with_progress(Progress::Percent(50.0), true);
        assert_eq!(c.judge(&off, 49.0, 0.01, true, true), Status::Crashed);
        assert_eq!(c.judge(&off, 49.0, 0.01, false, true), Status::OffTrack);
        let on = params_with_progress(Progress::Percent(50.0), false);
        assert_eq!(c.judge(&on, 49.0, 0.01, false, true), Status::StepLimit);
    }
}
