//! DeepRacer-like training: clipped PPO (Schulman et al. 2017) with the console's
//! hyperparameters, for discrete and continuous action spaces. Deterministic for a seed.
//!
//! Each iteration drives `num_episodes_between_training` episodes with the stochastic policy,
//! the start advancing by 0.05 of the lap from one episode to the next (DeepRacer's round
//! robin, carried on across iterations), one run of the reward for all of them (one worker). Then
//! `num_epochs` passes over the collected steps in shuffled minibatches of `batch_size`, each
//! an Adam step (`lr`) on the clipped surrogate (ε = 0.2) minus `beta_entropy` × entropy, and
//! on the value network's loss (`loss_type`: Huber or mean squared error) against
//! λ-returns (GAE, λ = 0.95, `discount_factor`). Then the deterministic policy drives from four
//! starts for the learning curve.
//!
//! The networks are small MLPs over the [observation vector](crate::policy::observation)
//! (one tanh hidden layer of 32 by default; the console's are CNNs over camera images): the
//! policy head outputs the Gaussian mean of (steering, speed) before tanh squashes it onto the
//! continuous ranges, with a learnt state-independent log σ — or one logit per action of a
//! discrete list. The saved policy is the mean (or the most likely action), exactly what
//! [`Policy::act`] computes from the same weights.
//!
//! Choices beyond the console's names, as in common PPO implementations (OpenAI Baselines'
//! PPO2): advantages normalised per batch, rewards divided by a running standard deviation of
//! the discounted return before the value and advantage computation (the learning curve reports
//! the raw returns), gradients clipped to norm 0.5, separate policy and value networks.
//!
//! ```
//! use reward_studio::{reward::presets, sim::Simulator, track::catalog};
//! use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let mut sim = Simulator::new(&track);
//! sim.max_steps = 40;
//! let mut settings = PpoSettings::default();
//! settings.hyperparameters.num_episodes_between_training = 2;
//! settings.hyperparameters.num_epochs = 1;
//! let mut trainer = PpoTrainer::new(&sim, presets::preset("centerline").unwrap(), settings);
//! let first = trainer.iterate(&sim).unwrap();
//! assert!(first.steps > 0 && first.mean_return.is_finite());
//! ```

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::{Explored, Iteration, Pending, Rollouts, episode_cap, report, whole_iteration};
use crate::deepracer::action_space::{Action, ActionSpace};
use crate::policy::observation::{ObservationSpec, Observer};
use crate::policy::{Policy, Precision, continuous_action};
use crate::reward::RewardFailure;
use crate::reward::host::{Calls, Recorder, RewardHost, RunId};
use crate::sim::{Driver, DriverView};
use crate::sim::{Simulator, Status};
use crate::train::nn::{Activation, Adam, Frozen, Mlp, Tape, clip_norm};
use crate::util::math;
use crate::util::par;
use crate::util::rng::SplitMix64;

/// The learning curve's starts (0, ¼, ½, ¾ of the lap).
pub const REPORT_STARTS: usize = 4;
/// PPO's clipping of the probability ratio (Coach's and the paper's default).
pub const CLIP_EPSILON: f64 = 0.2;
/// GAE's λ (Coach's ClippedPPO default).
pub const GAE_LAMBDA: f64 = 0.95;
/// The Euclidean norm gradients are clipped to.
pub const MAX_GRAD_NORM: f64 = 0.5;
/// DeepRacer's round robin: the start advances this much of the lap per episode.
pub const START_ADVANCE: f64 = 0.05;
/// log σ of the continuous head stays within these (σ from 0.05 to 1.5, before tanh).
const LOG_STD_RANGE: (f64, f64) = (-3.0, 0.405);

/// The value loss (`loss_type` in `hyperparameters.json`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LossType {
    #[default]
    #[serde(rename = "huber")]
    Huber,
    #[serde(
        rename = "mean squared error",
        alias = "mean_squared_error",
        alias = "mse"
    )]
    MeanSquaredError,
}

/// The console's hyperparameters, under the names of DeepRacer's `hyperparameters.json`, with
/// the console's defaults. (`exploration_type`, `e_greedy_value`, `epsilon_steps`,
/// `stack_size` and the `term_cond_*` keys of that file are read and ignored: they do not
/// apply here.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Hyperparameters {
    /// Gradient descent batch size (steps per minibatch).
    pub batch_size: usize,
    /// Number of epochs: passes over the collected steps per iteration.
    pub num_epochs: usize,
    /// Learning rate (Adam).
    pub lr: f64,
    /// Entropy: the weight of the entropy bonus.
    pub beta_entropy: f64,
    /// Discount factor γ.
    pub discount_factor: f64,
    pub loss_type: LossType,
    /// Number of experience episodes between each policy-updating iteration.
    pub num_episodes_between_training: usize,
}

impl Default for Hyperparameters {
    fn default() -> Self {
        Self {
            batch_size: 64,
            num_epochs: 10,
            lr: 0.0003,
            beta_entropy: 0.01,
            discount_factor: 0.999,
            loss_type: LossType::Huber,
            num_episodes_between_training: 20,
        }
    }
}

impl Hyperparameters {
    /// `hyperparameters.json` as DeepRacer (and DRfC) writes it; `file` names it in errors.
    pub fn from_json(file: &str, text: &str) -> Result<Self, HyperparameterError> {
        let err = |problem| HyperparameterError {
            file: file.to_owned(),
            problem,
        };
        let h: Self = serde_json::from_str(text)
            .map_err(|e| err(HyperparameterProblem::Json(e.to_string())))?;
        h.validate().map_err(err)?;
        Ok(h)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("hyperparameters serialise")
    }

    /// The console's ranges; the first value outside them, by name.
    pub fn validate(&self) -> Result<(), HyperparameterProblem> {
        let check = |ok: bool, name: &'static str, value: f64, range: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(HyperparameterProblem::OutOfRange { name, value, range })
            }
        };
        check(
            (8..=512).contains(&self.batch_size),
            "batch_size",
            self.batch_size as f64,
            "8–512",
        )?;
        check(
            (1..=10).contains(&self.num_epochs),
            "num_epochs",
            self.num_epochs as f64,
            "1–10",
        )?;
        check(self.lr > 0.0 && self.lr <= 0.01, "lr", self.lr, "(0, 0.01]")?;
        check(
            (0.0..=1.0).contains(&self.beta_entropy),
            "beta_entropy",
            self.beta_entropy,
            "0–1",
        )?;
        check(
            self.discount_factor > 0.0 && self.discount_factor <= 1.0,
            "discount_factor",
            self.discount_factor,
            "(0, 1]",
        )?;
        check(
            (1..=100).contains(&self.num_episodes_between_training),
            "num_episodes_between_training",
            self.num_episodes_between_training as f64,
            "1–100",
        )
    }
}

/// Why hyperparameters are not ones the console takes.
#[derive(Clone, Debug, PartialEq)]
pub enum HyperparameterProblem {
    /// Not JSON, or not the shape of `hyperparameters.json`.
    Json(String),
    /// The first value outside the console's range.
    OutOfRange {
        name: &'static str,
        value: f64,
        range: &'static str,
    },
}

impl fmt::Display for HyperparameterProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Json(e) => f.write_str(e),
            Self::OutOfRange { name, value, range } => {
                write!(f, "{name} {value} is outside {range}")
            }
        }
    }
}

/// A `hyperparameters.json` that does not read, and which file.
#[derive(Clone, Debug, PartialEq)]
pub struct HyperparameterError {
    pub file: String,
    pub problem: HyperparameterProblem,
}

impl fmt::Display for HyperparameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.problem)
    }
}

impl std::error::Error for HyperparameterError {}

#[derive(Clone, Debug, PartialEq)]
pub struct PpoSettings {
    pub hyperparameters: Hyperparameters,
    /// Hidden layer sizes of both networks.
    pub hidden: Vec<usize>,
    /// The hidden layers' activation: tanh, or ReLU as DeepRacer's own networks.
    pub activation: Activation,
    /// σ of the continuous head at the start (before tanh).
    pub initial_std: f64,
    /// The step cap of a training episode; `None`: [`super::auto_max_steps`].
    pub max_steps: Option<u32>,
    pub seed: u64,
}

