//! Trainers that learn a [`Policy`] from a reward alone (a design or a Python file, any
//! [`RewardProgram`]), deterministic for a seed:
//!
//! - [`cem`]: the fast preview, the cross-entropy method over a linear or small MLP policy —
//!   a first lap in a few thousand simulated steps, what the app re-runs on every change;
//! - [`ppo`]: DeepRacer-like clipped PPO with the console's hyperparameters, for discrete and
//!   continuous action spaces.
//!
//! Both report an [`Iteration`] per update for the learning curve and work in small pieces
//! ([`Learner::advance`]), so the browser can train a little every frame; the pieces give the
//! same result as whole iterations. A reward call that fails stops the work with the
//! [`RewardFailure`] (DeepRacer fails the job).

pub mod cem;
pub mod experiment;
pub mod nn;
pub mod ppo;

use std::rc::Rc;

use serde::Serialize;

pub use cem::{TrainSettings, Trainer};

use crate::policy::Policy;
use crate::reward::{RewardFailure, RewardProgram};
use crate::sim::{EpisodeSummary, Simulator, Status};

/// What one iteration achieved, for the learning curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Iteration {
    pub index: usize,
    /// Mean over the population of the summed reward.
    pub mean_return: f64,
    pub best_return: f64,
    /// The mean policy (μ) from every start: mean completion (%), laps, mean lap time.
    pub completion_pct: f64,
    pub laps: usize,
    pub lap_time_secs: Option<f64>,
    /// Simulated steps so far.
    pub steps: u64,
}

/// 2.5 times the steps of a lap at the action space's top speed: room for a slower lap, not
/// for circling for ever.
pub fn auto_max_steps(sim: &Simulator<'_>) -> u32 {
    let top_mps = sim.action_space.max_speed_mps().max(0.1);
    let lap_steps = sim.track.length_m() / top_mps / crate::deepracer::STEP_SECS;
    (2.5 * lap_steps).ceil().clamp(50.0, 20_000.0) as u32
}

/// The step cap of a training episode: `max_steps`, or [`auto_max_steps`]; at least 2.
fn episode_cap(sim: &Simulator<'_>, max_steps: Option<u32>) -> u32 {
    max_steps.unwrap_or_else(|| auto_max_steps(sim)).max(2)
}

/// Run `advance` with an unlimited budget until it reports: one whole iteration (what every
/// trainer's `iterate` is).
fn whole_iteration(
    mut advance: impl FnMut(usize) -> Result<Option<Iteration>, RewardFailure>,
) -> Result<Iteration, RewardFailure> {
    loop {
        if let Some(done) = advance(usize::MAX)? {
            return Ok(done);
        }
    }
}

/// The episodes of `policy` from `starts` evenly spread over the lap (0, 1/k, …), capped at
/// `max_steps`, one fresh run of the reward for all of them.
fn drive_from_starts(
    sim: &Simulator<'_>,
    program: &dyn RewardProgram,
    policy: &Policy,
    starts: usize,
    max_steps: u32,
) -> Result<Vec<EpisodeSummary>, RewardFailure> {
    let mut sim = sim.clone();
    sim.max_steps = max_steps;
    let mut reward = program.start()?;
    let mut driver = crate::policy::PolicyDriver::new(policy, sim.track);
    let k = starts.max(1);
    (0..k)
        .map(|i| sim.rollout(&mut driver, reward.as_mut(), i as f64 / k as f64, i as u64))
        .collect()
}

/// The learning-curve entry of an iteration whose mean policy gave `summaries`.
fn report(
    index: usize,
    mean_return: f64,
    best_return: f64,
    summaries: &[EpisodeSummary],
    steps: u64,
) -> Iteration {
    let laps: Vec<f64> = summaries.iter().filter_map(|s| s.lap_time_secs()).collect();
    Iteration {
        index,
        mean_return,
        best_return,
        completion_pct: summaries.iter().map(|s| s.completion_pct).sum::<f64>()
            / summaries.len().max(1) as f64,
        laps: summaries
            .iter()
            .filter(|s| s.status == Status::LapComplete)
            .count(),
        lap_time_secs: (!laps.is_empty()).then(|| laps.iter().sum::<f64>() / laps.len() as f64),
        steps,
    }
}

