//! [`RewardHost`]: rewards computed in batches, possibly later — what a trainer or the app
//! uses when the reward lives elsewhere (a Python worker; in the browser one that answers a
//! few frames later).
//!
//! Where the trajectory does not depend on the reward (pure pursuit, a replay, a policy's
//! rollout) an episode is driven first with a [`Recorder`] standing in for the reward, and
//! the params of its calls go to the host as one batch: one request per run instead of one per
//! step. The host keeps each run's state (its module) between batches, so a run's calls may
//! arrive over several batches, always in step order. [`SyncHost`] answers at once from any
//! [`RewardProgram`] (a design, a Python file in a native worker), and lends a design's engine
//! out to be called in step ([`RewardHost::inline`]): the same calls in the same order, without
//! keeping the params.
//!
//! ```
//! use reward_studio::reward::host::{Calls, RewardHost, SyncHost};
//! use reward_studio::{deepracer::params::{BasePose, ParamsBuilder}, reward::presets, track::catalog};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let params = ParamsBuilder::new(&track, 0.0).params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
//! let mut host = SyncHost::new(presets::preset("centerline").unwrap());
//! let run = host.open_run();
//! let ticket = host.submit(vec![Calls { run, params: vec![params.clone(), params] }]);
//! let scored = host.poll(ticket).unwrap();
//! assert_eq!(scored.rewards[0].len(), 2);
//! assert!(scored.failure.is_none());
//! ```

use std::collections::HashMap;
use std::rc::Rc;

use crate::deepracer::params::Params;
use crate::reward::{Breakdown, Design, RewardFailure, RewardFunction, RewardProgram};

/// A run (one worker's module) in a host.
pub type RunId = u64;

/// A submitted batch, to poll for.
pub type Ticket = u64;

/// Calls of one run, in step order.
#[derive(Clone, Debug, PartialEq)]
pub struct Calls {
    pub run: RunId,
    pub params: Vec<Params>,
}

/// The answer to a batch: for each [`Calls`], in order, the rewards of its calls — all of
/// them, or those before the failure. A failure ends that run; the later [`Calls`] of the
/// batch may be unanswered (empty).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scored {
    pub rewards: Vec<Vec<Breakdown>>,
    /// Which [`Calls`] failed, and why (with the failed call's params).
    pub failure: Option<(usize, RewardFailure)>,
}

impl Scored {
    /// The failure, if any, else the rewards.
    pub fn into_result(self) -> Result<Vec<Vec<Breakdown>>, RewardFailure> {
        match self.failure {
            Some((_, failure)) => Err(failure),
            None => Ok(self.rewards),
        }
    }
}

/// Rewards by the batch.
pub trait RewardHost {
    /// A new run (a freshly loaded module). A run that cannot load fails its first batch.
    fn open_run(&mut self) -> RunId;

    /// The run is no longer needed.
    fn close_run(&mut self, run: RunId);

    /// Score `batch`; the answer comes from [`RewardHost::poll`].
    fn submit(&mut self, batch: Vec<Calls>) -> Ticket;

    /// The answer, once there is one (at once for a [`SyncHost`]).
    fn poll(&mut self, ticket: Ticket) -> Option<Scored>;

    /// The run itself, when it is cheap to call in step as the episode is driven (a design's
    /// engine): no recording, no batch. `None`: record the calls and submit them.
    fn inline(&mut self, run: RunId) -> Option<&mut dyn RewardFunction> {
        let _ = run;
        None
    }
}

/// A host that answers on submission, from any [`RewardProgram`].
pub struct SyncHost {
    program: Rc<dyn RewardProgram>,
    runs: HashMap<RunId, Result<Box<dyn RewardFunction>, RewardFailure>>,
    answers: HashMap<Ticket, Scored>,
    next_run: RunId,
    next_ticket: Ticket,
}

impl SyncHost {
    pub fn new(program: impl Into<Rc<dyn RewardProgram>>) -> Self {
        Self {
            program: program.into(),
            runs: HashMap::new(),
            answers: HashMap::new(),
            next_run: 0,
            next_ticket: 0,
        }
    }
}

impl RewardHost for SyncHost {
    fn open_run(&mut self) -> RunId {
        self.next_run += 1;
        self.runs.insert(self.next_run, self.program.start());
        self.next_run
    }

    fn close_run(&mut self, run: RunId) {
        self.runs.remove(&run);
    }

    fn submit(&mut self, batch: Vec<Calls>) -> Ticket {
        let mut scored = Scored::default();
        for (k, calls) in batch.iter().enumerate() {
            let outcome = match self.runs.get_mut(&calls.run) {
                Some(Ok(reward)) => {
                    let params: Vec<&Params> = calls.params.iter().collect();
                    reward.call_many(&params)
                }
                Some(Err(failure)) => (Vec::new(), Some(failure.clone())),
                None => (
                    Vec::new(),
                    Some(RewardFailure::new(
                        crate::reward::FailureKind::Runtime,
                        format!("run {} is not open", calls.run),
                    )),
                ),
            };
            scored.rewards.push(outcome.0);
            if let Some(failure) = outcome.1 {
                scored.failure = Some((k, failure));
                break;
            }
        }
        self.next_ticket += 1;
        self.answers.insert(self.next_ticket, scored);
        self.next_ticket
    }

    fn poll(&mut self, ticket: Ticket) -> Option<Scored> {
        self.answers.remove(&ticket)
    }

    fn inline(&mut self, run: RunId) -> Option<&mut dyn RewardFunction> {
        match self.runs.get_mut(&run) {
            Some(Ok(reward)) if !reward.prefers_batches() => Some(reward.as_mut()),
            _ => None,
        }
    }
}

/// A program (a design, a loaded Python file) where a host is wanted.
impl From<Rc<dyn RewardProgram>> for Box<dyn RewardHost> {
    fn from(program: Rc<dyn RewardProgram>) -> Self {
        Box::new(SyncHost::new(program))
    }
}

/// A design where a host is wanted.
impl From<Design> for Box<dyn RewardHost> {
    fn from(design: Design) -> Self {
        Box::new(SyncHost::new(design))
    }
}

/// Stands in for the reward while an episode is driven: keeps each call's params (to send to
/// a host) and answers 0, which no one reads — the host's rewards replace it.
#[derive(Debug, Default)]
pub struct Recorder {
    pub params: Vec<Params>,
}

impl RewardFunction for Recorder {
    fn call(&mut self, params: &Params) -> Result<Breakdown, RewardFailure> {
        self.params.push(params.clone());
        Ok(Breakdown::total_only(0.0, self.params.len() as u64 - 1))
    }

    fn fork(&self) -> Option<Box<dyn RewardFunction>> {
        None
    }
}
