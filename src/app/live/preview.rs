//! The run window's "against the preview": the preview trained as the loaded run was trained
//! (its action space, race and hyperparameters, on the track in use, paid by the reward in use),
//! seed after seed a few milliseconds a frame, then set beside the real learning curve
//! ([`crate::analysis::preview`], what `analyze --compare-preview` prints).

use std::rc::Rc;
use std::sync::Arc;

use crate::analysis::preview::{PreviewComparison, PreviewRun, RunSetup, compare, finish_run};
use crate::analysis::run::{EvaluationRow, RunAnalysis};
use crate::app::io::log_job::LoadedLog;
use crate::reward::RewardSource;
use crate::reward::line::LineTable;
use crate::sim::Simulator;
use crate::track::Track;
use crate::train::{Iteration, Learner};

/// Seeds of the preview's training (their means are compared).
pub const PREVIEW_SEEDS: u64 = 3;

/// What a comparison was made for: the run, the track, the reward.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    run: usize,
    track: u64,
    reward: RewardSource,
}

struct Job {
    key: Key,
    setup: RunSetup,
    evaluation: Vec<EvaluationRow>,
    line: Option<Arc<LineTable>>,
    seed: u64,
    learner: Learner,
    curve: Vec<Iteration>,
    runs: Vec<PreviewRun>,
}

/// The comparison, its job while it trains, or why it stopped.
#[derive(Default)]
pub struct LivePreview {
    job: Option<Job>,
    done: Option<(Key, PreviewComparison)>,
    failure: Option<String>,
}

/// PPO as `setup` says, paid by `key`'s reward through its host.
fn learner(
    setup: &RunSetup,
    sim: &Simulator<'_>,
    key: &Key,
    line: Option<Arc<LineTable>>,
    seed: u64,
) -> Result<Learner, String> {
    let host = crate::python::host_of(&key.reward, line).map_err(|e| e.to_string())?;
    Ok(setup.learner_settings(seed).build(sim, host))
}

impl LivePreview {
    /// Train the preview as `log`'s run was trained, paid by `reward`, and compare with its
    /// `analysis` (its training iterations and its evaluation).
    pub fn start(
        &mut self,
        log: &LoadedLog,
        analysis: &RunAnalysis,
        track: &Track,
        reward: RewardSource,
        line: Option<Arc<LineTable>>,
    ) {
        let setup = RunSetup::of(&log.run, &analysis.iterations);
        let evaluation = analysis.evaluation.clone();
        let key = Key {
            run: Rc::as_ptr(&log.run) as usize,
            track: track.geometry_digest(),
            reward,
        };
        self.failure = None;
        match learner(&setup, &setup.simulator(track), &key, line.clone(), 0) {
            Ok(learner) => {
                self.job = Some(Job {
                    key,
                    setup,
                    evaluation,
                    line,
                    seed: 0,
                    learner,
                    curve: Vec::new(),
                    runs: Vec::new(),
                })
            }
            Err(why) => self.failure = Some(why),
        }
    }

    /// Train for about `budget_secs`; true while the job goes on.
    pub fn advance(&mut self, track: &Track, budget_secs: f64) -> bool {
        let Some(job) = self.job.as_mut() else {
            return false;
        };
        let started = web_time::Instant::now();
        let iterations = job.setup.real.len().max(1);
        let sim = job.setup.simulator(track);
        loop {
            match job.learner.advance(&sim, 1) {
                Ok(Some(iteration)) => {
                    job.curve.push(iteration);
                    if job.curve.len() >= iterations {
                        let curve = std::mem::take(&mut job.curve);
                        job.runs
                            .push(finish_run(&sim, job.seed, curve, &job.learner.policy()));
                        job.seed += 1;
                        if job.seed >= PREVIEW_SEEDS {
                            let job = self.job.take().expect("checked above");
                            let comparison = compare(&job.setup.real, &job.evaluation, &job.runs);
                            self.done = Some((job.key, comparison));
                            return false;
                        }
                        match learner(&job.setup, &sim, &job.key, job.line.clone(), job.seed) {
                            Ok(learner) => job.learner = learner,
                            Err(why) => {
                                self.failure = Some(why);
                                self.job = None;
                                return false;
                            }
                        }
                    }
                }
                Ok(None) if job.learner.is_waiting() => return true,
                Ok(None) => {}
                Err(failure) => {
                    self.failure = Some(failure.to_string());
                    self.job = None;
                    return false;
                }
            }
            if started.elapsed().as_secs_f64() >= budget_secs {
                return true;
            }
        }
    }

    /// Stop the training under way.
    pub fn cancel(&mut self) {
        self.job = None;
    }

    /// The comparison, when it is for this run, track and reward.
    pub fn comparison(
        &self,
        log: &LoadedLog,
        track: &Track,
        reward: &RewardSource,
    ) -> Option<&PreviewComparison> {
        self.done.as_ref().and_then(|(key, c)| {
            (key.run == Rc::as_ptr(&log.run) as usize
                && key.track == track.geometry_digest()
                && key.reward == *reward)
                .then_some(c)
        })
    }

    /// The last comparison made, whatever it was for (the page's status).
    pub fn last(&self) -> Option<&PreviewComparison> {
        self.done.as_ref().map(|(_, c)| c)
    }

    /// (seed, iterations done, iterations per seed) while training.
    pub fn progress(&self) -> Option<(u64, usize, usize)> {
        self.job
            .as_ref()
            .map(|j| (j.seed, j.curve.len(), j.setup.real.len().max(1)))
    }

    /// Why the last job stopped short.
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }

    /// Whether the job waits on a Python host's answer.
    pub fn is_waiting(&self) -> bool {
        self.job.as_ref().is_some_and(|j| j.learner.is_waiting())
    }
}