/// Which trainer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// The cross-entropy method (the fast preview).
    #[default]
    Cem,
    /// Clipped PPO with the console's hyperparameters.
    Ppo,
}

impl Algorithm {
    pub fn label(self) -> &'static str {
        match self {
            Self::Cem => "CEM (fast preview)",
            Self::Ppo => "PPO (DeepRacer-like)",
        }
    }
}

/// Either trainer, behind one interface.
pub enum Learner {
    Cem(Box<Trainer>),
    Ppo(Box<ppo::PpoTrainer>),
}

impl Learner {
    /// Do up to `budget` units of work (a CEM candidate, a PPO episode or minibatch); the
    /// iteration's report when one finished.
    pub fn advance(
        &mut self,
        sim: &Simulator<'_>,
        budget: usize,
    ) -> Result<Option<Iteration>, RewardFailure> {
        match self {
            Self::Cem(t) => t.advance(sim, budget),
            Self::Ppo(t) => t.advance(sim, budget),
        }
    }

    /// One whole iteration.
    pub fn iterate(&mut self, sim: &Simulator<'_>) -> Result<Iteration, RewardFailure> {
        whole_iteration(|budget| self.advance(sim, budget))
    }

    /// The current deterministic policy.
    pub fn policy(&self) -> Policy {
        match self {
            Self::Cem(t) => t.policy(),
            Self::Ppo(t) => t.policy(),
        }
    }

    /// Iterations finished so far.
    pub fn iterations(&self) -> usize {
        match self {
            Self::Cem(t) => t.iterations(),
            Self::Ppo(t) => t.iterations(),
        }
    }

    /// How many start positions an iteration's report drives the policy from.
    pub fn report_starts(&self) -> usize {
        match self {
            Self::Cem(t) => t.settings().starts.max(1),
            Self::Ppo(_) => ppo::REPORT_STARTS,
        }
    }
}

/// Which trainer with which settings: what builds a [`Learner`].
#[derive(Clone, Debug, PartialEq)]
pub enum LearnerSettings {
    Cem(TrainSettings),
    Ppo(ppo::PpoSettings),
}

impl Default for LearnerSettings {
    fn default() -> Self {
        Self::Cem(TrainSettings::default())
    }
}

impl LearnerSettings {
    /// The algorithm's defaults.
    pub fn of(algorithm: Algorithm) -> Self {
        match algorithm {
            Algorithm::Cem => Self::Cem(TrainSettings::default()),
            Algorithm::Ppo => Self::Ppo(ppo::PpoSettings::default()),
        }
    }

    pub fn algorithm(&self) -> Algorithm {
        match self {
            Self::Cem(_) => Algorithm::Cem,
            Self::Ppo(_) => Algorithm::Ppo,
        }
    }

    pub fn seed(&self) -> u64 {
        match self {
            Self::Cem(s) => s.seed,
            Self::Ppo(s) => s.seed,
        }
    }

    pub fn with_seed(mut self, seed: u64) -> Self {
        match &mut self {
            Self::Cem(s) => s.seed = seed,
            Self::Ppo(s) => s.seed = seed,
        }
        self
    }

    /// A learner paid by `program`'s runs.
    pub fn build(&self, sim: &Simulator<'_>, program: impl Into<Rc<dyn RewardProgram>>) -> Learner {
        let program = program.into();
        match self {
            Self::Cem(s) => Learner::Cem(Box::new(Trainer::new(sim, program, s.clone()))),
            Self::Ppo(s) => Learner::Ppo(Box::new(ppo::PpoTrainer::new(sim, program, s.clone()))),
        }
    }
}