impl Default for PpoSettings {
    fn default() -> Self {
        Self {
            hyperparameters: Hyperparameters::default(),
            hidden: vec![32],
            activation: Activation::Tanh,
            initial_std: 0.5,
            max_steps: None,
            seed: 0,
        }
    }
}

/// One step the learner drove: what it did and what that was worth (what it saw is row `i` of
/// the observations beside it).
#[derive(Clone, Copy, Debug, Default)]
struct Sample {
    /// The pre-tanh Gaussian sample (steering, speed), or the action's index.
    action: [f64; 2],
    log_prob: f64,
    value: f64,
    reward: f64,
}

/// Where the iteration under way is.
enum Phase {
    Collect,
    /// The collected episodes' calls are with the host.
    Scoring(Pending),
    /// Minibatches ([`Learning::minibatches`]).
    Update,
    Report,
    /// The report episodes are with the host.
    Reporting {
        pending: Pending,
        rollouts: Rollouts,
    },
}

/// An episode collected with the stochastic policy: learnt from once its rewards come (at
/// once when the worker's run is called inline, else from the host).
struct Collected {
    samples: Vec<Sample>,
    /// What it saw at each sample, a row of the observation's length each.
    observations: Vec<f32>,
    /// The progress its last step reported (%).
    progress_pct: f64,
    /// Its reward calls (steps 2…).
    calls: usize,
    status: Status,
    /// The vector its calls were recorded in, emptied once they are paid or handed on.
    spare_calls: Vec<crate::deepracer::params::Params>,
    /// The buffers its values were computed in ([`ValuePass`]).
    value_pass: ValuePass,
}

/// An episode of the iteration: its number, start and sampler seed (drawn in order), and once
/// driven, its samples and reward calls.
struct Episode {
    number: u64,
    start: f64,
    seed: u64,
    /// Before it is driven, the buffers to drive into; then its samples and calls.
    buffers: Spare,
    driven: Option<(Collected, Vec<crate::deepracer::params::Params>)>,
}

/// An episode's buffers, emptied: handed back once its calls are paid and its samples learnt
/// from, so that the next iteration's episodes fill memory already grown and touched rather
/// than growing (and page-faulting) new vectors step by step.
#[derive(Default)]
struct Spare {
    samples: Vec<Sample>,
    observations: Vec<f32>,
    calls: Vec<crate::deepracer::params::Params>,
    value_pass: ValuePass,
}

/// The value network over an episode's observations once it is driven, in one batched pass
/// (`Mlp::forward_batch`) rather than one sample at a time as it drives: the same sums in the
/// same order as [`Frozen::forward`], so the same values to the bit, in a fraction of the
/// time. Its buffers are kept with the episode's ([`Spare`]).
#[derive(Default)]
struct ValuePass {
    /// The observations unit-major (`width × n`).
    inputs: Vec<f32>,
    tape: Tape,
}

impl ValuePass {
    /// Each sample's value from its row of `observations` (`width` each, one per sample).
    fn run(&mut self, net: &Mlp, width: usize, observations: &[f32], samples: &mut [Sample]) {
        let n = samples.len();
        if n == 0 {
            return;
        }
        unit_major(observations, width, 0..n, &mut self.inputs);
        let values = net.forward_batch(&self.inputs, n, &mut self.tape);
        for (sample, value) in samples.iter_mut().zip(values) {
            sample.value = f64::from(*value);
        }
    }
}

pub struct PpoTrainer {
    host: Box<dyn RewardHost>,
    settings: PpoSettings,
    max_steps: u32,
    spec: ObservationSpec,
    head: ActionSpace,
    learning: Learning,
    /// The training worker's run of the reward, opened by the first episode and kept.
    worker: Option<RunId>,
    /// This iteration's episodes so far, learnt from or waiting for their rewards.
    gathered: usize,
    /// This iteration's episodes waiting for their rewards from the host, and their calls.
    collected: Vec<Collected>,
    collected_calls: Vec<crate::deepracer::params::Params>,
    waiting: bool,
    episodes: u64,
    iteration: usize,
    phase: Phase,
    ledger: Ledger,
}

/// What learning from an episode updates beside [`Learning`]'s samples: the steps so far, the
/// iteration's returns and explored episodes, the running spread of returns that scales the
/// rewards, and the buffers of episodes done with.
#[derive(Default)]
struct Ledger {
    steps: u64,
    /// Raw returns of this iteration's episodes.
    returns: Vec<f64>,
    /// This iteration's explored episodes: (progress %, a lap).
    explored: Vec<(f64, bool)>,
    return_scale: RunningStd,
    /// The buffers of episodes done with, for the next ones ([`Spare`]).
    spare: Vec<Spare>,
}

impl Ledger {
    /// An episode's samples paid by its rewards: the return, and GAE.
    fn learn_from(
        &mut self,
        learning: &mut Learning,
        gamma: f64,
        episode: Collected,
        rewards: &[f64],
    ) {
        let Collected {
            mut samples,
            mut observations,
            status,
            progress_pct,
            spare_calls,
            value_pass,
            ..
        } = episode;
        self.explored
            .push((progress_pct, status == Status::LapComplete));
        // Steps 2… are recorded and paid, one for one.
        samples.truncate(rewards.len());
        learning
            .observations
            .extend_from_slice(&observations[..samples.len() * learning.width]);
        let mut total = 0.0;
        for (sample, reward) in samples.iter_mut().zip(rewards) {
            let r = if reward.is_finite() { *reward } else { 0.0 };
            sample.reward = r;
            total += r;
        }
        self.steps += rewards.len() as u64 + 1;
        self.returns.push(total);
        // GAE over the episode, with rewards scaled by the running return spread.
        let mut discounted = 0.0;
        for s in &samples {
            discounted = gamma * discounted + s.reward;
            self.return_scale.add(discounted);
        }
        let scale = self.return_scale.std().max(1e-6);
        let truncated = status == Status::StepLimit;
        let next_value = match samples.last() {
            Some(last) if truncated => last.value,
            _ => 0.0,
        };
        let from = learning.advantages.len();
        advantages(
            samples.iter().map(|s| (s.reward / scale, s.value)),
            next_value,
            gamma,
            GAE_LAMBDA,
            &mut learning.advantages,
        );
        for (s, a) in samples.iter().zip(&learning.advantages[from..]) {
            learning.targets.push(a + s.value);
        }
        learning.samples.append(&mut samples);
        observations.clear();
        self.spare.push(Spare {
            samples,
            observations,
            calls: spare_calls,
            value_pass,
        });
    }
}

impl PpoTrainer {
    pub fn new(
        sim: &Simulator<'_>,
        host: impl Into<Box<dyn RewardHost>>,
        settings: PpoSettings,
    ) -> Self {
        let max_steps = episode_cap(sim, settings.max_steps);
        let spec = ObservationSpec::seeing_objects(
            sim.scenario().race_type() != crate::deepracer::objects::RaceType::TimeTrial,
        );
        let head = sim.action_space.clone();
        let outputs = match &head {
            ActionSpace::Continuous { .. } => 2,
            ActionSpace::Discrete { actions } => actions.len().max(1),
        };
        let mut sizes = vec![spec.len()];
        sizes.extend(settings.hidden.iter().map(|h| (*h).max(1)));
        let mut rng = SplitMix64::new(settings.seed);
        let mut policy_sizes = sizes.clone();
        policy_sizes.push(outputs);
        let mut value_sizes = sizes;
        value_sizes.push(1);
        let policy_net = Mlp::with_activation(&policy_sizes, &mut rng, 0.01, settings.activation);
        let value_net = Mlp::with_activation(&value_sizes, &mut rng, 1.0, settings.activation);
        let lr = settings.hyperparameters.lr;
        let log_std = math::ln(settings.initial_std.clamp(0.05, 1.5));
        Self {
            learning: Learning {
                policy_adam: Adam::new(policy_net.params.len() + 2, lr),
                value_adam: Adam::new(value_net.params.len(), lr),
                policy_net,
                value_net,
                log_std: [log_std; 2],
                head: head.clone(),
                hyperparameters: settings.hyperparameters.clone(),
                width: spec.len(),
                rng,
                samples: Vec::new(),
                observations: Vec::new(),
                advantages: Vec::new(),
                targets: Vec::new(),
                policy_work: SideWork::default(),
                value_work: SideWork::default(),
                epoch: 0,
                orders: Vec::new(),
                cursor: 0,
                planned: Vec::new(),
            },
            worker: None,
            gathered: 0,
            collected: Vec::new(),
            collected_calls: Vec::new(),
            waiting: false,
            host: host.into(),
            max_steps,
            spec,
            head,
            episodes: 0,
            iteration: 0,
            phase: Phase::Collect,
            ledger: Ledger::default(),
            settings,
        }
    }

