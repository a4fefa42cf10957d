//! Trainers that learn a [`Policy`] from a reward alone (a design or a Python file, through a
//! [`RewardHost`]), deterministic for a seed:
//!
//! - [`cem`]: the fast preview, the cross-entropy method over a linear or small MLP policy —
//!   a first lap in a few thousand simulated steps, what the app re-runs on every change;
//! - [`ppo`]: DeepRacer-like clipped PPO with the console's hyperparameters, for discrete and
//!   continuous action spaces.
//!
//! Both report an [`Iteration`] per update for the learning curve and work in small pieces
//! ([`Learner::advance`]), so the browser can train a little every frame; the pieces give the
//! same result as whole iterations. The reward never steers a rollout, so each batch of
//! episodes is driven first and its calls go to the host together (a candidate's run, an
//! iteration's episodes, a report); a host that answers later leaves the trainer waiting
//! ([`Learner::is_waiting`]). A reward call that fails stops the work with the
//! [`RewardFailure`] (DeepRacer fails the job).

pub mod cem;
pub mod experiment;
pub mod nn;
pub mod ppo;

use serde::Serialize;

pub use cem::{TrainSettings, Trainer};

use crate::deepracer::params::Params;
use crate::policy::Policy;
use crate::reward::Breakdown;
use crate::reward::RewardFailure;
use crate::reward::host::{Calls, Recorder, RewardHost, RunId, Scored, Ticket};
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
    /// The same episodes that ended in a crash (into a box or a bot car).
    pub crashes: usize,
    pub lap_time_secs: Option<f64>,
    /// Simulated steps so far.
    pub steps: u64,
    /// The iteration's exploring episodes, the ones it learnt from (PPO's; DeepRacer's logs
    /// show these).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub explored: Option<Explored>,
}

/// What an iteration's exploring episodes did: the stochastic policy's, from the round-robin
/// starts, as a DeepRacer training log records them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Explored {
    pub episodes: usize,
    /// Share of them that lapped (%).
    pub completion_pct: f64,
    /// Their mean progress at the end (%).
    pub mean_progress_pct: f64,
}

impl Explored {
    /// Of (progress %, lapped) per episode; `None` with no episode.
    pub fn of(episodes: &[(f64, bool)]) -> Option<Self> {
        let n = episodes.len();
        (n > 0).then(|| Self {
            episodes: n,
            completion_pct: 100.0 * episodes.iter().filter(|(_, lap)| *lap).count() as f64
                / n as f64,
            mean_progress_pct: episodes.iter().map(|(p, _)| p).sum::<f64>() / n as f64,
        })
    }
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

/// Episodes of a policy for one run of the reward: driven with the run itself when the host
/// lends it ([`RewardHost::inline`]: a design), else with a [`Recorder`] in its place, the
/// params of the calls kept for the host to score in one batch.
pub(crate) struct Rollouts {
    /// `total_reward` is 0 until scored when recorded.
    summaries: Vec<EpisodeSummary>,
    /// The reward calls of each episode.
    calls: Vec<usize>,
    params: Vec<crate::deepracer::params::Params>,
    /// Driven with the run itself: the totals are in (and a failure ended the rollouts).
    inline: Option<Option<RewardFailure>>,
}

impl Rollouts {
    /// The episodes of `policy` from `starts` evenly spread over the lap (0, 1/k, …), capped
    /// at `max_steps`, as the calls of `run`. They are driven apart (natively on every core),
    /// each with a recorder, and paid in order from the run when the host lends it (natively
    /// on this thread as the pool finishes them).
    fn from_starts(
        sim: &Simulator<'_>,
        policy: &Policy,
        starts: usize,
        max_steps: u32,
        host: &mut dyn RewardHost,
        run: RunId,
    ) -> Self {
        let mut sim = sim.clone();
        sim.max_steps = max_steps;
        let k = starts.max(1);
        // Each start's episode once driven: its summary and its calls.
        type Driven = Option<(EpisodeSummary, Vec<Params>)>;
        let mut episodes: Vec<(usize, Driven)> = (0..k).map(|i| (i, None)).collect();
        let sim = &sim;
        let mut rollouts = Self {
            summaries: Vec::with_capacity(k),
            calls: Vec::with_capacity(k),
            params: Vec::new(),
            inline: None,
        };
        let mut reward = host.inline(run);
        let mut failure = None;
        let drive = |(i, driven): &mut (usize, Driven)| {
            let mut driver = crate::policy::PolicyDriver::new(policy, sim.track);
            let mut recorder = Recorder::default();
            let summary = sim
                .rollout(&mut driver, &mut recorder, *i as f64 / k as f64, *i as u64)
                .expect("a recorder never fails");
            *driven = Some((summary, recorder.params));
        };
        // In order on this thread while the pool drives the rest: the run's calls, each
        // episode's total summed as its steps summed it (PREPARE's nothing, then each call).
        let pay = |(_, driven): &mut (usize, Driven)| {
            let (mut summary, params) = driven.take().expect("every episode is driven");
            rollouts.calls.push(params.len());
            match &mut reward {
                Some(reward) if failure.is_none() => {
                    let mut total = 0.0;
                    for params in &params {
                        match reward.call(params) {
                            Ok(b) => total += b.total,
                            Err(failed) => {
                                failure = Some(failed.at_call(params));
                                break;
                            }
                        }
                    }
                    if failure.is_none() {
                        summary.total_reward = total;
                    }
                }
                Some(_) => {}
                None => rollouts.params.extend(params),
            }
            rollouts.summaries.push(summary);
        };
        crate::util::par::for_each_mut_then(&mut episodes, drive, pay);
        if reward.is_some() {
            rollouts.inline = Some(failure);
        }
        rollouts
    }

