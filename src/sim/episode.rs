//! An episode as the simulator records it: a [`TraceStep`] per step, the [`Status`] it ended
//! with, and what is read off it ([`EpisodeSummary`], [`EpisodeMetrics`]).

use std::sync::Arc;

use glam::DVec2;
use serde::Serialize;

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::deepracer::objects::Scene;
use crate::deepracer::params::Params;
use crate::reward::{Breakdown, RewardFailure, RewardFunction};
use crate::sim::car::CarState;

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
    /// The reward function failed at this step (raised, NaN, ±inf, |r| > 1e5, a non-number):
    /// DeepRacer fails the job here.
    RewardError,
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
            Status::RewardError => "reward error",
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
    /// The objects on the track as this step's `params` saw them (`None` in a time trial):
    /// one scene for a whole episode of boxes, a new one each step when bots move.
    pub scene: Option<Arc<Scene>>,
}

/// A finished episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Episode {
    pub start_fraction: f64,
    pub steps: Vec<TraceStep>,
    /// The final status.
    pub status: Status,
    /// Why the reward function stopped the episode ([`Status::RewardError`]); its last step is
    /// the call that failed.
    pub failure: Option<RewardFailure>,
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

    /// The params of the steps the reward function was called on, in order.
    pub fn called_params(&self) -> impl Iterator<Item = &Params> {
        self.steps
            .iter()
            .filter(|s| s.reward.is_some())
            .map(|s| &s.params)
    }

    /// The same trajectory scored by another reward function from its current state (restart
    /// it first for a fresh process): every called step's breakdown replaced, the rest kept. A
    /// failed call ends the copy there, as it would have ended the episode (an episode that
    /// another reward already ended keeps its end).
    pub fn rescored(&self, reward: &mut dyn RewardFunction) -> Episode {
        let called: Vec<&Params> = self.called_params().collect();
        let (rewards, failure) = reward.call_many(&called);
        self.clone().paid(rewards, failure)
    }

    /// The episode with its called steps paid by `rewards` (in order): driven with a
    /// [`crate::reward::host::Recorder`] and paid by what a host returned, or re-scored. A
    /// `failure` ends it at the call after the last reward, as it would have ended the episode
    /// (an episode that an earlier reward already ended keeps its end).
    pub fn paid(mut self, rewards: Vec<Breakdown>, failure: Option<RewardFailure>) -> Episode {
        let mut rewards = rewards.into_iter();
        for k in 0..self.steps.len() {
            if self.steps[k].reward.is_none() {
                continue;
            }
            match rewards.next() {
                Some(breakdown) => self.steps[k].reward = Some(breakdown),
                None => {
                    let step = &mut self.steps[k];
                    step.reward = None;
                    step.status = Status::RewardError;
                    self.status = Status::RewardError;
                    self.failure = Some(match failure {
                        Some(f) => f.at_call(&step.params),
                        None => RewardFailure::new(
                            crate::reward::FailureKind::Runtime,
                            "the reward host answered fewer calls than were made",
                        )
                        .at_call(&step.params),
                    });
                    self.steps.truncate(k + 1);
                    break;
                }
            }
        }
        self
    }

    /// The discounted return G_t = Σ_k γ^k r_{t+k} at each called step, in order: what a
    /// policy trained with discount γ maximises ([`discounted_returns`]).
    pub fn discounted_returns(&self, gamma: f64) -> Vec<f64> {
        let rewards: Vec<f64> = self
            .steps
            .iter()
            .filter_map(|s| s.reward.as_ref().map(|b| b.total))
            .collect();
        discounted_returns(&rewards, gamma)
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
            crashes: self
                .steps
                .iter()
                .filter(|s| s.status == Status::Crashed)
                .count(),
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
    pub(super) fn add(&mut self, step: &TraceStep) {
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
    /// Steps logged `crashed`: more than one only under the evaluation's restarts
    /// ([`crate::sim::CrashResets`]).
    pub crashes: usize,
}

/// G_t = Σ_k γ^k r_{t+k} for every t, computed backwards (G_t = r_t + γ·G_{t+1}; the episode
/// ends after the last reward).
///
/// ```
/// use reward_studio::sim::discounted_returns;
/// assert_eq!(discounted_returns(&[1.0, 2.0, 4.0], 0.5), [3.0, 4.0, 4.0]);
/// ```
pub fn discounted_returns(rewards: &[f64], gamma: f64) -> Vec<f64> {
    let mut returns = vec![0.0; rewards.len()];
    let mut next = 0.0;
    for (g, r) in returns.iter_mut().zip(rewards).rev() {
        next = r + gamma * next;
        *g = next;
    }
    returns
}

/// The front-point path of an episode (for drawing and figures).
pub fn front_points_m(steps: &[TraceStep]) -> Vec<DVec2> {
    steps
        .iter()
        .map(|s| DVec2::new(s.params.x, s.params.y))
        .collect()
}
