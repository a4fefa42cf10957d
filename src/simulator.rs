//! Episodes exactly as DeepRacer runs them (DEEPRACER.md §5), at 15 Hz, deterministic.
//!
//! Each step t: the driver chooses a_t from the current state; the state is read *before* a_t
//! acts and `params` are built with a_t's commanded values; the status is judged on that
//! state; the reward is called (from step 2 on — step 1 is PREPARE: no call, the car is held);
//! then the car moves for 1/15 s under a_t.
//!
//! Termination: lap complete (progress ≥ 100) > off track (all four wheels off) > immobilised
//! (base_link moved ≤ 0.3 mm for 15 consecutive steps) > reversed (progress fell for 15
//! consecutive steps) > the step cap.
//!
//! ```
//! use reward_studio::{catalog, simulator::{Simulator, Status}, driver::PurePursuit};
//! use reward_studio::reward::{RewardEngine, presets};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let sim = Simulator::new(&track);
//! let mut engine = RewardEngine::new(presets::preset("centerline").unwrap());
//! let episode = sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0);
//! assert_eq!(episode.status, Status::LapComplete);
//! assert!(episode.steps[0].reward.is_none()); // PREPARE
//! ```

use glam::DVec2;
use serde::Serialize;

use crate::action_space::{Action, ActionSpace};
use crate::car::{CarModel, CarState};
use crate::driver::{Driver, DriverView};
use crate::params::{BasePose, Params, ParamsBuilder, Progress};
use crate::reward::{Breakdown, RewardEngine};
use crate::rng::SplitMix64;
use crate::track::Track;

/// One simulator step: the camera frame rate.
pub const STEP_SECS: f64 = 1.0 / 15.0;
/// `NUMBER_OF_REVERSE_COUNTS` and the immobilised count.
pub const TERMINATION_COUNT: u32 = 15;
/// base_link moving at most this far in a step counts as immobile.
pub const IMMOBILE_DISTANCE_M: f64 = 0.0003;
/// The default step cap of an episode (200 s of driving).
pub const DEFAULT_MAX_STEPS: u32 = 3000;

/// The status of a step (the simtrace `episode_status`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    #[default]
    Prepare,
    InProgress,
    LapComplete,
    OffTrack,
    Immobilized,
    Reversed,
    /// The episode reached the step cap.
    StepLimit,
    /// Logged only: a collision with a bot or an obstacle.
    Crashed,
    /// Logged only: an evaluation reset's pause (no reward call).
    Pause,
    /// Logged only: a virtual event's time limit.
    TimeUp,
}

impl Status {
    pub fn is_terminal(self) -> bool {
        !matches!(self, Status::Prepare | Status::InProgress | Status::Pause)
    }

    /// A simtrace `episode_status` (`None` for an empty or unknown one).
    pub fn from_log(status: &str) -> Option<Self> {
        Some(match status {
            "prepare" => Status::Prepare,
            "in_progress" => Status::InProgress,
            "lap_complete" => Status::LapComplete,
            "off_track" => Status::OffTrack,
            "immobilized" => Status::Immobilized,
            "reversed" => Status::Reversed,
            "crashed" => Status::Crashed,
            "pause" | "park" => Status::Pause,
            "time_up" => Status::TimeUp,
            _ => return None,
        })
    }

    pub fn label(self) -> &'static str {
        match self {
            Status::Prepare => "prepare",
            Status::InProgress => "in progress",
            Status::LapComplete => "lap complete",
            Status::OffTrack => "off track",
            Status::Immobilized => "immobilised",
            Status::Reversed => "reversed",
            Status::StepLimit => "step limit",
            Status::Crashed => "crashed",
            Status::Pause => "pause",
            Status::TimeUp => "time up",
        }
    }
}

