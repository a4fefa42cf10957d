//! The live episode paid by the user's Python reward: the file's host (a python3 worker
//! natively, Pyodide in the browser) and the episode while its calls are being scored.
//!
//! The episode is driven with a [`Recorder`] (the reward never steers pure pursuit, a replay
//! or a policy), shown at once without rewards, and paid when the host answers: at once
//! natively, a few frames later in the browser.

use crate::reward::host::{Calls, Recorder, RewardHost, RunId, Ticket};
use crate::reward::{PythonSource, RewardFailure};
use crate::sim::Episode;

/// The Python reward in use and what it is scoring.
pub struct LivePython {
    pub source: PythonSource,
    /// The file's host, or why the file did not load.
    host: Result<Box<dyn RewardHost>, RewardFailure>,
    pending: Option<Pending>,
    /// How long the last episode took from its calls' submission to its rewards (ms).
    pub last_scoring_ms: Option<f64>,
}

/// The live episode's calls with the host.
struct Pending {
    ticket: Ticket,
    run: RunId,
    /// The episode as driven, with the recorder's placeholder rewards.
    recorded: Episode,
    submitted: web_time::Instant,
}

impl LivePython {
    pub fn load(source: &PythonSource) -> Self {
        Self {
            source: source.clone(),
            host: crate::python::host_for(source),
            pending: None,
            last_scoring_ms: None,
        }
    }

    /// Why the file did not load, if it did not.
    pub fn load_failure(&self) -> Option<&RewardFailure> {
        self.host.as_ref().err()
    }

    /// True while the live episode's calls are with the host.
    pub fn is_scoring(&self) -> bool {
        self.pending.is_some()
    }

    /// Send the calls of `recorded` (driven with `recorder`) to a fresh run; the episode to
    /// show now: paid when the host answered at once (natively), else the same steps without
    /// rewards until [`Self::poll`] has them (a file that did not load shows its failure on
    /// the first call).
    pub fn score(&mut self, recorded: Episode, recorder: Recorder) -> Episode {
        self.cancel();
        let unpaid = without_rewards(&recorded);
        match &mut self.host {
            Ok(host) => {
                let run = host.open_run();
                let ticket = host.submit(vec![Calls {
                    run,
                    params: recorder.params,
                }]);
                self.pending = Some(Pending {
                    ticket,
                    run,
                    recorded,
                    submitted: web_time::Instant::now(),
                });
                self.poll().unwrap_or(unpaid)
            }
            Err(failure) => recorded.paid(Vec::new(), Some(failure.clone())),
        }
    }

    /// The live episode, paid, once the host has answered.
    pub fn poll(&mut self) -> Option<Episode> {
        let host = self.host.as_mut().ok()?;
        let pending = self.pending.as_ref()?;
        let scored = host.poll(pending.ticket)?;
        let pending = self.pending.take()?;
        host.close_run(pending.run);
        self.last_scoring_ms = Some(pending.submitted.elapsed().as_secs_f64() * 1e3);
        let failure = scored.failure.map(|(_, f)| f);
        let rewards = scored.rewards.into_iter().next().unwrap_or_default();
        Some(pending.recorded.paid(rewards, failure))
    }

    /// Forget the episode being scored (a newer one replaces it).
    fn cancel(&mut self) {
        if let (Some(pending), Ok(host)) = (self.pending.take(), &mut self.host) {
            host.close_run(pending.run);
        }
    }
}

/// The episode with no reward on any step: what the plots show while it is scored.
fn without_rewards(episode: &Episode) -> Episode {
    let mut out = episode.clone();
    for step in &mut out.steps {
        step.reward = None;
    }
    out
}