    /// Simulated steps of all the episodes.
    fn steps(&self) -> u64 {
        self.summaries.iter().map(|s| s.steps as u64).sum()
    }

    /// The run's calls for the host (the params move out); none when driven inline.
    fn calls(&mut self, run: RunId) -> Option<Calls> {
        self.inline.is_none().then(|| Calls {
            run,
            params: std::mem::take(&mut self.params),
        })
    }

    /// The summaries with their totals: as driven inline, or from `rewards`, the run's
    /// rewards in call order (summed as [`EpisodeSummary`] sums them).
    fn scored(mut self, rewards: &[Breakdown]) -> Result<Vec<EpisodeSummary>, RewardFailure> {
        if let Some(inline) = self.inline {
            return match inline {
                Some(failure) => Err(failure),
                None => Ok(self.summaries),
            };
        }
        let mut offset = 0;
        for (summary, calls) in self.summaries.iter_mut().zip(&self.calls) {
            let end = (offset + calls).min(rewards.len());
            summary.total_reward = rewards[offset..end]
                .iter()
                .fold(0.0, |total, b| total + b.total);
            offset = end;
        }
        Ok(self.summaries)
    }
}

/// The rollouts of several runs with the host: the ticket of their recorded calls (none when
/// every one was driven inline) and the runs to close once answered.
struct Pending {
    ticket: Option<Ticket>,
    runs: Vec<RunId>,
}

impl Pending {
    /// Hand the recorded calls of `rollouts` (one run each) to the host.
    fn submit(host: &mut dyn RewardHost, rollouts: &mut [(RunId, Rollouts)], close: bool) -> Self {
        let batch: Vec<Calls> = rollouts
            .iter_mut()
            .filter_map(|(run, r)| r.calls(*run))
            .collect();
        Self {
            ticket: (!batch.is_empty()).then(|| host.submit(batch)),
            runs: if close {
                rollouts.iter().map(|(run, _)| *run).collect()
            } else {
                Vec::new()
            },
        }
    }

    /// The answer when it has come (the runs closed), else `None`.
    fn poll(&self, host: &mut dyn RewardHost) -> Option<Scored> {
        let scored = match self.ticket {
            Some(ticket) => host.poll(ticket)?,
            None => Scored::default(),
        };
        for run in &self.runs {
            host.close_run(*run);
        }
        Some(scored)
    }

    /// Each run's summaries, scored by the host's answer (given to the recorded rollouts in
    /// order) or as driven inline; the first failure, if any.
    fn distribute(
        scored: Scored,
        rollouts: Vec<Rollouts>,
    ) -> Result<Vec<Vec<EpisodeSummary>>, RewardFailure> {
        let mut answers = scored.into_result()?.into_iter();
        rollouts
            .into_iter()
            .map(|r| {
                let rewards = if r.inline.is_none() {
                    answers.next().unwrap_or_default()
                } else {
                    Vec::new()
                };
                r.scored(&rewards)
            })
            .collect()
    }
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
        crashes: summaries
            .iter()
            .filter(|s| s.status == Status::Crashed)
            .count(),
        lap_time_secs: (!laps.is_empty()).then(|| laps.iter().sum::<f64>() / laps.len() as f64),
        steps,
        explored: None,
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

    /// True when the last [`Self::advance`] stopped to wait for the host's rewards (a host in
    /// the browser answers a few frames later): advancing again before then does nothing.
    pub fn is_waiting(&self) -> bool {
        match self {
            Self::Cem(t) => t.is_waiting(),
            Self::Ppo(t) => t.is_waiting(),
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

    /// A learner paid by the runs of `host` (a design: [`crate::reward::host::SyncHost`]).
    pub fn build(&self, sim: &Simulator<'_>, host: impl Into<Box<dyn RewardHost>>) -> Learner {
        let host = host.into();
        match self {
            Self::Cem(s) => Learner::Cem(Box::new(Trainer::new(sim, host, s.clone()))),
            Self::Ppo(s) => Learner::Ppo(Box::new(ppo::PpoTrainer::new(sim, host, s.clone()))),
        }
    }
}