/// One step of an episode or of a replayed log.
#[derive(Clone, Debug, PartialEq)]
pub struct TraceStep {
    /// The car as read at this step (before the step's action acts).
    pub car: CarState,
    /// The commanded action of this step.
    pub action: Action,
    pub params: Params,
    /// None on PREPARE (and pause) rows: the reward function is not called.
    pub reward: Option<Breakdown>,
    pub status: Status,
    /// Simulated time of the reading, from the first step.
    pub time_secs: f64,
}

/// A finished episode.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    pub start_fraction: f64,
    pub steps: Vec<TraceStep>,
    /// The final status.
    pub status: Status,
}

impl Episode {
    pub fn summary(&self) -> EpisodeSummary {
        let mut summary = EpisodeSummary::default();
        self.steps.iter().for_each(|step| summary.add(step));
        summary.status = self.status;
        summary
    }

    /// The time from the first moving step to the lap-complete reading.
    pub fn lap_time_secs(&self) -> Option<f64> {
        self.summary().lap_time_secs()
    }

    /// The highest progress reached (%).
    pub fn completion_pct(&self) -> f64 {
        self.steps
            .iter()
            .map(|s| s.params.progress.value())
            .fold(0.0, f64::max)
    }

    /// The same trajectory scored by another design (a fresh reward process, as DeepRacer
    /// starts one per episode): every called step's breakdown replaced, the rest kept.
    pub fn rescored(&self, design: crate::reward::Design) -> Episode {
        let mut engine = RewardEngine::new(design);
        let mut out = self.clone();
        for step in &mut out.steps {
            if step.reward.is_some() {
                step.reward = Some(engine.reward(&step.params));
            }
        }
        out
    }

    pub fn total_reward(&self) -> f64 {
        self.steps
            .iter()
            .filter_map(|s| s.reward.as_ref())
            .map(|b| b.total)
            .sum()
    }

    /// The statistics the CLI prints and the app shows.
    pub fn metrics(&self) -> EpisodeMetrics {
        let called: Vec<&TraceStep> = self.steps.iter().filter(|s| s.reward.is_some()).collect();
        let n = called.len();
        let mean = |f: &dyn Fn(&TraceStep) -> f64| {
            if n == 0 {
                0.0
            } else {
                called.iter().map(|s| f(s)).sum::<f64>() / n as f64
            }
        };
        let steering_changes: Vec<f64> = called
            .windows(2)
            .map(|w| (w[1].action.steering_angle_deg - w[0].action.steering_angle_deg).abs())
            .collect();
        let mean_abs_steering_change_deg = if steering_changes.is_empty() {
            0.0
        } else {
            steering_changes.iter().sum::<f64>() / steering_changes.len() as f64
        };
        let steering_rate_rms_degps = if steering_changes.is_empty() {
            0.0
        } else {
            (steering_changes.iter().map(|d| d * d).sum::<f64>() / steering_changes.len() as f64)
                .sqrt()
                / STEP_SECS
        };
        let off_track_count = self
            .steps
            .windows(2)
            .filter(|w| w[0].params.all_wheels_on_track && !w[1].params.all_wheels_on_track)
            .count();
        let total_reward = self.total_reward();
        EpisodeMetrics {
            status: self.status,
            steps: self.steps.len(),
            lap_time_secs: self.lap_time_secs(),
            completion_pct: self.completion_pct(),
            off_track_count,
            mean_abs_steering_change_deg,
            steering_rate_rms_degps,
            cross_track_rms_m: mean(&|s| s.params.distance_from_center.powi(2)).sqrt(),
            mean_speed_mps: mean(&|s| s.car.speed_mps),
            total_reward,
            mean_reward: if n == 0 { 0.0 } else { total_reward / n as f64 },
        }
    }
}

/// What an episode came to, gathered step by step ([`Simulator::rollout`]) or from a kept
/// trace ([`Episode::summary`]); both give the same values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeSummary {
    pub status: Status,
    pub steps: usize,
    /// The highest progress (%).
    pub completion_pct: f64,
    pub total_reward: f64,
    /// `steps` of the last reading (2 on the first call).
    pub last_params_steps: f64,
}

