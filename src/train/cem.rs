//! The fast preview trainer: the cross-entropy method (CEM) over a policy's parameters, from
//! the reward alone. Deterministic for a seed.
//!
//! Each iteration samples `population` parameter vectors from N(μ, σ²) (diagonal), scores each
//! by the summed reward of one episode from each of `starts` start positions spread over the
//! lap (DeepRacer's round robin visits them in turn; here every candidate sees all of them, so
//! candidates compare fairly), and moves μ and σ to the mean and spread of the `elite` best.
//! Each candidate is scored by a fresh run of the reward, which carries its state across the
//! candidate's episodes, as a DeepRacer worker's does. The candidates are driven first and
//! their runs' calls go to the host as one batch; then the mean policy's report episodes.
//!
//! ```
//! use reward_studio::{reward::presets, sim::Simulator, track::catalog};
//! use reward_studio::train::{Trainer, TrainSettings};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let settings = TrainSettings { population: 6, elite: 2, starts: 2, max_steps: Some(60), ..TrainSettings::default() };
//! let sim = Simulator::new(&track);
//! let mut trainer = Trainer::new(&sim, presets::preset("centerline").unwrap(), settings);
//! let first = trainer.iterate(&sim).unwrap();
//! let second = trainer.iterate(&sim).unwrap();
//! assert!(second.best_return.is_finite() && first.index == 0 && second.index == 1);
//! ```

use crate::deepracer::objects::RaceType;
use crate::policy::Policy;
use crate::policy::observation::ObservationSpec;
use crate::reward::RewardFailure;
use crate::reward::host::{RewardHost, RunId};
use crate::util::rng::SplitMix64;

use super::{Iteration, Pending, Rollouts, episode_cap, report, whole_iteration};
use crate::sim::Simulator;

#[derive(Clone, Debug, PartialEq)]
pub struct TrainSettings {
    pub population: usize,
    pub elite: usize,
    pub initial_std: f64,
    /// σ never falls below this (keeps exploring).
    pub min_std: f64,
    /// Start positions per evaluation, evenly spread over the lap.
    pub starts: usize,
    /// The step cap of a training episode; `None`: 2.5 laps' worth at the action space's top
    /// speed ([`super::auto_max_steps`]).
    pub max_steps: Option<u32>,
    /// Hidden layer sizes (none: a linear policy).
    pub hidden: Vec<usize>,
    pub seed: u64,
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            population: 24,
            elite: 6,
            initial_std: 0.5,
            min_std: 0.02,
            starts: 4,
            max_steps: None,
            hidden: Vec::new(),
            seed: 0,
        }
    }
}

impl TrainSettings {
    /// The defaults for a race of `race_type`. With boxes or bots a population of 48 with an
    /// elite of 8: early candidates crash at random near the objects, and 24 samples give too
    /// noisy a ranking. On re:Invent 2018 with DeepRacer-on-AWS's three default boxes, 30
    /// iterations lapped from the first start in 8 of 10 seeds, against 3 of 10 at 24
    /// (docs/measurements.md).
    pub fn for_race(race_type: RaceType) -> Self {
        match race_type {
            RaceType::TimeTrial => Self::default(),
            RaceType::ObjectAvoidance | RaceType::HeadToBot => Self {
                population: 48,
                elite: 8,
                ..Self::default()
            },
        }
    }
}

/// Where the iteration under way is.
enum Phase {
    /// Driving the candidates (each kept with its run until all are driven).
    Rollouts,
    /// The candidates' calls are with the host.
    Scoring(Pending),
    /// The mean policy's report episodes are with the host.
    Reporting {
        pending: Pending,
        rollouts: Rollouts,
        mean_return: f64,
        best_return: f64,
    },
}

/// The trainer's state. It holds no track: each call is given the simulator (the same one
/// every time), so an app can keep a trainer beside the track it owns and work a few
/// candidates per frame ([`Trainer::advance`]).
pub struct Trainer {
    host: Box<dyn RewardHost>,
    settings: TrainSettings,
    max_steps: u32,
    template: Policy,
    mean: Vec<f64>,
    std: Vec<f64>,
    rng: SplitMix64,
    iteration: usize,
    steps: u64,
    /// The candidates of the iteration under way, and the ones driven so far with their runs.
    candidates: Vec<Vec<f64>>,
    driven: Vec<(RunId, Rollouts)>,
    phase: Phase,
    waiting: bool,
}

impl Trainer {
    /// A trainer for the simulator's track and action space, paid by `host`'s runs.
    pub fn new(
        sim: &Simulator<'_>,
        host: impl Into<Box<dyn RewardHost>>,
        settings: TrainSettings,
    ) -> Self {
        let max_steps = episode_cap(sim, settings.max_steps);
        let template = Policy::zeros(
            ObservationSpec::seeing_objects(sim.scenario().race_type() != RaceType::TimeTrial),
            &settings.hidden,
            sim.action_space.clone(),
        );
        let n = template.parameters().len();
        Self {
            rng: SplitMix64::new(settings.seed),
            mean: vec![0.0; n],
            std: vec![settings.initial_std; n],
            host: host.into(),
            settings,
            max_steps,
            template,
            iteration: 0,
            steps: 0,
            candidates: Vec::new(),
            driven: Vec::new(),
            phase: Phase::Rollouts,
            waiting: false,
        }
    }

    /// Iterations finished so far.
    pub fn iterations(&self) -> usize {
        self.iteration
    }

    /// The policy at the current mean.
    pub fn policy(&self) -> Policy {
        let mut p = self.template.clone();
        p.set_parameters(&self.mean);
        p
    }

