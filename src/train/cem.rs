//! The fast preview trainer: the cross-entropy method (CEM) over a policy's parameters, from
//! the reward alone. Deterministic for a seed.
//!
//! Each iteration samples `population` parameter vectors from N(μ, σ²) (diagonal), scores each
//! by the summed reward of one episode from each of `starts` start positions spread over the
//! lap (DeepRacer's round robin visits them in turn; here every candidate sees all of them, so
//! candidates compare fairly), and moves μ and σ to the mean and spread of the `elite` best.
//! Each candidate is scored by a fresh run of the reward, which carries its state across the
//! candidate's episodes, as a DeepRacer worker's does.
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

use std::rc::Rc;

use crate::policy::Policy;
use crate::policy::observation::ObservationSpec;
use crate::reward::{RewardFailure, RewardProgram};
use crate::sim::{EpisodeSummary, Simulator};
use crate::util::rng::SplitMix64;

use super::{Iteration, drive_from_starts, episode_cap, report, whole_iteration};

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

/// The trainer's state. It holds no track: each call is given the simulator (the same one
/// every time), so an app can keep a trainer beside the track it owns and work a few
/// candidates per frame ([`Trainer::advance`]).
pub struct Trainer {
    program: Rc<dyn RewardProgram>,
    settings: TrainSettings,
    max_steps: u32,
    template: Policy,
    mean: Vec<f64>,
    std: Vec<f64>,
    rng: SplitMix64,
    iteration: usize,
    steps: u64,
    /// The candidates of the iteration under way, with the returns measured so far.
    candidates: Vec<Vec<f64>>,
    returns: Vec<f64>,
}

impl Trainer {
    /// A trainer for the simulator's track and action space.
    pub fn new(
        sim: &Simulator<'_>,
        program: impl Into<Rc<dyn RewardProgram>>,
        settings: TrainSettings,
    ) -> Self {
        let max_steps = episode_cap(sim, settings.max_steps);
        let template = Policy::zeros(
            ObservationSpec::default(),
            &settings.hidden,
            sim.action_space.clone(),
        );
        let n = template.parameters().len();
        Self {
            rng: SplitMix64::new(settings.seed),
            mean: vec![0.0; n],
            std: vec![settings.initial_std; n],
            program: program.into(),
            settings,
            max_steps,
            template,
            iteration: 0,
            steps: 0,
            candidates: Vec::new(),
            returns: Vec::new(),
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

    /// The episodes of `policy` from every start, one run of the reward for all of them.
    fn evaluate(
        &mut self,
        sim: &Simulator<'_>,
        policy: &Policy,
    ) -> Result<Vec<EpisodeSummary>, RewardFailure> {
        let summaries = drive_from_starts(
            sim,
            self.program.as_ref(),
            policy,
            self.settings.starts,
            self.max_steps,
        )?;
        self.steps += summaries.iter().map(|s| s.steps as u64).sum::<u64>();
        Ok(summaries)
    }

    /// One CEM iteration.
    pub fn iterate(&mut self, sim: &Simulator<'_>) -> Result<Iteration, RewardFailure> {
        whole_iteration(|budget| self.advance(sim, budget))
    }

    /// Score up to `budget` more candidates of the iteration under way; the iteration's report
    /// once its last candidate is scored. Working in pieces gives the same result as
    /// [`Self::iterate`]. A failed reward call stops the piece (the candidate is not counted).
    pub fn advance(
        &mut self,
        sim: &Simulator<'_>,
        budget: usize,
    ) -> Result<Option<Iteration>, RewardFailure> {
        let population = self.settings.population.max(2);
        if self.candidates.is_empty() {
            let n = self.mean.len();
            // The first candidate is the mean itself (elitism of the current estimate).
            self.candidates.push(self.mean.clone());
            for _ in 1..population {
                let theta = (0..n)
                    .map(|i| self.mean[i] + self.std[i] * self.rng.normal())
                    .collect();
                self.candidates.push(theta);
            }
            self.returns.clear();
        }
        for _ in 0..budget.max(1) {
            let k = self.returns.len();
            if k >= population {
                break;
            }
            let mut policy = self.template.clone();
            policy.set_parameters(&self.candidates[k]);
            let total: f64 = self
                .evaluate(sim, &policy)?
                .iter()
                .map(|s| s.total_reward)
                .sum();
            self.returns
                .push(if total.is_finite() { total } else { f64::MIN });
        }
        if self.returns.len() < population {
            return Ok(None);
        }
        self.finish_iteration(sim).map(Some)
    }

    fn finish_iteration(&mut self, sim: &Simulator<'_>) -> Result<Iteration, RewardFailure> {
        let n = self.mean.len();
        let population = self.returns.len();
        let elite = self.settings.elite.clamp(1, population);
        let mut scored: Vec<(f64, Vec<f64>)> = self
            .returns
            .drain(..)
            .zip(self.candidates.drain(..))
            .collect();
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
        let policy = self.policy();
        let summaries = self.evaluate(sim, &policy)?;
        let index = self.iteration;
        self.iteration += 1;
        Ok(report(
            index,
            mean_return,
            best_return,
            &summaries,
            self.steps,
        ))
    }

    pub fn settings(&self) -> &TrainSettings {
        &self.settings
    }
}
