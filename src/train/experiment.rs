//! The paper's experiment: train each design with several seeds and compare what the trained
//! policies do — completion, lap time, steering smoothness and line — with their spread.
//!
//! Each run trains with a [`crate::train::Learner`] for a fixed number of iterations, then
//! drives the mean policy from DeepRacer's 20 round-robin starts (0.05 of the lap apart) and
//! averages the episode metrics over them.

use serde::{Deserialize, Serialize};

use std::rc::Rc;

use crate::policy::{Policy, PolicyDriver};
use crate::reward::{RewardFailure, RewardProgram};
use crate::sim::segments::{SegmentSmoothness, SegmentSplit};
use crate::sim::{Simulator, Status};
use crate::train::LearnerSettings;

/// Starts of the evaluation: DeepRacer's round robin.
pub const EVALUATION_STARTS: usize = 20;

/// One trained policy's evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run {
    pub design: String,
    pub seed: u64,
    /// Laps over starts.
    pub completion_rate: f64,
    /// Mean over the completed laps (`None`: no lap).
    pub lap_time_secs: Option<f64>,
    /// Means over the starts' episodes.
    pub mean_abs_steering_change_deg: f64,
    pub steering_rate_rms_degps: f64,
    pub cross_track_rms_m: f64,
    /// The mean actual speed over the starts' called steps (m/s; none in runs saved before
    /// it was kept).
    #[serde(default)]
    pub mean_speed_mps: Option<f64>,
    /// Pooled over the starts' steps, split by segment ([`SegmentSplit`]).
    pub by_segment: SegmentSmoothness,
    pub training_steps: u64,
    /// The mean return of each training iteration (the learning curve).
    pub learning_curve: Vec<f64>,
}

/// Train against `program` (a design or a Python file) with `settings` (their seed) for
/// `iterations` and evaluate the result; its steps are split into curves and straights by
/// `split`.
pub fn run(
    sim: &Simulator<'_>,
    name: &str,
    program: &Rc<dyn RewardProgram>,
    settings: &LearnerSettings,
    iterations: usize,
    split: &SegmentSplit,
) -> Result<Run, RewardFailure> {
    let seed = settings.seed();
    let mut learner = settings.build(sim, program.clone());
    let mut steps = 0;
    let mut learning_curve = Vec::with_capacity(iterations);
    for _ in 0..iterations {
        let iteration = learner.iterate(sim)?;
        steps = iteration.steps;
        learning_curve.push(iteration.mean_return);
    }
    let episodes = evaluate(sim, &learner.policy(), program.as_ref(), EVALUATION_STARTS)?;
    let mut by_segment = SegmentSmoothness::default();
    for episode in &episodes {
        split.add_episode(episode, &mut by_segment);
    }
    let metrics: Vec<_> = episodes.iter().map(|e| e.metrics()).collect();
    let n = metrics.len() as f64;
    let laps: Vec<f64> = metrics.iter().filter_map(|m| m.lap_time_secs).collect();
    let mean =
        |f: &dyn Fn(&crate::sim::EpisodeMetrics) -> f64| metrics.iter().map(f).sum::<f64>() / n;
    Ok(Run {
        design: name.to_owned(),
        seed,
        completion_rate: metrics
            .iter()
            .filter(|m| m.status == Status::LapComplete)
            .count() as f64
            / n,
        lap_time_secs: (!laps.is_empty()).then(|| laps.iter().sum::<f64>() / laps.len() as f64),
        mean_abs_steering_change_deg: mean(&|m| m.mean_abs_steering_change_deg),
        steering_rate_rms_degps: mean(&|m| m.steering_rate_rms_degps),
        cross_track_rms_m: mean(&|m| m.cross_track_rms_m),
        mean_speed_mps: Some(mean(&|m| m.mean_speed_mps)),
        by_segment,
        training_steps: steps,
        learning_curve,
    })
}

/// `policy`'s episodes from `count` starts evenly spread over the lap (episode k from k/count,
/// numbered k), one run of the reward for all of them. A failed reward call ends the
/// evaluation with its failure.
pub fn evaluate(
    sim: &Simulator<'_>,
    policy: &Policy,
    program: &dyn RewardProgram,
    count: usize,
) -> Result<Vec<crate::sim::Episode>, RewardFailure> {
    let mut driver = PolicyDriver::new(policy, sim.track);
    let mut reward = program.start()?;
    let mut episodes = Vec::with_capacity(count);
    for k in 0..count {
        let start = k as f64 / count as f64;
        let mut episode = sim.run_numbered_episode(&mut driver, reward.as_mut(), start, k as u64);
        if let Some(failure) = episode.failure.take() {
            return Err(failure);
        }
        episodes.push(episode);
    }
    Ok(episodes)
}
