//! The trained-policy driver's run: a trainer (the fast CEM preview, or PPO with the
//! console's hyperparameters) works a few milliseconds per frame against the current design,
//! restarts whenever the design, the track, the action space or the trainer's settings change
//! (its [`TrainingKey`](super::TrainingKey)), and its current policy drives the live episode
//! while it learns. The panel that shows it is `panels/training.rs`.

use crate::analysis::lesson::{Lesson, lesson};
use crate::app::state::DriverSettings;
use crate::deepracer::objects::RaceType;
use crate::policy::Policy;
use crate::sim::{Episode, Simulator};
use crate::train::ppo::PpoSettings;
use crate::train::{Algorithm, Iteration, Learner, LearnerSettings, TrainSettings};

/// CEM stops (and can be continued) after this many iterations.
pub const CEM_ITERATIONS_PER_RUN: usize = 30;
/// PPO stops after this many (its iterations are 20 episodes and 10 epochs each).
pub const PPO_ITERATIONS_PER_RUN: usize = 50;
/// Training time per frame: the page stays responsive at 60 frames per second.
pub const WORK_PER_FRAME_SECS: f64 = 0.008;

/// The learner the driver settings ask for, in a race of `race_type`.
pub fn settings(driver: &DriverSettings, race_type: RaceType) -> LearnerSettings {
    match driver.algorithm {
        Algorithm::Cem => LearnerSettings::Cem(TrainSettings::for_race(race_type)),
        Algorithm::Ppo => LearnerSettings::Ppo(PpoSettings {
            hyperparameters: driver.hyperparameters.clone(),
            ..PpoSettings::default()
        }),
    }
}

pub struct TrainingRun {
    /// What the run was trained for (design, track, direction, action space), as text.
    pub key: crate::app::live::TrainingKey,
    pub(in crate::app) learner: Learner,
    pub(in crate::app) algorithm: Algorithm,
    pub curve: Vec<Iteration>,
    pub paused: bool,
    /// Iterations to run before stopping by itself.
    pub target_iterations: usize,
    pub policy: Policy,
    /// Pure pursuit on the same track, for the lesson.
    pub reference: Episode,
    /// The racing-line driver on the same track under the same reward, for the lesson (none
    /// when no line fits or the reward is a Python file's).
    pub line_reference: Option<Episode>,
    /// Its front points (drawn on the track) and speed against progress (plotted).
    pub reference_line_m: Vec<glam::DVec2>,
    pub(in crate::app) reference_speed: Vec<[f64; 2]>,
    /// The trained policy's speed against progress, from the live episode.
    pub(in crate::app) trained_speed: Vec<[f64; 2]>,
    pub lesson: Option<Lesson>,
    /// The reward call that stopped training (DeepRacer would have failed the job).
    pub failure: Option<crate::reward::RewardFailure>,
}

impl TrainingRun {
    pub fn new(
        key: crate::app::live::TrainingKey,
        sim: &Simulator<'_>,
        host: Box<dyn crate::reward::host::RewardHost>,
        (reference, line_reference): (Episode, Option<Episode>),
        settings: LearnerSettings,
    ) -> Self {
        let learner = settings.build(sim, host);
        let policy = learner.policy();
        let algorithm = settings.algorithm();
        let reference_line_m = reference
            .steps
            .iter()
            .map(|s| glam::DVec2::new(s.params.x, s.params.y))
            .collect();
        let reference_speed = speed_profile(&reference);
        Self {
            reference_line_m,
            reference_speed,
            trained_speed: Vec::new(),
            key,
            learner,
            algorithm,
            curve: Vec::new(),
            paused: false,
            target_iterations: iterations_per_run(algorithm),
            policy,
            reference,
            line_reference,
            lesson: None,
            failure: None,
        }
    }

    pub fn is_running(&self) -> bool {
        !self.paused && self.failure.is_none() && self.curve.len() < self.target_iterations
    }

    pub fn iterations_per_run(&self) -> usize {
        iterations_per_run(self.algorithm)
    }

    /// Learn for about `budget_secs` (at least one unit of work: a CEM candidate, a PPO
    /// episode or minibatch); true when an iteration finished (the policy changed).
    pub fn work(&mut self, sim: &Simulator<'_>, budget_secs: f64) -> bool {
        if !self.is_running() {
            return false;
        }
        let started = web_time::Instant::now();
        loop {
            match self.learner.advance(sim, 1) {
                Ok(Some(iteration)) => {
                    self.curve.push(iteration);
                    self.policy = self.learner.policy();
                    return true;
                }
                // The host answers in a later frame.
                Ok(None) if self.learner.is_waiting() => return false,
                Ok(None) => {}
                Err(failure) => {
                    self.failure = Some(failure);
                    return false;
                }
            }
            if started.elapsed().as_secs_f64() >= budget_secs {
                return false;
            }
        }
    }

    /// Run `more` iterations beyond the current target.
    pub fn extend(&mut self, more: usize) {
        self.target_iterations = self.curve.len() + more;
        self.paused = false;
    }
}

fn iterations_per_run(algorithm: Algorithm) -> usize {
    match algorithm {
        Algorithm::Cem => CEM_ITERATIONS_PER_RUN,
        Algorithm::Ppo => PPO_ITERATIONS_PER_RUN,
    }
}

/// Refresh the lesson after the policy's episode changed.
pub fn update_lesson(run: &mut TrainingRun, episode: &Episode) {
    run.lesson = Some(lesson(episode, &run.reference, run.line_reference.as_ref()));
    run.trained_speed = speed_profile(episode);
}

/// Speed (m/s) against progress (%) at every rewarded step.
fn speed_profile(episode: &Episode) -> Vec<[f64; 2]> {
    episode
        .steps
        .iter()
        .filter(|s| s.reward.is_some())
        .map(|s| [s.params.progress.value(), s.car.speed_mps])
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect()
}
