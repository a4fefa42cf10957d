//! A Python file's host in the desktop app: its python3 worker driven from a thread of its own,
//! so that no frame waits on a reward. Batches go to the thread and their answers come back
//! for [`RewardHost::poll`] in a later frame, as the browser's worker answers; the thread wakes
//! the UI when an answer is there ([`super::on_answer`]). The worker's deadlines
//! (`native.rs`) bound every batch; a host dropped while its thread works stops the worker at
//! once ([`super::native::StopSignal`]).

use std::collections::HashMap;
use std::sync::mpsc;

use super::native::{PythonOptions, PythonProgram, StopSignal};
use crate::reward::PythonSource;
use crate::reward::host::{Calls, RewardHost, RunId, Scored, SyncHost, Ticket};

/// What the UI asks of the thread.
enum Job {
    Open(RunId),
    Close(RunId),
    Submit(Ticket, Vec<Calls>),
}

/// The runs of one Python file, in a python3 driven by a thread of its own.
pub struct ThreadHost {
    jobs: mpsc::Sender<Job>,
    answers: mpsc::Receiver<(Ticket, Scored)>,
    ready: HashMap<Ticket, Scored>,
    stop: StopSignal,
    next_run: RunId,
    next_ticket: Ticket,
}

impl ThreadHost {
    /// Start the thread, which starts python3 and loads `source` (a file that does not load
    /// fails its first batch).
    pub fn new(source: &PythonSource, options: &PythonOptions) -> Self {
        let (jobs, inbox) = mpsc::channel();
        let (outbox, answers) = mpsc::channel();
        let stop = StopSignal::default();
        let options = PythonOptions {
            stop: stop.clone(),
            ..options.clone()
        };
        let source = source.clone();
        let started = std::thread::Builder::new()
            .name(format!("python {}", source.short_name()))
            .spawn(move || serve(&source, &options, &inbox, &outbox));
        if let Err(e) = started {
            log::warn!("could not start the Python thread: {e}");
        }
        Self {
            jobs,
            answers,
            ready: HashMap::new(),
            stop,
            next_run: 0,
            next_ticket: 0,
        }
    }
}

/// The thread: a [`SyncHost`] of the loaded file, its runs named by the UI's ids.
fn serve(
    source: &PythonSource,
    options: &PythonOptions,
    inbox: &mpsc::Receiver<Job>,
    outbox: &mpsc::Sender<(Ticket, Scored)>,
) {
    let mut host = PythonProgram::load(source.clone(), options).map(|program| {
        let program: std::rc::Rc<dyn crate::reward::RewardProgram> = std::rc::Rc::new(program);
        SyncHost::new(program)
    });
    let mut runs: HashMap<RunId, RunId> = HashMap::new();
    for job in inbox {
        match (job, &mut host) {
            (Job::Open(run), Ok(host)) => {
                runs.insert(run, host.open_run());
            }
            (Job::Open(_), Err(_)) => {}
            (Job::Close(run), Ok(host)) => {
                if let Some(own) = runs.remove(&run) {
                    host.close_run(own);
                }
            }
            (Job::Close(_), Err(_)) => {}
            (Job::Submit(ticket, batch), host) => {
                let scored = match host {
                    Ok(host) => {
                        let batch = batch
                            .into_iter()
                            .map(|calls| Calls {
                                // A run the thread does not know fails in the host.
                                run: runs.get(&calls.run).copied().unwrap_or(RunId::MAX),
                                params: calls.params,
                            })
                            .collect();
                        let ticket = host.submit(batch);
                        host.poll(ticket).unwrap_or_default()
                    }
                    Err(failure) => Scored {
                        rewards: vec![Vec::new()],
                        failure: Some((0, failure.clone())),
                    },
                };
                if outbox.send((ticket, scored)).is_err() {
                    return;
                }
                super::wake();
            }
        }
    }
}

impl RewardHost for ThreadHost {
    fn open_run(&mut self) -> RunId {
        self.next_run += 1;
        let _ = self.jobs.send(Job::Open(self.next_run));
        self.next_run
    }

    fn close_run(&mut self, run: RunId) {
        let _ = self.jobs.send(Job::Close(run));
    }

    fn submit(&mut self, batch: Vec<Calls>) -> Ticket {
        self.next_ticket += 1;
        if self
            .jobs
            .send(Job::Submit(self.next_ticket, batch))
            .is_err()
        {
            let failure = crate::reward::RewardFailure::new(
                crate::reward::FailureKind::Runtime,
                "the Python thread is gone",
            );
            self.ready.insert(
                self.next_ticket,
                Scored {
                    rewards: vec![Vec::new()],
                    failure: Some((0, failure)),
                },
            );
        }
        self.next_ticket
    }

    fn poll(&mut self, ticket: Ticket) -> Option<Scored> {
        while let Ok((answered, scored)) = self.answers.try_recv() {
            self.ready.insert(answered, scored);
        }
        self.ready.remove(&ticket)
    }
}

impl Drop for ThreadHost {
    fn drop(&mut self) {
        // The thread ends when it reads the closed channel; a batch it is in stops now.
        self.stop.set();
    }
}
