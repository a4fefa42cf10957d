//! [`RewardFunction`]: whatever answers `reward_function(params)` during a run — a design's
//! [`RewardEngine`] or a user's own Python module — and the [`RewardFailure`] that stops a run.
//!
//! A run is one DeepRacer worker process: the function is loaded once, called once per step in
//! step order, and keeps its state (a module's globals, the engine's history) for the whole
//! run. A [`RewardProgram`] (a design, a loaded Python file) starts as many independent runs
//! as a caller needs: a trainer's workers, its report episodes, a comparison. DeepRacer fails the whole job when the
//! function raises or returns something `float()` refuses, NaN, ±inf or |r| > 1e5
//! (DEEPRACER.md §6); so does a run here: the call returns the [`RewardFailure`], the run stops
//! at that step and nothing is turned into 0.
//!
//! ```
//! use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, track::catalog};
//! use reward_studio::reward::{RewardFunction, RewardProgram, presets};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let params = ParamsBuilder::new(&track, 0.0).params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
//! let design = presets::preset("centerline").unwrap();
//! let mut run = design.start().unwrap(); // a RewardProgram: one fresh engine per run
//! assert_eq!(run.call(&params).unwrap().total, 1.0);
//! ```

use std::fmt;
use std::rc::Rc;

use serde::{Deserialize, Serialize};

use std::sync::Arc;

use crate::deepracer::params::Params;
use crate::raceline::{CarLimits, RacelineError};
use crate::reward::Design;
use crate::reward::engine::{Breakdown, REWARD_LIMIT, RewardEngine};
use crate::reward::line::LineTable;
use crate::track::Track;

/// `reward_function(params)` with the state of one run.
pub trait RewardFunction {
    /// One call, the next step of the run. An `Err` ends the run: DeepRacer would fail the job.
    fn call(&mut self, params: &Params) -> Result<Breakdown, RewardFailure>;

    /// The calls of `params` in order: the rewards before the first failure, and that failure
    /// with its call's params. (A Python run overrides it to send them in one request.)
    fn call_many(&mut self, params: &[&Params]) -> (Vec<Breakdown>, Option<RewardFailure>) {
        let mut rewards = Vec::with_capacity(params.len());
        for p in params {
            match self.call(p) {
                Ok(breakdown) => rewards.push(breakdown),
                Err(failure) => return (rewards, Some(failure.at_call(p))),
            }
        }
        (rewards, None)
    }

    /// True when a call costs a round trip (a Python worker), so that calls are better sent
    /// in batches ([`crate::reward::host`]) than one by one as the episode is driven.
    fn prefers_batches(&self) -> bool {
        false
    }

    /// A copy of the current state to look ahead with (what the greedy driver needs), or
    /// `None` when the state cannot be copied (a running Python module).
    fn fork(&self) -> Option<Box<dyn RewardFunction>>;
}

impl RewardFunction for RewardEngine {
    fn call(&mut self, params: &Params) -> Result<Breakdown, RewardFailure> {
        Ok(self.reward(params))
    }

    fn fork(&self) -> Option<Box<dyn RewardFunction>> {
        Some(Box::new(self.clone()))
    }
}

/// A loaded reward that starts runs: each [`RewardProgram::start`] is a new worker process's
/// module, sharing no state with the others.
pub trait RewardProgram {
    /// A fresh run. Fails when the program cannot load (a Python file that does not import).
    fn start(&self) -> Result<Box<dyn RewardFunction>, RewardFailure>;
}

impl RewardProgram for Design {
    fn start(&self) -> Result<Box<dyn RewardFunction>, RewardFailure> {
        Ok(Box::new(RewardEngine::new(self.clone())))
    }
}

/// A design where a shared program is wanted (`Trainer::new(&sim, design, …)`).
impl From<Design> for Rc<dyn RewardProgram> {
    fn from(design: Design) -> Self {
        Rc::new(design)
    }
}

/// Why the reward function stopped a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The file did not load: a syntax error, an import that failed, no `reward_function`.
    Load,
    /// `reward_function` raised.
    Raised,
    /// It returned something `float()` refuses (None, a list, a string that is not a number).
    NotANumber,
    /// It returned NaN or ±inf.
    NotFinite,
    /// It returned a number beyond ±1e5.
    OutOfRange,
    /// A call ran past the time limit and was stopped.
    TimedOut,
    /// The Python runtime itself went away or cannot run this file here.
    Runtime,
}