    pub fn settings(&self) -> &PpoSettings {
        &self.settings
    }

    /// Iterations finished so far.
    pub fn iterations(&self) -> usize {
        self.iteration
    }

    /// The deterministic policy: the Gaussian's mean, or the most likely action.
    pub fn policy(&self) -> Policy {
        let mut policy = Policy::zeros(self.spec.clone(), &self.settings.hidden, self.head.clone());
        policy.activation = self.settings.activation;
        policy.precision = Precision::F32;
        policy.set_parameters(&self.learning.policy_net.params);
        policy
    }

    /// One whole iteration.
    pub fn iterate(&mut self, sim: &Simulator<'_>) -> Result<Iteration, RewardFailure> {
        whole_iteration(|budget| self.advance(sim, budget))
    }

    /// True when the last [`Self::advance`] stopped to wait for the host.
    pub fn is_waiting(&self) -> bool {
        self.waiting
    }

    /// Up to `budget` units of work: a round of episodes while collecting (one episode on one
    /// thread and in the browser; a budget of several takes as many rounds at once), handing
    /// the episodes to the host and taking its answer, a minibatch while updating, the four
    /// report episodes at the end. The iteration's report once it is done.
    pub fn advance(
        &mut self,
        sim: &Simulator<'_>,
        budget: usize,
    ) -> Result<Option<Iteration>, RewardFailure> {
        self.waiting = false;
        let observer = Observer::new(sim.track, &self.spec);
        let mut left = budget.max(1);
        while left > 0 {
            left -= 1;
            match &self.phase {
                Phase::Collect => {
                    let rounds = self.collect_episodes(sim, &observer, left + 1)?;
                    left = (left + 1).saturating_sub(rounds);
                    let wanted = self.settings.hyperparameters.num_episodes_between_training;
                    if self.gathered >= wanted.max(1) {
                        self.gathered = 0;
                        let params = std::mem::take(&mut self.collected_calls);
                        let ticket = match (self.worker, params.is_empty()) {
                            (Some(run), false) => {
                                Some(self.host.submit(vec![Calls { run, params }]))
                            }
                            _ => None,
                        };
                        // The worker's run lives on: nothing to close.
                        self.phase = Phase::Scoring(Pending {
                            ticket,
                            runs: Vec::new(),
                        });
                    }
                }
                Phase::Scoring(pending) => {
                    let Some(scored) = pending.poll(self.host.as_mut()) else {
                        self.waiting = true;
                        return Ok(None);
                    };
                    let rewards = scored.into_result().inspect_err(|_| {
                        self.collected.clear();
                        self.phase = Phase::Collect;
                    })?;
                    let recorded: Vec<f64> = rewards
                        .first()
                        .map_or(&[][..], Vec::as_slice)
                        .iter()
                        .map(|b| b.total)
                        .collect();
                    let mut offset = 0;
                    let gamma = self.settings.hyperparameters.discount_factor;
                    for episode in std::mem::take(&mut self.collected) {
                        let end = (offset + episode.calls).min(recorded.len());
                        let rewards = &recorded[offset..end];
                        offset = end;
                        self.ledger
                            .learn_from(&mut self.learning, gamma, episode, rewards);
                    }
                    self.learning.prepare();
                    self.phase = Phase::Update;
                }
                Phase::Update => {
                    // The rest of the budget in the pool natively: the two networks' updates
                    // on two of its threads, with no wait for the calling thread between
                    // minibatches.
                    let learning = &mut self.learning;
                    let (used, done) = par::in_pool(|| learning.minibatches(left + 1));
                    left = (left + 1).saturating_sub(used);
                    if done {
                        self.phase = Phase::Report;
                    }
                }
                Phase::Report => {
                    let run = self.host.open_run();
                    let rollouts = Rollouts::from_starts(
                        sim,
                        &self.policy(),
                        REPORT_STARTS,
                        self.max_steps,
                        self.host.as_mut(),
                        run,
                    );
                    let mut report = vec![(run, rollouts)];
                    let pending = Pending::submit(self.host.as_mut(), &mut report, true);
                    let (_, rollouts) = report.pop().expect("one run");
                    self.phase = Phase::Reporting { pending, rollouts };
                }
                Phase::Reporting { pending, .. } => {
                    let Some(scored) = pending.poll(self.host.as_mut()) else {
                        self.waiting = true;
                        return Ok(None);
                    };
                    let Phase::Reporting { rollouts, .. } =
                        std::mem::replace(&mut self.phase, Phase::Report)
                    else {
                        unreachable!("matched above")
                    };
                    let summaries = Pending::distribute(scored, vec![rollouts])?
                        .pop()
                        .unwrap_or_default();
                    return Ok(Some(self.finish_iteration(&summaries)));
                }
            }
        }
        Ok(None)
    }

    /// Episodes with the stochastic policy, `budget` rounds of them at once (a round is
    /// [`EPISODES_PER_THREAD`] a thread natively, one episode on one thread and in the
    /// browser), up to the iteration's count: how many rounds that was. A whole iteration
    /// (`PpoTrainer::iterate`) drives all its episodes in one go, so the threads wait for each
    /// other once. Each is driven on its own with a recorder, then paid from the worker's run
    /// and learnt from (its return, GAE), in order, when the host lends the run (natively by
    /// this thread as the pool's threads finish them: [`par::for_each_mut_then`]), else its
    /// calls wait for the host and it for [`Phase::Scoring`]. Each
    /// episode's start and sampler seed are drawn in order, so neither the thread count nor
    /// the budget changes anything.
    fn collect_episodes(
        &mut self,
        sim: &Simulator<'_>,
        observer: &Observer<'_>,
        budget: usize,
    ) -> Result<usize, RewardFailure> {
        let run = *self.worker.get_or_insert_with(|| self.host.open_run());
        let wanted = self
            .settings
            .hyperparameters
            .num_episodes_between_training
            .max(1);
        // Natively several episodes a thread, so that the threads share out episodes of uneven
        // length (a crash after 30 steps, a lap after 300) rather than wait on the longer of
        // each pair; in the browser one, to keep within a frame's budget.
        let per_round = match par::threads() {
            1 => 1,
            threads => threads * EPISODES_PER_THREAD,
        };
        let remaining = wanted.saturating_sub(self.gathered).max(1);
        let count = per_round.saturating_mul(budget).clamp(1, remaining);
        let mut episodes: Vec<Episode> = (0..count)
            .map(|_| {
                let number = self.episodes;
                self.episodes += 1;
                Episode {
                    number,
                    start: (number as f64 * START_ADVANCE).fract(),
                    seed: self.learning.rng.next_u64(),
                    buffers: self.ledger.spare.pop().unwrap_or_default(),
                    driven: None,
                }
            })
            .collect();
        let mut sim = sim.clone();
        sim.max_steps = self.max_steps;
        let policy_net = &Frozen::new(&self.learning.policy_net);
        // A copy: the calling thread learns from paid episodes while the pool drives.
        let value_net = &self.learning.value_net.clone();
        let sim = &sim;
        let (log_std, head, width) = (self.learning.log_std, &self.head, self.spec.len());
        let sigma = [math::exp(log_std[0]), math::exp(log_std[1])];
        let gamma = self.settings.hyperparameters.discount_factor;
        let (host, collected, collected_calls) = (
            &mut self.host,
            &mut self.collected,
            &mut self.collected_calls,
        );
        let (learning, ledger, gathered) =
            (&mut self.learning, &mut self.ledger, &mut self.gathered);
        let mut failure = None;
        let drive = |episode: &mut Episode| {
            let Spare {
                samples,
                mut observations,
                calls,
                mut value_pass,
            } = std::mem::take(&mut episode.buffers);
            observations.reserve(width * sim.max_steps as usize);
            let mut driver = SamplingDriver {
                policy_net,
                log_std,
                sigma,
                head,
                observer,
                hint: None,
                rng: SplitMix64::new(episode.seed),
                scratch: Default::default(),
                samples,
                observations,
                probs: Vec::new(),
                outputs: Vec::new(),
            };
            let mut recorder = Recorder { params: calls };
            let mut progress_pct = 0.0;
            let status = sim
                .drive(
                    &mut driver,
                    &mut recorder,
                    episode.start,
                    episode.number,
                    &mut |step| progress_pct = step.params.progress.value(),
                )
                .expect("a recorder never fails");
            let (mut samples, observations) = (driver.samples, driver.observations);
            value_pass.run(value_net, width, &observations, &mut samples);
            episode.driven = Some((
                Collected {
                    samples,
                    observations,
                    progress_pct,
                    calls: recorder.params.len(),
                    status,
                    spare_calls: Vec::new(),
                    value_pass,
                },
                recorder.params,
            ));
        };
        // Paid and learnt from in order, on this thread while the pool drives the rest.
        let pay = |episode: &mut Episode| {
            if failure.is_some() {
                return;
            }
            let (mut driven, mut calls) = episode.driven.take().expect("every episode is driven");
            if let Some(reward) = host.inline(run) {
                let rewards = calls
                    .iter()
                    .map(|params| {
                        reward
                            .call(params)
                            .map(|b| b.total)
                            .map_err(|failed| failed.at_call(params))
                    })
                    .collect::<Result<Vec<f64>, _>>();
                let rewards = match rewards {
                    Ok(rewards) => rewards,
                    Err(failed) => {
                        failure = Some(failed);
                        return;
                    }
                };
                calls.clear();
                driven.spare_calls = calls;
                ledger.learn_from(learning, gamma, driven, &rewards);
            } else {
                collected_calls.append(&mut calls);
                driven.spare_calls = calls;
                collected.push(driven);
            }
            *gathered += 1;
        };
        par::for_each_mut_then(&mut episodes, drive, pay);
        if let Some(failed) = failure {
            return Err(failed);
        }
        Ok(count.div_ceil(per_round))
    }