impl EpisodeSummary {
    fn add(&mut self, step: &TraceStep) {
        self.steps += 1;
        self.status = step.status;
        self.completion_pct = self.completion_pct.max(step.params.progress.value());
        self.total_reward += step.reward.as_ref().map_or(0.0, |b| b.total);
        self.last_params_steps = step.params.steps;
    }

    /// As [`Episode::lap_time_secs`].
    pub fn lap_time_secs(&self) -> Option<f64> {
        (self.status == Status::LapComplete)
            .then(|| (self.last_params_steps - 2.0).max(0.0) * STEP_SECS)
    }
}

/// An episode's statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeMetrics {
    pub status: Status,
    pub steps: usize,
    pub lap_time_secs: Option<f64>,
    /// The highest progress (%).
    pub completion_pct: f64,
    /// Excursions: steps where the car went from all wheels on to a wheel off.
    pub off_track_count: usize,
    /// Mean |Δ commanded steering| between consecutive calls (degrees).
    pub mean_abs_steering_change_deg: f64,
    /// RMS of the commanded steering rate (degrees per second).
    pub steering_rate_rms_degps: f64,
    /// RMS distance of the front point from the centre line.
    pub cross_track_rms_m: f64,
    /// Mean actual speed over the called steps.
    pub mean_speed_mps: f64,
    pub total_reward: f64,
    pub mean_reward: f64,
}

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
        }
    }

    /// Run one episode from `start_fraction` of the lap.
    pub fn run_episode(
        &self,
        driver: &mut dyn Driver,
        engine: &mut RewardEngine,
        start_fraction: f64,
    ) -> Episode {
        self.run_numbered_episode(driver, engine, start_fraction, 0)
    }

    /// As [`Self::run_episode`], as the `index`-th episode of a run (it seeds the noise).
    pub fn run_numbered_episode(
        &self,
        driver: &mut dyn Driver,
        engine: &mut RewardEngine,
        start_fraction: f64,
        index: u64,
    ) -> Episode {
        let mut steps = Vec::with_capacity(256);
        let status = self.drive(driver, engine, start_fraction, index, &mut |step| {
            steps.push(step)
        });
        Episode {
            start_fraction,
            steps,
            status,
        }
    }

    /// The same episode as [`Self::run_numbered_episode`] without keeping its steps: only the
    /// summary a trainer needs (what it costs to keep a trace is then not paid).
    pub fn rollout(
        &self,
        driver: &mut dyn Driver,
        engine: &mut RewardEngine,
        start_fraction: f64,
        index: u64,
    ) -> EpisodeSummary {
        let mut summary = EpisodeSummary::default();
        summary.status = self.drive(driver, engine, start_fraction, index, &mut |step| {
            summary.add(&step)
        });
        summary
    }

    /// The episode loop: every step goes to `visit`, in order; returns the final status. (What
    /// [`Self::run_numbered_episode`] and [`Self::rollout`] are built on; a learner that needs
    /// every step's reward without the kept trace calls it directly.)
    pub fn drive(
        &self,
        driver: &mut dyn Driver,
        engine: &mut RewardEngine,
        start_fraction: f64,
        index: u64,
        visit: &mut dyn FnMut(TraceStep),
    ) -> Status {
        let mut spawn = BasePose::spawn(self.track, start_fraction);
        spawn.yaw_rad = crate::car::wrap_angle_rad(spawn.yaw_rad + self.start_yaw_offset_rad);
        let mut car = CarState::at_rest(spawn);
        let mut builder =
            ParamsBuilder::new(self.track, start_fraction).with_is_reversed(self.is_reversed);
        let mut counters = Counters::default();
        let mut previous_base_m = car.pose.position_m;
        let mut last_action = None;
        let mut rng = SplitMix64::new(
            self.seed ^ start_fraction.to_bits() ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        let stepper = self.model.stepper(STEP_SECS);
        for step in 1..=self.max_steps.max(2) {
            let steps_f = f64::from(step);
            let action = driver.act(&DriverView {
                track: self.track,
                model: &self.model,
                action_space: &self.action_space,
                car: &car,
                builder: &builder,
                engine: &*engine,
                steps: steps_f,
                last_action,
            });
            let prev_progress = builder.prev_progress();
            let params = builder.params(
                &car.pose,
                action.speed_mps,
                action.steering_angle_deg,
                steps_f,
                None,
            );
            let status = if step == 1 {
                Status::Prepare
            } else {
                counters.judge(
                    &params,
                    prev_progress,
                    car.pose.position_m.distance(previous_base_m),
                    step >= self.max_steps,
                )
            };
            let reward = (step >= 2).then(|| engine.reward(&params));
            visit(TraceStep {
                car,
                action,
                params,
                reward,
                status,
                time_secs: f64::from(step - 1) * STEP_SECS,
            });
            if status.is_terminal() {
                return status;
            }
            previous_base_m = car.pose.position_m;
            // PREPARE sends zeros: the car is held at spawn.
            if step >= 2 {
                let noise_deg = if self.steering_noise_deg > 0.0 {
                    self.steering_noise_deg * rng.normal()
                } else {
                    0.0
                };
                car = stepper.step(
                    &car,
                    action.speed_mps,
                    action.steering_angle_deg + noise_deg,
                );
                last_action = Some(action);
            }
        }
        // The last step is at the cap, which is terminal.
        Status::StepLimit
    }

    /// `count` episodes in a row with one engine (one worker process), the start advancing by
    /// `advance` of the lap each episode (DeepRacer's round robin; 0 for a fixed start).
    pub fn run_episodes(
        &self,
        driver: &mut dyn Driver,
        engine: &mut RewardEngine,
        first_start_fraction: f64,
        advance: f64,
        count: usize,
    ) -> Vec<Episode> {
        let mut start = first_start_fraction;
        let mut episodes = Vec::with_capacity(count);
        for index in 0..count {
            episodes.push(self.run_numbered_episode(driver, engine, start, index as u64));
            start = (start + advance) % 1.0;
        }
        episodes
    }
}

