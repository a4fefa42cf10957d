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

use serde::{Deserialize, Serialize};

use super::{Explored, Iteration, Pending, Rollouts, episode_cap, report, whole_iteration};
use crate::deepracer::action_space::{Action, ActionSpace};
use crate::policy::observation::{ObservationSpec, Observer};
use crate::policy::{Policy, continuous_action};
use crate::reward::RewardFailure;
use crate::reward::host::{Calls, Recorder, RewardHost, RunId};
use crate::sim::{Driver, DriverView};
use crate::sim::{Simulator, Status};
use crate::train::nn::{Adam, Mlp, Tape, clip_norm};
use crate::util::math;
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
    /// Hidden layer sizes of both networks (tanh).
    pub hidden: Vec<usize>,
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
            initial_std: 0.5,
            max_steps: None,
            seed: 0,
        }
    }
}

/// One step the learner drove: what it saw, what it did and what that was worth.
#[derive(Clone, Debug)]
struct Sample {
    observation: Vec<f64>,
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
    Update {
        epoch: usize,
        order: Vec<usize>,
        cursor: usize,
    },
    Report,
    /// The report episodes are with the host.
    Reporting {
        pending: Pending,
        rollouts: Rollouts,
    },
}

/// An episode collected with the stochastic policy, with its rewards when the worker's run
/// was called inline, else waiting for them.
struct Collected {
    samples: Vec<Sample>,
    /// The progress its last step reported (%).
    progress_pct: f64,
    /// Its reward calls (steps 2…).
    calls: usize,
    status: Status,
    rewards: Option<Vec<f64>>,
}