    fn finish_iteration(&mut self, summaries: &[crate::sim::EpisodeSummary]) -> Iteration {
        let ledger = &mut self.ledger;
        ledger.steps += summaries.iter().map(|s| s.steps as u64).sum::<u64>();
        let n = ledger.returns.len().max(1) as f64;
        let mean_return = ledger.returns.iter().sum::<f64>() / n;
        let best_return = ledger
            .returns
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        ledger.returns.clear();
        let explored = Explored::of(&ledger.explored);
        ledger.explored.clear();
        self.learning.clear();
        self.phase = Phase::Collect;
        let index = self.iteration;
        self.iteration += 1;
        Iteration {
            explored,
            ..report(
                index,
                mean_return,
                best_return,
                summaries,
                self.ledger.steps,
            )
        }
    }
}

/// The update's side of the trainer: the networks, their optimisers, the iteration's samples
/// and where the update is. It owns nothing of the reward's host, so natively it runs in the
/// thread pool ([`par::in_pool`]).
///
/// The policy's loss reads only the policy network and log σ, the value loss only the value
/// network, so the two networks' updates share nothing but the samples and the minibatches'
/// order: natively they run apart on two threads through the same minibatches
/// ([`par::join`]), each minibatch's blocks shared further where there are more threads, and
/// the numbers are the same as one after the other.
struct Learning {
    policy_net: Mlp,
    value_net: Mlp,
    /// log σ of the continuous head (steering, speed); unused for a discrete one.
    log_std: [f64; 2],
    policy_adam: Adam,
    value_adam: Adam,
    head: ActionSpace,
    hyperparameters: Hyperparameters,
    /// The observation's length.
    width: usize,
    /// The trainer's one generator: the episodes' sampler seeds and the minibatches' order.
    rng: SplitMix64,
    samples: Vec<Sample>,
    /// The samples' observations, row by row.
    observations: Vec<f32>,
    advantages: Vec<f64>,
    targets: Vec<f64>,
    /// Each network's buffers, kept from one minibatch to the next.
    policy_work: SideWork,
    value_work: SideWork,
    /// The epoch under way, every epoch's order of the samples (drawn when the update
    /// starts) and the next minibatch's start.
    epoch: usize,
    orders: Vec<Vec<usize>>,
    cursor: usize,
    /// The minibatches of one call, (epoch, start, end).
    planned: Vec<(usize, usize, usize)>,
}

impl Learning {
    /// Advantages normalised, every epoch's order drawn.
    fn prepare(&mut self) {
        let n = self.advantages.len().max(1) as f64;
        let mean = self.advantages.iter().sum::<f64>() / n;
        let std = (self
            .advantages
            .iter()
            .map(|a| (a - mean).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        for a in &mut self.advantages {
            *a = (*a - mean) / (std + 1e-8);
        }
        self.epoch = 0;
        self.cursor = 0;
        // Nothing else draws from the generator during the update, so drawing the epochs'
        // orders here gives what drawing each as its epoch starts would.
        let epochs = self.hyperparameters.num_epochs.max(1);
        self.orders.resize_with(epochs, Vec::new);
        for e in 0..epochs {
            let mut order = std::mem::take(&mut self.orders[e]);
            self.shuffle(&mut order);
            self.orders[e] = order;
        }
    }

    /// The samples' indices in a new random order.
    fn shuffle(&mut self, order: &mut Vec<usize>) {
        order.clear();
        order.extend(0..self.samples.len());
        for i in (1..order.len()).rev() {
            let j = (self.rng.next_u64() % (i as u64 + 1)) as usize;
            order.swap(i, j);
        }
    }

    fn clear(&mut self) {
        self.samples.clear();
        self.observations.clear();
        self.advantages.clear();
        self.targets.clear();
    }

    /// Up to `budget` minibatches: how many ran, and whether that was the update's last.
    fn minibatches(&mut self, budget: usize) -> (usize, bool) {
        let (used, done) = self.plan(budget.max(1));
        let Self {
            policy_net,
            value_net,
            log_std,
            policy_adam,
            value_adam,
            head,
            hyperparameters,
            width,
            samples,
            observations,
            advantages,
            targets,
            policy_work,
            value_work,
            orders,
            planned,
            ..
        } = self;
        let shared = Shared {
            head,
            hyperparameters,
            samples,
            observations,
            width: *width,
            advantages,
            targets,
        };
        let batches = || {
            planned
                .iter()
                .map(|&(e, start, end)| &orders[e][start..end])
        };
        // Whichever side ends first leaves its thread idle: from then on the other shares
        // each minibatch's blocks with it (`SideWork::alone`), which changes no bit.
        let (policy_done, value_done) = (AtomicBool::new(false), AtomicBool::new(false));
        par::join(
            || {
                for batch in batches() {
                    policy_work.alone = value_done.load(Ordering::Relaxed);
                    let policy = (&mut *policy_net, &mut *log_std, &mut *policy_adam);
                    policy_step(&shared, policy, policy_work, batch);
                }
                policy_done.store(true, Ordering::Relaxed);
            },
            || {
                for batch in batches() {
                    value_work.alone = policy_done.load(Ordering::Relaxed);
                    value_step(
                        &shared,
                        (&mut *value_net, &mut *value_adam),
                        value_work,
                        batch,
                    );
                }
                value_done.store(true, Ordering::Relaxed);
            },
        );
        policy_work.alone = false;
        value_work.alone = false;
        (used, done)
    }

    /// The next `budget` minibatches into `planned`, the epochs and the cursor moved past
    /// them: how many, and whether the update ends with them.
    fn plan(&mut self, budget: usize) -> (usize, bool) {
        let h = &self.hyperparameters;
        let (size, epochs) = (h.batch_size.max(1), h.num_epochs.max(1));
        let total = self.samples.len();
        self.planned.clear();
        for used in 1..=budget {
            let start = self.cursor;
            let end = (start + size).min(total);
            self.cursor = end;
            if start < end {
                self.planned.push((self.epoch, start, end));
            }
            if end < total {
                continue;
            }
            self.epoch += 1;
            if self.epoch >= epochs {
                return (used, true);
            }
            self.cursor = 0;
        }
        (budget, false)
    }

    /// What both losses read ([`Self::minibatches`] takes it field by field, beside the
    /// networks it changes).
    #[cfg(test)]
    fn shared(&self) -> Shared<'_> {
        Shared {
            head: &self.head,
            hyperparameters: &self.hyperparameters,
            samples: &self.samples,
            observations: &self.observations,
            width: self.width,
            advantages: &self.advantages,
            targets: &self.targets,
        }
    }
}

/// Samples per block of a minibatch: the blocks are computed apart and their gradients added
/// in order, so the thread count changes nothing.
pub const BLOCK: usize = 16;

/// What both networks' losses read: the iteration's samples.
struct Shared<'a> {
    head: &'a ActionSpace,
    hyperparameters: &'a Hyperparameters,
    samples: &'a [Sample],
    observations: &'a [f32],
    width: usize,
    advantages: &'a [f64],
    targets: &'a [f64],
}