impl FailureKind {
    pub fn label(self) -> &'static str {
        match self {
            Self::Load => "did not load",
            Self::Raised => "raised an exception",
            Self::NotANumber => "returned a non-number",
            Self::NotFinite => "returned NaN or infinity",
            Self::OutOfRange => "returned a value beyond ±1e5",
            Self::TimedOut => "ran past the time limit",
            Self::Runtime => "could not run",
        }
    }
}

/// A call that failed, as DeepRacer's job log would report it, with the call's `params` once
/// the caller that made it has attached them ([`RewardFailure::at_call`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RewardFailure {
    pub kind: FailureKind,
    /// One line: `ZeroDivisionError: division by zero`, `returned nan`, ….
    pub message: String,
    /// The Python traceback as Python prints it ("" when there is none).
    #[serde(default)]
    pub traceback: String,
    /// The line of the reward file the failure points at (its innermost frame in the file).
    pub line: Option<u32>,
    /// What the reward function printed during the failed call (its last lines).
    pub output: String,
    /// The failed call's params.
    pub params: Option<Box<Params>>,
}

impl RewardFailure {
    pub fn new(kind: FailureKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
            traceback: String::new(),
            line: None,
            output: String::new(),
            params: None,
        }
    }

    /// The failure of the call with these params.
    pub fn at_call(mut self, params: &Params) -> Self {
        self.params = Some(Box::new(params.clone()));
        self
    }

    /// The `steps` of the failed call, when known.
    pub fn steps(&self) -> Option<f64> {
        self.params.as_ref().map(|p| p.steps)
    }
}

impl fmt::Display for RewardFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the reward function {}", self.kind.label())?;
        if let Some(line) = self.line {
            write!(f, " at line {line}")?;
        }
        if let Some(steps) = self.steps() {
            write!(f, " on the call with steps = {steps}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for RewardFailure {}

/// What DeepRacer accepts of a value `float()` gave: a finite number within ±1e5.
///
/// ```
/// use reward_studio::reward::function::{FailureKind, check_returned};
/// assert_eq!(check_returned(1e5), Ok(1e5));
/// assert_eq!(check_returned(f64::NAN).unwrap_err().kind, FailureKind::NotFinite);
/// assert_eq!(check_returned(-1.5e5).unwrap_err().kind, FailureKind::OutOfRange);
/// ```
pub fn check_returned(value: f64) -> Result<f64, RewardFailure> {
    if !value.is_finite() {
        Err(RewardFailure::new(
            FailureKind::NotFinite,
            format!("reward_function returned {}", python_repr(value)),
        ))
    } else if value.abs() > REWARD_LIMIT {
        Err(RewardFailure::new(
            FailureKind::OutOfRange,
            format!("reward_function returned {value:e}, beyond ±1e5"),
        ))
    } else {
        Ok(value)
    }
}

/// How Python prints a non-finite float.
fn python_repr(value: f64) -> &'static str {
    if value.is_nan() {
        "nan"
    } else if value > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}
/// A design with the racing line its line terms measure against: the program of a run on one
/// track (every run shares the line).
#[derive(Clone, Debug)]
pub struct DesignOnTrack {
    pub design: Design,
    /// `None` when no line term is on.
    pub line: Option<Arc<LineTable>>,
}

impl DesignOnTrack {
    /// `design` on `track`: the line found only when a line term is on.
    pub fn new(design: Design, track: &Track, limits: &CarLimits) -> Result<Self, RacelineError> {
        let line = if design.uses_line() {
            Some(Arc::new(LineTable::for_track(track, &design.line, limits)?))
        } else {
            None
        };
        Ok(Self { design, line })
    }

    pub fn engine(&self) -> RewardEngine {
        RewardEngine::with_line(self.design.clone(), self.line.clone())
    }
}

impl RewardProgram for DesignOnTrack {
    fn start(&self) -> Result<Box<dyn RewardFunction>, RewardFailure> {
        Ok(Box::new(self.engine()))
    }
}