    /// True when the last [`Self::advance`] stopped to wait for the host.
    pub fn is_waiting(&self) -> bool {
        self.waiting
    }

    /// The episodes of `policy` from every start, for a fresh run of the reward.
    fn drive(&mut self, sim: &Simulator<'_>, policy: &Policy) -> (RunId, Rollouts) {
        let run = self.host.open_run();
        let rollouts = Rollouts::from_starts(
            sim,
            policy,
            self.settings.starts,
            self.max_steps,
            self.host.as_mut(),
            run,
        );
        self.steps += rollouts.steps();
        (run, rollouts)
    }

    /// One CEM iteration.
    pub fn iterate(&mut self, sim: &Simulator<'_>) -> Result<Iteration, RewardFailure> {
        whole_iteration(|budget| self.advance(sim, budget))
    }

    /// Up to `budget` units of work (driving a candidate, handing the batch to the host,
    /// taking its answer); the iteration's report once its last candidate is scored. Working
    /// in pieces gives the same result as [`Self::iterate`]. A failed reward call stops the
    /// iteration under way (the next advance starts a new one).
    pub fn advance(
        &mut self,
        sim: &Simulator<'_>,
        budget: usize,
    ) -> Result<Option<Iteration>, RewardFailure> {
        self.waiting = false;
        let outcome = self.work(sim, budget);
        if outcome.is_err() {
            for (run, _) in self.driven.drain(..) {
                self.host.close_run(run);
            }
            self.candidates.clear();
            self.phase = Phase::Rollouts;
        }
        outcome
    }

    fn work(
        &mut self,
        sim: &Simulator<'_>,
        budget: usize,
    ) -> Result<Option<Iteration>, RewardFailure> {
        let population = self.settings.population.max(2);
        for _ in 0..budget.max(1) {
            match &self.phase {
                Phase::Rollouts => {
                    if self.candidates.is_empty() {
                        self.sample(population);
                    }
                    let k = self.driven.len();
                    if k < population {
                        let mut policy = self.template.clone();
                        policy.set_parameters(&self.candidates[k]);
                        let driven = self.drive(sim, &policy);
                        self.driven.push(driven);
                    } else {
                        let pending = Pending::submit(self.host.as_mut(), &mut self.driven, true);
                        self.phase = Phase::Scoring(pending);
                    }
                }
                Phase::Scoring(pending) => {
                    let Some(scored) = pending.poll(self.host.as_mut()) else {
                        self.waiting = true;
                        return Ok(None);
                    };
                    let driven = self.driven.drain(..).map(|(_, r)| r).collect();
                    let returns: Vec<f64> = Pending::distribute(scored, driven)?
                        .iter()
                        .map(|summaries| {
                            let total: f64 = summaries.iter().map(|s| s.total_reward).sum();
                            if total.is_finite() { total } else { f64::MIN }
                        })
                        .collect();
                    let (mean_return, best_return) = self.update_distribution(returns);
                    let policy = self.policy();
                    let mut report = vec![self.drive(sim, &policy)];
                    let pending = Pending::submit(self.host.as_mut(), &mut report, true);
                    let (_, rollouts) = report.pop().expect("one run");
                    self.phase = Phase::Reporting {
                        pending,
                        rollouts,
                        mean_return,
                        best_return,
                    };
                }
                Phase::Reporting { pending, .. } => {
                    let Some(scored) = pending.poll(self.host.as_mut()) else {
                        self.waiting = true;
                        return Ok(None);
                    };
                    let Phase::Reporting {
                        rollouts,
                        mean_return,
                        best_return,
                        ..
                    } = std::mem::replace(&mut self.phase, Phase::Rollouts)
                    else {
                        unreachable!("matched above")
                    };
                    let summaries = Pending::distribute(scored, vec![rollouts])?
                        .pop()
                        .unwrap_or_default();
                    let index = self.iteration;
                    self.iteration += 1;
                    return Ok(Some(report(
                        index,
                        mean_return,
                        best_return,
                        &summaries,
                        self.steps,
                    )));
                }
            }
        }
        Ok(None)
    }

    /// The population of an iteration: the mean itself first (elitism of the current
    /// estimate), then samples of N(μ, σ²).
    fn sample(&mut self, population: usize) {
        let n = self.mean.len();
        self.candidates.push(self.mean.clone());
        for _ in 1..population {
            let theta = (0..n)
                .map(|i| self.mean[i] + self.std[i] * self.rng.normal())
                .collect();
            self.candidates.push(theta);
        }
    }

    /// μ and σ moved to the elite of the scored candidates; the mean and best return.
    fn update_distribution(&mut self, returns: Vec<f64>) -> (f64, f64) {
        let n = self.mean.len();
        let population = returns.len();
        let elite = self.settings.elite.clamp(1, population);
        let mut scored: Vec<(f64, Vec<f64>)> =
            returns.into_iter().zip(self.candidates.drain(..)).collect();
        let mean_return = scored.iter().map(|s| s.0).sum::<f64>() / population as f64;
        // Best first; ties keep the sampling order (a stable sort), so runs are reproducible.
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        let best_return = scored[0].0;
        for i in 0..n {
            let m = scored[..elite].iter().map(|s| s.1[i]).sum::<f64>() / elite as f64;
            let var = scored[..elite]
                .iter()
                .map(|s| (s.1[i] - m).powi(2))
                .sum::<f64>()
                / elite as f64;
            self.mean[i] = m;
            self.std[i] = var.sqrt().max(self.settings.min_std);
        }
        (mean_return, best_return)
    }

    pub fn settings(&self) -> &TrainSettings {
        &self.settings
    }
}