/// One network's update buffers, kept from one minibatch to the next: its blocks and the
/// minibatch's loss and gradient.
#[derive(Clone, Debug, Default)]
struct SideWork {
    blocks: Vec<BlockWork>,
    loss: f64,
    grad: Vec<f64>,
    /// The other network's update is over, so its thread is idle: this side's blocks are
    /// shared out even on two threads.
    alone: bool,
}

/// One block's samples, its batch laid out for a network, and its share of the loss.
#[derive(Clone, Debug, Default)]
struct BlockWork {
    indices: Vec<usize>,
    /// The observations unit-major (`width × n`), in the network's single precision.
    inputs: Vec<f32>,
    tape: Tape,
    /// d loss / d the network's outputs, unit-major.
    d_out: Vec<f32>,
    /// One sample's head outputs, and a discrete head's probabilities.
    column: Vec<f64>,
    probs: Vec<f64>,
    loss: f64,
    /// The block's own gradient, when blocks run on more than two threads
    /// ([`SideWork::run`]).
    grad: Vec<f64>,
}

impl SideWork {
    /// `batch` cut into blocks of [`BLOCK`], each given to `block` with the gradient to add
    /// its share onto, then the blocks' losses added in order. Natively on more than two
    /// threads, or on two once the other side is done ([`Self::alone`]), each block has a
    /// gradient of its own, of `len` zeros, added to the minibatch's in the blocks' order;
    /// otherwise (and in the browser) the blocks add onto the minibatch's in that same order:
    /// the same sums to the bit (a copy starts from zeros), without the copies.
    fn run(
        &mut self,
        shared: &Shared<'_>,
        batch: &[usize],
        len: usize,
        block: impl Fn(&Shared<'_>, &mut BlockWork, &mut [f64]) + Sync + Send,
    ) {
        let blocks = batch.len().div_ceil(BLOCK);
        // The two networks' updates already run on two threads (`Learning::minibatches`):
        // with two, each side's blocks in order cost less than the hand-overs of sharing them,
        // until one side is done and its thread would idle.
        let apart = blocks > 1 && (par::threads() > 2 || (self.alone && par::threads() > 1));
        self.blocks.resize_with(blocks, BlockWork::default);
        for (work, indices) in self.blocks.iter_mut().zip(batch.chunks(BLOCK)) {
            work.set_samples(shared, indices);
            work.loss = 0.0;
            if apart {
                work.grad.clear();
                work.grad.resize(len, 0.0);
            }
        }
        self.grad.clear();
        self.grad.resize(len, 0.0);
        if apart {
            par::for_each_mut(&mut self.blocks, |work| {
                let mut grad = std::mem::take(&mut work.grad);
                block(shared, work, &mut grad);
                work.grad = grad;
            });
            for work in &self.blocks {
                add_to(&mut self.grad, &work.grad);
            }
        } else {
            for work in &mut self.blocks {
                block(shared, work, &mut self.grad);
            }
        }
        self.loss = self.blocks.iter().fold(0.0, |loss, work| loss + work.loss);
    }
}

impl BlockWork {
    /// `indices` and their observations unit-major.
    fn set_samples(&mut self, shared: &Shared<'_>, indices: &[usize]) {
        let (m, width) = (indices.len(), shared.width);
        self.indices.clear();
        self.indices.extend_from_slice(indices);
        if m == 0 {
            return;
        }
        unit_major(
            shared.observations,
            width,
            indices.iter().copied(),
            &mut self.inputs,
        );
    }
}

/// The observations' `rows` (of `width` each) laid out unit-major in `out` (`width × rows`), as
/// the networks' batched passes take them. Every value is written, a unit at a time: a gather
/// from the rows, its loads independent of each other.
fn unit_major(
    observations: &[f32],
    width: usize,
    rows: impl ExactSizeIterator<Item = usize> + Clone,
    out: &mut Vec<f32>,
) {
    let n = rows.len();
    out.resize(width * n, 0.0);
    for (u, unit) in out.chunks_exact_mut(n.max(1)).enumerate() {
        for (x, i) in unit.iter_mut().zip(rows.clone()) {
            *x = observations[i * width + u];
        }
    }
}

/// The policy's loss on `batch` (clipped surrogate and entropy bonus) and its gradient (the
/// network's parameters, then the two log σ) into `work`.
fn policy_losses(
    shared: &Shared<'_>,
    (net, log_std): (&Mlp, [f64; 2]),
    work: &mut SideWork,
    batch: &[usize],
) {
    let h = shared.hyperparameters;
    let policy_len = net.params.len();
    let n = batch.len().max(1) as f64;
    let sigma = [math::exp(log_std[0]), math::exp(log_std[1])];
    work.run(shared, batch, policy_len + 2, |shared, block, grad| {
        policy_block(shared, net, (log_std, sigma), n, block, grad);
    });
    if matches!(shared.head, ActionSpace::Continuous { .. }) {
        // The Gaussian's entropy, Σ (ln σ + ln(2πe)/2), grows by 1 per unit of log σ.
        let entropy: f64 = log_std
            .iter()
            .map(|l| l + 0.5 * (1.0 + math::ln(std::f64::consts::TAU)))
            .sum();
        work.loss -= h.beta_entropy * entropy;
        work.grad[policy_len] -= h.beta_entropy;
        work.grad[policy_len + 1] -= h.beta_entropy;
    }
}

/// The value network's loss on `batch` and its gradient into `work`.
fn value_losses(shared: &Shared<'_>, net: &Mlp, work: &mut SideWork, batch: &[usize]) {
    let n = batch.len().max(1) as f64;
    work.run(shared, batch, net.params.len(), |shared, block, grad| {
        value_block(shared, net, n, block, grad);
    });
}

/// One descent step of the policy (network and log σ) on `batch`.
fn policy_step(
    shared: &Shared<'_>,
    (net, log_std, adam): (&mut Mlp, &mut [f64; 2], &mut Adam),
    work: &mut SideWork,
    batch: &[usize],
) {
    policy_losses(shared, (net, *log_std), work, batch);
    clip_norm(&mut work.grad, MAX_GRAD_NORM);
    let policy_len = net.params.len();
    let mut params = std::mem::take(&mut net.params);
    params.extend_from_slice(log_std);
    adam.step(&mut params, &work.grad);
    for (d, log_std) in log_std.iter_mut().enumerate() {
        *log_std = params[policy_len + d].clamp(LOG_STD_RANGE.0, LOG_STD_RANGE.1);
    }
    params.truncate(policy_len);
    net.params = params;
}

/// One descent step of the value network on `batch`.
fn value_step(
    shared: &Shared<'_>,
    (net, adam): (&mut Mlp, &mut Adam),
    work: &mut SideWork,
    batch: &[usize],
) {
    value_losses(shared, net, work, batch);
    clip_norm(&mut work.grad, MAX_GRAD_NORM);
    adam.step(&mut net.params, &work.grad);
}

/// A block's share of the policy's loss and gradient (the continuous head's entropy bonus,
/// which does not depend on the samples, is the caller's); `n` is the minibatch's size.
fn policy_block(
    shared: &Shared<'_>,
    net: &Mlp,
    (log_std, sigma): ([f64; 2], [f64; 2]),
    n: f64,
    block: &mut BlockWork,
    grad: &mut [f64],
) {
    let head = shared.head;
    let m = block.indices.len();
    let policy_len = net.params.len();
    let outputs = net.outputs();
    // Every value is written below, for either head.
    block.d_out.resize(outputs * m, 0.0);
    let head_out = net.forward_batch(&block.inputs, m, &mut block.tape);
    let d_out = &mut block.d_out;
    match head {
        ActionSpace::Continuous { .. } => {
            let indices = &block.indices;
            let (loss, d_log_std) =
                gaussian_block(shared, (log_std, sigma), n, indices, head_out, d_out);
            block.loss += loss;
            grad[policy_len] += d_log_std[0];
            grad[policy_len + 1] += d_log_std[1];
        }
        ActionSpace::Discrete { .. } => {
            let scratch = (&mut block.column, &mut block.probs);
            block.loss += discrete_block(shared, n, &block.indices, head_out, d_out, scratch);
        }
    }
    net.backward(&mut block.tape, &block.d_out, &mut grad[..policy_len]);
}

/// The discrete head's share of a block: its surrogate loss and entropy bonus, with d loss /
/// d the logits into `d_out`, one sample at a time (`column` and `probs` are scratch).
fn discrete_block(
    shared: &Shared<'_>,
    n: f64,
    indices: &[usize],
    head_out: &[f32],
    d_out: &mut [f32],
    (column, probs): (&mut Vec<f64>, &mut Vec<f64>),
) -> f64 {
    let h = shared.hyperparameters;
    let m = indices.len();
    let outputs = head_out.len() / m.max(1);
    let mut loss = 0.0;
    for (j, &i) in indices.iter().enumerate() {
        let sample = &shared.samples[i];
        let advantage = shared.advantages[i];
        column.clear();
        column.extend((0..outputs).map(|k| f64::from(head_out[k * m + j])));
        let log_prob = discrete_log_prob(column, sample.action, probs);
        let ratio = math::exp((log_prob - sample.log_prob).clamp(-20.0, 20.0));
        loss -= clipped_surrogate(ratio, advantage) / n;
        // d loss / d log π(a|s).
        let g = surrogate_gradient(ratio, advantage, n);
        let entropy = discrete_entropy(probs);
        loss -= h.beta_entropy * entropy / n;
        let a = sample.action[0] as usize;
        for (k, p) in probs.iter().enumerate() {
            let indicator = if k == a { 1.0 } else { 0.0 };
            // −β H: d H / d logit_k = −p_k (ln p_k + H).
            let d_entropy = if *p > 0.0 {
                -p * (math::ln(*p) + entropy)
            } else {
                0.0
            };
            d_out[k * m + j] = (g * (indicator - p) - h.beta_entropy * d_entropy / n) as f32;
        }
    }
    loss
}

/// PPO's clipped surrogate for one sample: the lesser of the ratio's and the clipped ratio's
/// gain.
#[inline(always)]
fn clipped_surrogate(ratio: f64, advantage: f64) -> f64 {
    (ratio * advantage).min(ratio.clamp(1.0 - CLIP_EPSILON, 1.0 + CLIP_EPSILON) * advantage)
}

/// d loss / d log π(a|s) of the clipped surrogate for one sample: zero where the clip holds
/// the ratio.
#[inline(always)]
fn surrogate_gradient(ratio: f64, advantage: f64, n: f64) -> f64 {
    let clipped = (advantage > 0.0 && ratio > 1.0 + CLIP_EPSILON)
        || (advantage < 0.0 && ratio < 1.0 - CLIP_EPSILON);
    if clipped { 0.0 } else { -ratio * advantage / n }
}

/// The Gaussian head's share of a block of at most [`BLOCK`] samples: its surrogate loss, and
/// d loss / d log σ, with d loss / d the head's outputs into `d_out`. A stage at a time over
/// the block's samples, so the divisions run in vector lanes; each sample's operations are
/// those of one sample at a time ([`log_prob`]'s [`gaussian_term`], [`clipped_surrogate`],
/// [`surrogate_gradient`]) in the same order, and the two sums run over the samples in order,
/// so the numbers are too.
fn gaussian_block(
    shared: &Shared<'_>,
    (log_std, sigma): ([f64; 2], [f64; 2]),
    n: f64,
    indices: &[usize],
    head_out: &[f32],
    d_out: &mut [f32],
) -> (f64, [f64; 2]) {
    let m = indices.len();
    debug_assert!(m <= BLOCK);
    let mut z = [[0.0; BLOCK]; 2];
    let mut old_log_prob = [0.0; BLOCK];
    let mut advantage = [0.0; BLOCK];
    for (j, &i) in indices.iter().enumerate() {
        let sample = &shared.samples[i];
        z[0][j] = sample.action[0];
        z[1][j] = sample.action[1];
        old_log_prob[j] = sample.log_prob;
        advantage[j] = shared.advantages[i];
    }
    for d in 0..2 {
        let mean = &head_out[d * m..(d + 1) * m];
        z[d].iter_mut()
            .zip(mean)
            .for_each(|(z, mean)| *z -= f64::from(*mean));
        z[d].iter_mut().for_each(|z| *z /= sigma[d]);
    }
    // log π − log π_old, clamped: log π sums its two terms from 0, as `log_prob` does.
    let mut ratio = [0.0; BLOCK];
    for j in 0..BLOCK {
        let term = |d: usize| gaussian_term(z[d][j], log_std[d]);
        let log_prob = 0.0 + term(0) + term(1);
        ratio[j] = (log_prob - old_log_prob[j]).clamp(-20.0, 20.0);
    }
    ratio[..m].iter_mut().for_each(|r| *r = math::exp(*r));
    let mut surrogate = [0.0; BLOCK];
    let mut g = [0.0; BLOCK];
    for j in 0..BLOCK {
        let (r, a) = (ratio[j], advantage[j]);
        surrogate[j] = clipped_surrogate(r, a) / n;
        g[j] = surrogate_gradient(r, a, n);
    }
    let loss = surrogate[..m].iter().fold(0.0, |loss, s| loss - s);
    let mut d_log_std = [0.0; 2];
    for d in 0..2 {
        let mut term = [0.0; BLOCK];
        for j in 0..BLOCK {
            term[j] = g[j] * (z[d][j] * z[d][j] - 1.0);
        }
        d_log_std[d] = term[..m].iter().fold(0.0, |sum, t| sum + t);
        let out = &mut d_out[d * m..(d + 1) * m];
        for (j, out) in out.iter_mut().enumerate() {
            *out = (g[j] * z[d][j] / sigma[d]) as f32;
        }
    }
    (loss, d_log_std)
}

/// A block's share of the value network's loss and gradient; `n` is the minibatch's size.
fn value_block(shared: &Shared<'_>, net: &Mlp, n: f64, block: &mut BlockWork, grad: &mut [f64]) {
    let h = shared.hyperparameters;
    let m = block.indices.len();
    let values = net.forward_batch(&block.inputs, m, &mut block.tape);
    block.d_out.clear();
    for (j, &i) in block.indices.iter().enumerate() {
        let error = f64::from(values[j]) - shared.targets[i];
        let (loss, d_value) = match h.loss_type {
            LossType::Huber if error.abs() > 1.0 => (error.abs() - 0.5, error.signum()),
            LossType::Huber | LossType::MeanSquaredError => (0.5 * error * error, error),
        };
        block.loss += loss / n;
        block.d_out.push((d_value / n) as f32);
    }
    net.backward(&mut block.tape, &block.d_out, grad);
}

/// `into += from`, element by element.
fn add_to(into: &mut [f64], from: &[f64]) {
    into.iter_mut().zip(from).for_each(|(a, b)| *a += b);
}

/// Generalised advantage estimation (Schulman et al. 2016) over one episode's steps, given as
/// (reward, value) in order and appended to `out`: `Aₜ = δₜ + γλ Aₜ₊₁` with
/// `δₜ = rₜ + γ Vₜ₊₁ − Vₜ`, `bootstrap` the value after the last step (0 at an episode's end).
///
/// ```
/// use reward_studio::train::ppo::advantages;
/// let mut out = Vec::new();
/// advantages([(1.0, 0.5), (2.0, 1.0)].into_iter(), 0.0, 0.9, 0.5, &mut out);
/// // δ₁ = 2 − 1 = 1; δ₀ = 1 + 0.9 · 1 − 0.5 = 1.4; A₀ = 1.4 + 0.45 · 1.
/// assert_eq!(out, vec![1.4 + 0.45, 1.0]);
/// ```
pub fn advantages<I>(steps: I, bootstrap: f64, gamma: f64, lambda: f64, out: &mut Vec<f64>)
where
    I: DoubleEndedIterator<Item = (f64, f64)> + ExactSizeIterator,
{
    let from = out.len();
    out.resize(from + steps.len(), 0.0);
    let mut next_value = bootstrap;
    let mut gae = 0.0;
    for (slot, (reward, value)) in out[from..].iter_mut().rev().zip(steps.rev()) {
        let delta = reward + gamma * next_value - value;
        gae = delta + gamma * lambda * gae;
        *slot = gae;
        next_value = value;
    }
}

fn discrete_entropy(probs: &[f64]) -> f64 {
    -probs
        .iter()
        .map(|p| if *p > 0.0 { p * math::ln(*p) } else { 0.0 })
        .sum::<f64>()
}

/// Episodes a thread takes per round of the collection, natively ([`PpoTrainer::advance`]).
const EPISODES_PER_THREAD: usize = 4;

/// ½ ln 2π, the Gaussian's normaliser: the bits of `0.5 * math::ln(TAU)` (a test checks),
/// which was a libm call per sample and dimension.
const HALF_LN_TAU: f64 = 0.918_938_533_204_672_7;

/// log π(action | state) for the head's outputs; a discrete head's softmax is left in `probs`.
/// `sigma` is `exp(log_std)`, computed once by the caller.
fn log_prob(
    head: &ActionSpace,
    out: &[f64],
    (log_std, sigma): ([f64; 2], [f64; 2]),
    action: [f64; 2],
    probs: &mut Vec<f64>,
) -> f64 {
    match head {
        ActionSpace::Continuous { .. } => {
            let mut lp = 0.0;
            for d in 0..2 {
                lp += gaussian_term((action[d] - out[d]) / sigma[d], log_std[d]);
            }
            lp
        }
        ActionSpace::Discrete { .. } => discrete_log_prob(out, action, probs),
    }
}

/// [`log_prob`] for a discrete head: the action's log-probability under the logits' softmax,
/// which is left in `probs`.
fn discrete_log_prob(logits: &[f64], action: [f64; 2], probs: &mut Vec<f64>) -> f64 {
    softmax(logits, probs);
    let a = (action[0] as usize).min(probs.len() - 1);
    math::ln(probs[a].max(1e-300))
}

/// One dimension's share of a Gaussian's log-density: `z` standard deviations from the mean.
#[inline(always)]
fn gaussian_term(z: f64, log_std: f64) -> f64 {
    -0.5 * z * z - log_std - HALF_LN_TAU
}

/// The softmax of `logits`, into `probs`.
fn softmax(logits: &[f64], probs: &mut Vec<f64>) {
    let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    probs.clear();
    probs.extend(logits.iter().map(|l| math::exp(l - max)));
    let sum: f64 = probs.iter().sum();
    probs.iter_mut().for_each(|e| *e /= sum);
}

/// The stochastic policy while collecting: it samples, and records what it saw and did.
struct SamplingDriver<'a, 't> {
    policy_net: &'a Frozen,
    log_std: [f64; 2],
    /// `exp(log_std)`, fixed while the episodes are driven.
    sigma: [f64; 2],
    head: &'a ActionSpace,
    observer: &'a Observer<'t>,
    hint: Option<usize>,
    rng: SplitMix64,
    /// The networks' values while acting.
    scratch: (Vec<f32>, Vec<f32>),
    samples: Vec<Sample>,
    /// What it saw at each sample, row by row.
    observations: Vec<f32>,
    /// A discrete head's probabilities.
    probs: Vec<f64>,
    /// The policy network's outputs, widened.
    outputs: Vec<f64>,
}

impl Driver for SamplingDriver<'_, '_> {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        let observation = self.observer.observe(
            view.car,
            view.last_action,
            &mut self.hint,
            view.builder.scene(),
        );
        let single = self.policy_net.forward(&observation, &mut self.scratch);
        self.outputs.clear();
        self.outputs.extend(single.iter().map(|y| f64::from(*y)));
        let out = &self.outputs;
        let (action, sampled) = match self.head {
            ActionSpace::Continuous {
                speed_mps,
                steering_angle_deg,
            } => {
                let u = [
                    out[0] + self.sigma[0] * self.rng.normal(),
                    out[1] + self.sigma[1] * self.rng.normal(),
                ];
                (continuous_action(speed_mps, steering_angle_deg, u), u)
            }
            ActionSpace::Discrete { actions } => {
                let probs = &mut self.probs;
                softmax(out, probs);
                let x = self.rng.next_f64();
                let mut acc = 0.0;
                let mut pick = probs.len() - 1;
                for (i, p) in probs.iter().enumerate() {
                    acc += p;
                    if x < acc {
                        pick = i;
                        break;
                    }
                }
                (actions[pick.min(actions.len() - 1)], [pick as f64, 0.0])
            }
        };
        // PREPARE (step 1) is neither paid nor learnt from.
        if view.steps >= 2.0 {
            let log_prob = log_prob(
                self.head,
                out,
                (self.log_std, self.sigma),
                sampled,
                &mut self.probs,
            );
            // Rounded to the network's precision once, here, not at every epoch's pass.
            self.observations
                .extend(observation.iter().map(|v| *v as f32));
            // The value is the episode's batched pass's (`ValuePass`).
            self.samples.push(Sample {
                action: sampled,
                log_prob,
                value: 0.0,
                reward: 0.0,
            });
        }
        action
    }
}

