//! The loaded run's analysis, kept for the run, the track and the reward (the design or the
//! Python file) it was made with, and made again — a thousand rows at a time — when any of them
//! changes: the learning curve's re-scored reward follows the sliders.

use std::rc::Rc;
use std::sync::Arc;

use crate::analysis::run::{Analyzer, RunAnalysis};
use crate::app::io::log_job::LoadedLog;
use crate::reward::RewardSource;
use crate::reward::line::LineTable;
use crate::track::Track;

/// Rows analysed in one piece (a frame does pieces until its work budget is spent): a few
/// milliseconds in the browser.
pub const ROWS_PER_FRAME: usize = 1000;

/// Rows in one batch to a Python host: it answers a frame or more later, so batches are
/// large (a few hundred milliseconds of calls in the worker, within its time limit).
pub const ROWS_PER_PYTHON_BATCH: usize = 20_000;

/// What an analysis was made for.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    /// The run (its allocation: a new run is a new one).
    run: usize,
    track: u64,
    /// The reward that re-scores: the design, or the Python file in use.
    reward: RewardSource,
}

#[derive(Default)]
pub struct RunAnalysisCache {
    /// The last finished analysis and what it was made for.
    done: Option<(Key, RunAnalysis)>,
    job: Option<(Key, Analyzer)>,
}

impl RunAnalysisCache {
    /// Start analysing again when the run, the track or the design is not the one the
    /// analysis (or the job under way) is for; forget it all without a run.
    pub fn sync(
        &mut self,
        log: Option<&LoadedLog>,
        track: &Track,
        reward: RewardSource,
        line: Option<Arc<LineTable>>,
    ) {
        let Some(log) = log else {
            *self = Self::default();
            return;
        };
        let key = Key {
            run: Rc::as_ptr(&log.run) as usize,
            track: track.geometry_digest(),
            reward,
        };
        if self.done.as_ref().is_some_and(|(k, _)| *k == key)
            || self.job.as_ref().is_some_and(|(k, _)| *k == key)
        {
            return;
        }
        // Another run's analysis is not shown while this one's is made; the same run's is.
        if self.done.as_ref().is_some_and(|(k, _)| k.run != key.run) {
            self.done = None;
        }
        // A file that does not load fails the host's first batch, which the analysis reports;
        // a host that cannot start at all re-scores nothing.
        let host = crate::python::host_of(&key.reward, line).ok();
        let analyzer = Analyzer::new(&log.run, track, host);
        self.job = Some((key, analyzer));
    }

    /// Analyse up to `rows` more (a Python host's batches are [`ROWS_PER_PYTHON_BATCH`]);
    /// true while the job goes on.
    pub fn advance(&mut self, log: Option<&LoadedLog>, track: &Track, rows: usize) -> bool {
        let (Some(log), Some((key, analyzer))) = (log, self.job.as_mut()) else {
            return false;
        };
        let rows = match key.reward {
            RewardSource::Python(_) => ROWS_PER_PYTHON_BATCH,
            RewardSource::Design(_) => rows,
        };
        if !analyzer.advance(&log.run, track, rows) {
            return true;
        }
        let (key, analyzer) = self.job.take().expect("checked above");
        self.done = Some((key, analyzer.finish(&log.run)));
        false
    }

    /// Stop the analysis under way (the last finished one stays; the next change of the run,
    /// the track or the reward starts one again).
    pub fn cancel(&mut self) -> bool {
        self.job.take().is_some()
    }

    /// The analysis to show: the last finished one (while a newer one is made, the older).
    pub fn analysis(&self) -> Option<&RunAnalysis> {
        self.done.as_ref().map(|(_, a)| a)
    }

    /// The share of the run's rows analysed by the job under way, when there is one.
    pub fn progress(&self, log: Option<&LoadedLog>) -> Option<f32> {
        let (_, analyzer) = self.job.as_ref()?;
        let total = log.map_or(0, |l| l.rows().len()).max(1);
        Some((analyzer.rows_done() as f32 / total as f32).min(1.0))
    }

    /// What re-scored the finished analysis (the design's name or the Python file's).
    pub fn rescored_by(&self) -> Option<&str> {
        self.done.as_ref().map(|(k, _)| k.reward.name())
    }

    /// Whether the job under way waits for a Python host's answer.
    pub fn is_waiting(&self) -> bool {
        self.job.as_ref().is_some_and(|(_, a)| a.is_waiting())
    }
}
