//! The loaded run's analysis, kept for the run, the track and the design it was made with, and
//! made again — a few thousand rows a frame — when any of them changes: the learning curve's
//! re-scored reward follows the sliders.

use std::rc::Rc;
use std::sync::Arc;

use crate::analysis::run::{Analyzer, RunAnalysis};
use crate::app::io::log_job::LoadedLog;
use crate::reward::line::{DesignOnTrack, LineTable};
use crate::reward::{Design, RewardProgram};
use crate::track::Track;

/// Rows analysed in one piece (a frame does pieces until its work budget is spent): a few
/// milliseconds in the browser.
pub const ROWS_PER_FRAME: usize = 1000;

/// What an analysis was made for.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    /// The run (its allocation: a new run is a new one).
    run: usize,
    track: u64,
    /// The design that re-scores, `None` while a Python file is the reward (the app re-scores
    /// by designs; `reward-studio analyze --python` re-scores by a file).
    design: Option<Design>,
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
        design: Option<&Design>,
        line: Option<Arc<LineTable>>,
    ) {
        let Some(log) = log else {
            *self = Self::default();
            return;
        };
        let key = Key {
            run: Rc::as_ptr(&log.run) as usize,
            track: track.geometry_digest(),
            design: design.cloned(),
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
        let program = key
            .design
            .clone()
            .map(|design| Rc::new(DesignOnTrack { design, line }) as Rc<dyn RewardProgram>);
        let analyzer = Analyzer::new(&log.run, track, program);
        self.job = Some((key, analyzer));
    }

    /// Analyse up to `rows` more; true while the job goes on.
    pub fn advance(&mut self, log: Option<&LoadedLog>, track: &Track, rows: usize) -> bool {
        let (Some(log), Some((_, analyzer))) = (log, self.job.as_mut()) else {
            return false;
        };
        if !analyzer.advance(&log.run, track, rows) {
            return true;
        }
        let (key, analyzer) = self.job.take().expect("checked above");
        self.done = Some((key, analyzer.finish(&log.run)));
        false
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

    /// Whether the finished analysis re-scored by a design.
    pub fn rescored(&self) -> bool {
        self.done.as_ref().is_some_and(|(k, _)| k.design.is_some())
    }
}