/// Welford's running variance.
#[derive(Clone, Debug, Default)]
struct RunningStd {
    count: f64,
    mean: f64,
    m2: f64,
}

impl RunningStd {
    fn add(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        self.count += 1.0;
        let d = x - self.mean;
        self.mean += d / self.count;
        self.m2 += d * (x - self.mean);
    }

    fn std(&self) -> f64 {
        if self.count < 2.0 {
            1.0
        } else {
            (self.m2 / self.count).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drfc_hyperparameters_file_loads_and_bad_values_are_named() {
        let text = include_str!("../../tests/data/drfc-hyperparameters.json");
        let h = Hyperparameters::from_json("hyperparameters.json", text).unwrap();
        assert_eq!(h.batch_size, 64);
        assert_eq!(h.num_epochs, 3);
        assert_eq!(h.discount_factor, 0.95);
        assert_eq!(h.loss_type, LossType::Huber);
        assert_eq!(h.num_episodes_between_training, 20);
        let e = Hyperparameters::from_json("h.json", r#"{"num_epochs": 0}"#).unwrap_err();
        assert_eq!(
            e.problem,
            HyperparameterProblem::OutOfRange {
                name: "num_epochs",
                value: 0.0,
                range: "1–10"
            }
        );
        assert_eq!(e.to_string(), "h.json: num_epochs 0 is outside 1–10");
        let e = Hyperparameters::from_json("h.json", r#"{"loss_type": "l1"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("h.json: unknown variant `l1`"), "{e}");
        let back = Hyperparameters::from_json("h.json", &h.to_json()).unwrap();
        assert_eq!(back, h);
    }

    /// A trainer that has collected one iteration's steps, ready to update.
    fn collected(action_space: ActionSpace) -> (crate::track::Track, PpoTrainer) {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let mut sim = Simulator::new(&track);
        sim.action_space = action_space;
        let mut settings = PpoSettings {
            hidden: vec![3],
            max_steps: Some(30),
            ..PpoSettings::default()
        };
        settings.hyperparameters.num_episodes_between_training = 2;
        let design = crate::reward::presets::preset("paper").unwrap();
        let mut trainer = PpoTrainer::new(&sim, design, settings);
        // One iteration moves the networks off their start, then collect again.
        trainer.iterate(&sim).unwrap();
        // Collect and score two episodes, up to the first minibatch.
        while !matches!(trainer.phase, Phase::Update) {
            trainer.advance(&sim, 1).unwrap();
        }
        // Move the policy a little, so the ratios are not all 1.
        for p in &mut trainer.learning.policy_net.params {
            *p *= 1.05;
        }
        (track, trainer)
    }

    /// A minibatch's losses and gradients.
    struct Losses {
        policy_loss: f64,
        policy_grad: Vec<f64>,
        value_loss: f64,
        value_grad: Vec<f64>,
    }

    /// Both networks' losses and gradients on `batch`, with no step taken.
    fn losses(learning: &Learning, batch: &[usize]) -> Losses {
        let shared = learning.shared();
        let (mut policy, mut value) = (SideWork::default(), SideWork::default());
        let policy_net = (&learning.policy_net, learning.log_std);
        policy_losses(&shared, policy_net, &mut policy, batch);
        value_losses(&shared, &learning.value_net, &mut value, batch);
        Losses {
            policy_loss: policy.loss,
            policy_grad: policy.grad,
            value_loss: value.loss,
            value_grad: value.grad,
        }
    }

    /// An episode's values in one batched pass are those of the step-by-step frozen pass, bit
    /// for bit, over more samples than a pass takes at once (37: two runs of 16 columns and
    /// five left), for both activations.
    #[test]
    fn the_batched_values_are_the_frozen_ones() {
        for activation in [Activation::Tanh, Activation::Relu] {
            let mut rng = SplitMix64::new(9);
            let (width, n) = (8, 37);
            let net = Mlp::with_activation(&[width, 32, 32, 1], &mut rng, 1.0, activation);
            let observations: Vec<f32> = (0..width * n).map(|_| rng.normal() as f32).collect();
            let mut samples = vec![Sample::default(); n];
            ValuePass::default().run(&net, width, &observations, &mut samples);
            let (frozen, mut scratch) = (Frozen::new(&net), Default::default());
            for (row, sample) in observations.chunks_exact(width).zip(&samples) {
                let x: Vec<f64> = row.iter().map(|v| f64::from(*v)).collect();
                let expected = f64::from(frozen.forward(&x, &mut scratch)[0]);
                assert_eq!(sample.value.to_bits(), expected.to_bits(), "{activation:?}");
            }
        }
    }

    #[test]
    fn half_ln_tau_is_what_libm_gives() {
        let libm = 0.5 * math::ln(std::f64::consts::TAU);
        assert_eq!(HALF_LN_TAU.to_bits(), libm.to_bits());
    }

    #[test]
    fn the_loss_gradients_match_finite_differences() {
        for space in [
            ActionSpace::default(),
            ActionSpace::discrete_grid(30.0, 3, 1.0, 2),
        ] {
            let (_track, mut trainer) = collected(space.clone());
            let learning = &mut trainer.learning;
            // Three blocks, the last a part one.
            assert!(learning.samples.len() >= 2 * BLOCK + 5);
            let batch: Vec<usize> = (0..2 * BLOCK + 5)
                .map(|i| (i * 7) % learning.samples.len())
                .collect();
            let grads = losses(learning, &batch);
            let policy_len = learning.policy_net.params.len();
            // A step wide enough for the networks' single precision (the gradients reach 0.85;
            // the worst difference at this step is 7e-6).
            let h = 1e-3;
            for i in 0..policy_len + 2 {
                if i >= policy_len && matches!(space, ActionSpace::Discrete { .. }) {
                    continue;
                }
                let nudge = |t: &mut Learning, by: f64| {
                    if i < policy_len {
                        t.policy_net.params[i] += by;
                    } else {
                        t.log_std[i - policy_len] += by;
                    }
                };
                nudge(learning, h);
                let plus = losses(learning, &batch).policy_loss;
                nudge(learning, -2.0 * h);
                let minus = losses(learning, &batch).policy_loss;
                nudge(learning, h);
                let numeric = (plus - minus) / (2.0 * h);
                assert!(
                    (numeric - grads.policy_grad[i]).abs() < 2e-5,
                    "{space:?} policy parameter {i}: {numeric} vs {}",
                    grads.policy_grad[i]
                );
            }
            for i in 0..learning.value_net.params.len() {
                learning.value_net.params[i] += h;
                let plus = losses(learning, &batch).value_loss;
                learning.value_net.params[i] -= 2.0 * h;
                let minus = losses(learning, &batch).value_loss;
                learning.value_net.params[i] += h;
                let numeric = (plus - minus) / (2.0 * h);
                assert!(
                    (numeric - grads.value_grad[i]).abs() < 2e-5,
                    "value parameter {i}: {numeric} vs {}",
                    grads.value_grad[i]
                );
            }
        }
    }

    /// Two iterations trained on one thread, on three and from outside the pool give the same
    /// networks bit for bit, for both heads and both activations: the episodes' seeds are
    /// drawn and their rewards paid in order, and the minibatches' blocks added in order,
    /// whoever computed them.
    #[test]
    fn the_thread_count_changes_nothing() {
        // `None`: from this thread, with the global pool (where the episodes' rewards are
        // paid on this thread as the pool drives them); else inside a pool of that many.
        let train = |threads: Option<usize>, space: ActionSpace, activation: Activation| {
            let run = || {
                let track = crate::track::catalog::find("reinvent_base")
                    .unwrap()
                    .load()
                    .unwrap();
                let mut sim = Simulator::new(&track);
                sim.action_space = space;
                let mut settings = PpoSettings {
                    hidden: vec![8],
                    activation,
                    max_steps: Some(60),
                    seed: 3,
                    ..PpoSettings::default()
                };
                settings.hyperparameters.num_episodes_between_training = 5;
                settings.hyperparameters.num_epochs = 2;
                let design = crate::reward::presets::preset("paper").unwrap();
                let mut trainer = PpoTrainer::new(&sim, design, settings);
                let curve: Vec<u64> = (0..2)
                    .map(|_| trainer.iterate(&sim).unwrap().mean_return.to_bits())
                    .collect();
                let l = &trainer.learning;
                let bits = |v: &[f64]| v.iter().map(|p| p.to_bits()).collect::<Vec<_>>();
                (
                    curve,
                    bits(&l.policy_net.params),
                    bits(&l.value_net.params),
                    bits(&l.log_std),
                )
            };
            match threads {
                Some(threads) => rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(run),
                None => run(),
            }
        };
        for space in [
            ActionSpace::default(),
            ActionSpace::discrete_grid(30.0, 3, 1.0, 2),
        ] {
            for activation in [Activation::Tanh, Activation::Relu] {
                let one = train(Some(1), space.clone(), activation);
                for threads in [Some(2), Some(3), None] {
                    assert_eq!(
                        one,
                        train(threads, space.clone(), activation),
                        "{space:?} {activation:?} {threads:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn discrete_log_probabilities_and_softmax() {
        let mut p = Vec::new();
        softmax(&[0.0, (2.0f64).ln()], &mut p);
        assert!((p[0] - 1.0 / 3.0).abs() < 1e-15 && (p[1] - 2.0 / 3.0).abs() < 1e-15);
        let head = ActionSpace::discrete_grid(30.0, 3, 1.0, 1);
        let unit = ([0.0; 2], [1.0; 2]);
        let lp = log_prob(&head, &[0.0, 0.0, 0.0], unit, [2.0, 0.0], &mut p);
        assert!((lp - (1.0f64 / 3.0).ln()).abs() < 1e-12);
        // A standard normal at its mean: −ln(2π)/2 per dimension.
        let lp = log_prob(
            &ActionSpace::default(),
            &[0.5, -0.5],
            unit,
            [0.5, -0.5],
            &mut p,
        );
        assert!((lp + std::f64::consts::TAU.ln()).abs() < 1e-12);
    }
}