pub struct PpoTrainer {
    host: Box<dyn RewardHost>,
    settings: PpoSettings,
    max_steps: u32,
    spec: ObservationSpec,
    head: ActionSpace,
    policy_net: Mlp,
    value_net: Mlp,
    /// log σ of the continuous head (steering, speed); unused for a discrete one.
    log_std: [f64; 2],
    policy_adam: Adam,
    value_adam: Adam,
    /// The training worker's run of the reward, opened by the first episode and kept.
    worker: Option<RunId>,
    /// This iteration's episodes before their rewards came, and their calls.
    collected: Vec<Collected>,
    collected_calls: Vec<crate::deepracer::params::Params>,
    waiting: bool,
    rng: SplitMix64,
    episodes: u64,
    iteration: usize,
    steps: u64,
    phase: Phase,
    samples: Vec<Sample>,
    advantages: Vec<f64>,
    targets: Vec<f64>,
    /// Raw returns of this iteration's episodes.
    returns: Vec<f64>,
    /// This iteration's explored episodes: (progress %, a lap).
    explored: Vec<(f64, bool)>,
    return_scale: RunningStd,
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
        let policy_net = Mlp::new(&policy_sizes, &mut rng, 0.01);
        let value_net = Mlp::new(&value_sizes, &mut rng, 1.0);
        let lr = settings.hyperparameters.lr;
        let log_std = math::ln(settings.initial_std.clamp(0.05, 1.5));
        Self {
            policy_adam: Adam::new(policy_net.params.len() + 2, lr),
            value_adam: Adam::new(value_net.params.len(), lr),
            policy_net,
            value_net,
            log_std: [log_std; 2],
            worker: None,
            collected: Vec::new(),
            collected_calls: Vec::new(),
            waiting: false,
            host: host.into(),
            max_steps,
            spec,
            head,
            rng,
            episodes: 0,
            iteration: 0,
            steps: 0,
            phase: Phase::Collect,
            samples: Vec::new(),
            advantages: Vec::new(),
            targets: Vec::new(),
            returns: Vec::new(),
            explored: Vec::new(),
            return_scale: RunningStd::default(),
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
        policy.set_parameters(&self.policy_net.params);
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

    /// Up to `budget` units of work: an episode while collecting, handing the episodes to the
    /// host and taking its answer, a minibatch while updating, the four report episodes at the
    /// end. The iteration's report once it is done.
    pub fn advance(
        &mut self,
        sim: &Simulator<'_>,
        budget: usize,
    ) -> Result<Option<Iteration>, RewardFailure> {
        self.waiting = false;
        let observer = Observer::new(sim.track, &self.spec);
        for _ in 0..budget.max(1) {
            match &self.phase {
                Phase::Collect => {
                    self.collect_episode(sim, &observer)?;
                    let wanted = self.settings.hyperparameters.num_episodes_between_training;
                    if self.collected.len() >= wanted.max(1) {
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
                    for mut episode in std::mem::take(&mut self.collected) {
                        let rewards = match episode.rewards.take() {
                            Some(inline) => inline,
                            None => {
                                let end = (offset + episode.calls).min(recorded.len());
                                let slice = recorded[offset..end].to_vec();
                                offset = end;
                                slice
                            }
                        };
                        self.learn_from(episode, &rewards);
                    }
                    self.prepare_update();
                }
                Phase::Update { .. } => self.update_minibatch(),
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

    /// One episode with the stochastic policy, on the worker's run: paid as it is driven when
    /// the host lends the run, else recorded for the host.
    fn collect_episode(
        &mut self,
        sim: &Simulator<'_>,
        observer: &Observer<'_>,
    ) -> Result<(), RewardFailure> {
        let run = *self.worker.get_or_insert_with(|| self.host.open_run());
        let mut sim = sim.clone();
        sim.max_steps = self.max_steps;
        let start = (self.episodes as f64 * START_ADVANCE).fract();
        let mut driver = SamplingDriver {
            policy_net: &self.policy_net,
            value_net: &self.value_net,
            log_std: self.log_std,
            head: &self.head,
            observer,
            hint: None,
            rng: SplitMix64::new(self.rng.next_u64()),
            tape: Tape::default(),
            samples: Vec::new(),
        };
        let episode = self.episodes;
        self.episodes += 1;
        let mut progress_pct = 0.0;
        if let Some(reward) = self.host.inline(run) {
            let mut rewards = Vec::new();
            let status = sim.drive(&mut driver, reward, start, episode, &mut |step| {
                progress_pct = step.params.progress.value();
                if let Some(r) = step.reward {
                    rewards.push(r.total);
                }
            })?;
            self.collected.push(Collected {
                samples: driver.samples,
                progress_pct,
                calls: rewards.len(),
                status,
                rewards: Some(rewards),
            });
            return Ok(());
        }
        let mut recorder = Recorder::default();
        let status = sim
            .drive(&mut driver, &mut recorder, start, episode, &mut |step| {
                progress_pct = step.params.progress.value();
            })
            .expect("a recorder never fails");
        self.collected.push(Collected {
            samples: driver.samples,
            progress_pct,
            calls: recorder.params.len(),
            status,
            rewards: None,
        });
        self.collected_calls.extend(recorder.params);
        Ok(())
    }

    /// An episode's samples paid by its rewards: the return, and GAE.
    fn learn_from(&mut self, episode: Collected, rewards: &[f64]) {
        let Collected {
            mut samples,
            status,
            progress_pct,
            ..
        } = episode;
        self.explored
            .push((progress_pct, status == Status::LapComplete));
        // Steps 2… are recorded and paid, one for one.
        samples.truncate(rewards.len());
        let mut total = 0.0;
        for (sample, reward) in samples.iter_mut().zip(rewards) {
            let r = if reward.is_finite() { *reward } else { 0.0 };
            sample.reward = r;
            total += r;
        }
        self.steps += rewards.len() as u64 + 1;
        self.returns.push(total);
        // GAE over the episode, with rewards scaled by the running return spread.
        let gamma = self.settings.hyperparameters.discount_factor;
        let mut discounted = 0.0;
        for s in &samples {
            discounted = gamma * discounted + s.reward;
            self.return_scale.add(discounted);
        }
        let scale = self.return_scale.std().max(1e-6);
        let truncated = status == Status::StepLimit;
        let mut next_value = match samples.last() {
            Some(last) if truncated => last.value,
            _ => 0.0,
        };
        let mut gae = 0.0;
        let mut advantages = vec![0.0; samples.len()];
        for (t, s) in samples.iter().enumerate().rev() {
            let delta = s.reward / scale + gamma * next_value - s.value;
            gae = delta + gamma * GAE_LAMBDA * gae;
            advantages[t] = gae;
            next_value = s.value;
        }
        for (s, a) in samples.iter().zip(&advantages) {
            self.targets.push(a + s.value);
        }
        self.advantages.extend(advantages);
        self.samples.extend(samples);
    }

    fn prepare_update(&mut self) {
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
        let order = self.shuffled();
        self.phase = Phase::Update {
            epoch: 0,
            order,
            cursor: 0,
        };
    }

    fn shuffled(&mut self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.samples.len()).collect();
        for i in (1..order.len()).rev() {
            let j = (self.rng.next_u64() % (i as u64 + 1)) as usize;
            order.swap(i, j);
        }
        order
    }

    fn update_minibatch(&mut self) {
        let Phase::Update {
            epoch,
            order,
            cursor,
        } = &mut self.phase
        else {
            return;
        };
        let h = &self.settings.hyperparameters;
        let end = (*cursor + h.batch_size.max(1)).min(order.len());
        let batch: Vec<usize> = order[*cursor..end].to_vec();
        *cursor = end;
        let epoch_done = *cursor >= order.len();
        let (epoch_now, epochs) = (*epoch, h.num_epochs.max(1));
        if !batch.is_empty() {
            self.gradient_step(&batch);
        }
        if epoch_done {
            if epoch_now + 1 >= epochs {
                self.phase = Phase::Report;
            } else {
                let order = self.shuffled();
                self.phase = Phase::Update {
                    epoch: epoch_now + 1,
                    order,
                    cursor: 0,
                };
            }
        }
    }

    fn gradient_step(&mut self, batch: &[usize]) {
        let policy_len = self.policy_net.params.len();
        let mut grads = self.losses(batch);
        clip_norm(&mut grads.policy_grad, MAX_GRAD_NORM);
        clip_norm(&mut grads.value_grad, MAX_GRAD_NORM);
        let mut params = std::mem::take(&mut self.policy_net.params);
        params.extend_from_slice(&self.log_std);
        self.policy_adam.step(&mut params, &grads.policy_grad);
        for (d, log_std) in self.log_std.iter_mut().enumerate() {
            *log_std = params[policy_len + d].clamp(LOG_STD_RANGE.0, LOG_STD_RANGE.1);
        }
        params.truncate(policy_len);
        self.policy_net.params = params;
        self.value_adam
            .step(&mut self.value_net.params, &grads.value_grad);
    }

    /// The minibatch's losses and their gradients: the policy's (clipped surrogate and entropy
    /// bonus; the network's parameters, then the two log σ) and the value network's.
    fn losses(&self, batch: &[usize]) -> Losses {
        let h = &self.settings.hyperparameters;
        let n = batch.len().max(1) as f64;
        let policy_len = self.policy_net.params.len();
        let mut out = Losses {
            policy_loss: 0.0,
            policy_grad: vec![0.0; policy_len + 2],
            value_loss: 0.0,
            value_grad: vec![0.0; self.value_net.params.len()],
        };
        let mut tape = Tape::default();
        let mut d_out = vec![0.0; self.policy_net.outputs()];
        let sigma = [math::exp(self.log_std[0]), math::exp(self.log_std[1])];
        for &i in batch {
            let sample = &self.samples[i];
            let advantage = self.advantages[i];
            let head_out = self.policy_net.forward(&sample.observation, &mut tape);
            let (log_prob, probs) = log_prob(&self.head, head_out, &self.log_std, sample.action);
            let ratio = math::exp((log_prob - sample.log_prob).clamp(-20.0, 20.0));
            let surrogate = (ratio * advantage)
                .min(ratio.clamp(1.0 - CLIP_EPSILON, 1.0 + CLIP_EPSILON) * advantage);
            out.policy_loss -= surrogate / n;
            let clipped = (advantage > 0.0 && ratio > 1.0 + CLIP_EPSILON)
                || (advantage < 0.0 && ratio < 1.0 - CLIP_EPSILON);
            // d loss / d log π(a|s).
            let g = if clipped { 0.0 } else { -ratio * advantage / n };
            match &self.head {
                ActionSpace::Continuous { .. } => {
                    for d in 0..2 {
                        let z = (sample.action[d] - head_out[d]) / sigma[d];
                        d_out[d] = g * z / sigma[d];
                        out.policy_grad[policy_len + d] += g * (z * z - 1.0);
                    }
                }
                ActionSpace::Discrete { .. } => {
                    let entropy = discrete_entropy(&probs);
                    out.policy_loss -= h.beta_entropy * entropy / n;
                    let a = sample.action[0] as usize;
                    for (j, p) in probs.iter().enumerate() {
                        let indicator = if j == a { 1.0 } else { 0.0 };
                        // −β H: d H / d logit_j = −p_j (ln p_j + H).
                        let d_entropy = if *p > 0.0 {
                            -p * (math::ln(*p) + entropy)
                        } else {
                            0.0
                        };
                        d_out[j] = g * (indicator - p) - h.beta_entropy * d_entropy / n;
                    }
                }
            }
            self.policy_net
                .backward(&tape, &d_out, &mut out.policy_grad[..policy_len]);
            let value = self.value_net.forward(&sample.observation, &mut tape)[0];
            let error = value - self.targets[i];
            let (loss, d_value) = match h.loss_type {
                LossType::Huber if error.abs() > 1.0 => (error.abs() - 0.5, error.signum()),
                LossType::Huber | LossType::MeanSquaredError => (0.5 * error * error, error),
            };
            out.value_loss += loss / n;
            self.value_net
                .backward(&tape, &[d_value / n], &mut out.value_grad);
        }
        if matches!(self.head, ActionSpace::Continuous { .. }) {
            // The Gaussian's entropy, Σ (ln σ + ln(2πe)/2), grows by 1 per unit of log σ.
            let entropy: f64 = self
                .log_std
                .iter()
                .map(|l| l + 0.5 * (1.0 + math::ln(std::f64::consts::TAU)))
                .sum();
            out.policy_loss -= h.beta_entropy * entropy;
            out.policy_grad[policy_len] -= h.beta_entropy;
            out.policy_grad[policy_len + 1] -= h.beta_entropy;
        }
        out
    }

    fn finish_iteration(&mut self, summaries: &[crate::sim::EpisodeSummary]) -> Iteration {
        self.steps += summaries.iter().map(|s| s.steps as u64).sum::<u64>();
        let n = self.returns.len().max(1) as f64;
        let mean_return = self.returns.iter().sum::<f64>() / n;
        let best_return = self
            .returns
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        self.returns.clear();
        let explored = Explored::of(&self.explored);
        self.explored.clear();
        self.samples.clear();
        self.advantages.clear();
        self.targets.clear();
        self.phase = Phase::Collect;
        let index = self.iteration;
        self.iteration += 1;
        Iteration {
            explored,
            ..report(index, mean_return, best_return, summaries, self.steps)
        }
    }
}

/// A minibatch's losses and gradients.
struct Losses {
    policy_loss: f64,
    policy_grad: Vec<f64>,
    value_loss: f64,
    value_grad: Vec<f64>,
}

fn discrete_entropy(probs: &[f64]) -> f64 {
    -probs
        .iter()
        .map(|p| if *p > 0.0 { p * math::ln(*p) } else { 0.0 })
        .sum::<f64>()
}

/// log π(action | state) for the head's outputs, and the softmax of a discrete head (empty for
/// a continuous one).
fn log_prob(
    head: &ActionSpace,
    out: &[f64],
    log_std: &[f64; 2],
    action: [f64; 2],
) -> (f64, Vec<f64>) {
    match head {
        ActionSpace::Continuous { .. } => {
            let mut lp = 0.0;
            for d in 0..2 {
                let z = (action[d] - out[d]) / math::exp(log_std[d]);
                lp += -0.5 * z * z - log_std[d] - 0.5 * math::ln(std::f64::consts::TAU);
            }
            (lp, Vec::new())
        }
        ActionSpace::Discrete { .. } => {
            let probs = softmax(out);
            let a = (action[0] as usize).min(probs.len() - 1);
            (math::ln(probs[a].max(1e-300)), probs)
        }
    }
}

fn softmax(logits: &[f64]) -> Vec<f64> {
    let max = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let exps: Vec<f64> = logits.iter().map(|l| math::exp(l - max)).collect();
    let sum: f64 = exps.iter().sum();
    exps.iter().map(|e| e / sum).collect()
}

/// The stochastic policy while collecting: it samples, and records what it saw and did.
struct SamplingDriver<'a, 't> {
    policy_net: &'a Mlp,
    value_net: &'a Mlp,
    log_std: [f64; 2],
    head: &'a ActionSpace,
    observer: &'a Observer<'t>,
    hint: Option<usize>,
    rng: SplitMix64,
    tape: Tape,
    samples: Vec<Sample>,
}

impl Driver for SamplingDriver<'_, '_> {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        let observation = self.observer.observe(
            view.car,
            view.last_action,
            &mut self.hint,
            view.builder.scene(),
        );
        let value = self.value_net.forward(&observation, &mut self.tape)[0];
        let out = self.policy_net.forward(&observation, &mut self.tape);
        let (action, sampled) = match self.head {
            ActionSpace::Continuous {
                speed_mps,
                steering_angle_deg,
            } => {
                let u = [
                    out[0] + math::exp(self.log_std[0]) * self.rng.normal(),
                    out[1] + math::exp(self.log_std[1]) * self.rng.normal(),
                ];
                (continuous_action(speed_mps, steering_angle_deg, u), u)
            }
            ActionSpace::Discrete { actions } => {
                let probs = softmax(out);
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
            let (log_prob, _) = log_prob(self.head, out, &self.log_std, sampled);
            self.samples.push(Sample {
                observation,
                action: sampled,
                log_prob,
                value,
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
        while !matches!(trainer.phase, Phase::Update { .. }) {
            trainer.advance(&sim, 1).unwrap();
        }
        // Move the policy a little, so the ratios are not all 1.
        for p in &mut trainer.policy_net.params {
            *p *= 1.05;
        }
        (track, trainer)
    }

    #[test]
    fn the_loss_gradients_match_finite_differences() {
        for space in [
            ActionSpace::default(),
            ActionSpace::discrete_grid(30.0, 3, 1.0, 2),
        ] {
            let (_track, mut trainer) = collected(space.clone());
            let batch: Vec<usize> = (0..trainer.samples.len().min(16)).collect();
            let grads = trainer.losses(&batch);
            let policy_len = trainer.policy_net.params.len();
            let h = 1e-6;
            for i in 0..policy_len + 2 {
                if i >= policy_len && matches!(space, ActionSpace::Discrete { .. }) {
                    continue;
                }
                let nudge = |t: &mut PpoTrainer, by: f64| {
                    if i < policy_len {
                        t.policy_net.params[i] += by;
                    } else {
                        t.log_std[i - policy_len] += by;
                    }
                };
                nudge(&mut trainer, h);
                let plus = trainer.losses(&batch).policy_loss;
                nudge(&mut trainer, -2.0 * h);
                let minus = trainer.losses(&batch).policy_loss;
                nudge(&mut trainer, h);
                let numeric = (plus - minus) / (2.0 * h);
                assert!(
                    (numeric - grads.policy_grad[i]).abs() < 1e-6,
                    "{space:?} policy parameter {i}: {numeric} vs {}",
                    grads.policy_grad[i]
                );
            }
            for i in 0..trainer.value_net.params.len() {
                trainer.value_net.params[i] += h;
                let plus = trainer.losses(&batch).value_loss;
                trainer.value_net.params[i] -= 2.0 * h;
                let minus = trainer.losses(&batch).value_loss;
                trainer.value_net.params[i] += h;
                let numeric = (plus - minus) / (2.0 * h);
                assert!(
                    (numeric - grads.value_grad[i]).abs() < 1e-6,
                    "value parameter {i}: {numeric} vs {}",
                    grads.value_grad[i]
                );
            }
        }
    }

    #[test]
    fn discrete_log_probabilities_and_softmax() {
        let p = softmax(&[0.0, (2.0f64).ln()]);
        assert!((p[0] - 1.0 / 3.0).abs() < 1e-15 && (p[1] - 2.0 / 3.0).abs() < 1e-15);
        let head = ActionSpace::discrete_grid(30.0, 3, 1.0, 1);
        let (lp, _) = log_prob(&head, &[0.0, 0.0, 0.0], &[0.0; 2], [2.0, 0.0]);
        assert!((lp - (1.0f64 / 3.0).ln()).abs() < 1e-12);
        // A standard normal at its mean: −ln(2π)/2 per dimension.
        let (lp, _) = log_prob(
            &ActionSpace::default(),
            &[0.5, -0.5],
            &[0.0; 2],
            [0.5, -0.5],
        );
        assert!((lp + std::f64::consts::TAU.ln()).abs() < 1e-12);
    }
}