/// The reset rules' counters.
#[derive(Default)]
struct Counters {
    immobile: u32,
    reversed: u32,
}

impl Counters {
    fn judge(&mut self, params: &Params, prev_progress: f64, moved_m: f64, at_cap: bool) -> Status {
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

/// The front-point path of an episode (for drawing and figures).
pub fn front_points_m(steps: &[TraceStep]) -> Vec<DVec2> {
    steps
        .iter()
        .map(|s| DVec2::new(s.params.x, s.params.y))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalog;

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
            assert_eq!(c.judge(&p, 5.0, 0.0003, false), Status::InProgress, "{k}");
        }
        assert_eq!(c.judge(&p, 5.0, 0.0, false), Status::Immobilized);
        // A step that moves resets the count.
        let mut c = Counters::default();
        for _ in 1..TERMINATION_COUNT {
            c.judge(&p, 5.0, 0.0, false);
        }
        assert_eq!(c.judge(&p, 5.0, 0.01, false), Status::InProgress);

        let mut c = Counters::default();
        for _ in 1..TERMINATION_COUNT {
            assert_eq!(c.judge(&p, 5.1, 0.01, false), Status::InProgress);
        }
        assert_eq!(c.judge(&p, 5.1, 0.01, false), Status::Reversed);
    }

    #[test]
    fn precedence_lap_then_offtrack_then_the_cap() {
        let mut c = Counters::default();
        let lap = params_with_progress(Progress::Capped, true);
        assert_eq!(c.judge(&lap, 99.0, 0.01, true), Status::LapComplete);
        let off = params_with_progress(Progress::Percent(50.0), true);
        assert_eq!(c.judge(&off, 49.0, 0.01, true), Status::OffTrack);
        let on = params_with_progress(Progress::Percent(50.0), false);
        assert_eq!(c.judge(&on, 49.0, 0.01, true), Status::StepLimit);
    }
}
