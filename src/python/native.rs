//! The system's CPython as a persistent worker process: one `python3` per loaded file, talking
//! JSON lines over its standard input and output ([`super::WORKER_PY`]). Each run
//! ([`RewardProgram::start`]) is its own module in that process, so a trainer's workers and its
//! report episodes never share globals, and starting one costs a module load, not a process.
//!
//! The interpreter is `python3` on the `PATH`, or `REWARD_STUDIO_PYTHON`. The time limit of a
//! call is enforced inside the worker with `SIGALRM` (a reward stuck in Python code is
//! interrupted; one stuck inside a C extension is not).

use std::cell::RefCell;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::rc::Rc;
use std::sync::Arc;

use glam::DVec2;

use super::{
    DEFAULT_TIME_LIMIT_SECS, Reply, WORKER_FILE, WORKER_PY, call_request, drop_request,
    limit_request, load_request, same_points, totals_as_breakdowns, waypoints_to_send,
};
use crate::deepracer::params::Params;
use crate::reward::{
    Breakdown, FailureKind, PythonSource, RewardFailure, RewardFunction, RewardProgram,
};

/// The environment variable that names the Python interpreter (default `python3`).
pub const PYTHON_ENV: &str = "REWARD_STUDIO_PYTHON";

/// How to run Python rewards.
#[derive(Clone, Debug, PartialEq)]
pub struct PythonOptions {
    /// The interpreter; `None`: `REWARD_STUDIO_PYTHON`, else `python3`.
    pub interpreter: Option<String>,
    /// The limit of one call (0: none).
    pub time_limit_secs: f64,
    /// Copy what the reward prints to standard error (the CLI does; the app shows it).
    pub echo_output: bool,
}

impl Default for PythonOptions {
    fn default() -> Self {
        Self {
            interpreter: None,
            time_limit_secs: DEFAULT_TIME_LIMIT_SECS,
            echo_output: false,
        }
    }
}

impl PythonOptions {
    fn interpreter(&self) -> String {
        self.interpreter
            .clone()
            .or_else(|| std::env::var(PYTHON_ENV).ok())
            .unwrap_or_else(|| "python3".to_owned())
    }
}

/// A loaded `reward_function.py`: the worker process it runs in, and the file.
#[derive(Clone)]
pub struct PythonProgram {
    worker: Rc<RefCell<Worker>>,
    source: PythonSource,
}

impl PythonProgram {
    /// Start the interpreter and load the file once, so that a file that does not load (a
    /// syntax error, a failed import, no `reward_function`) fails here, with its traceback.
    pub fn load(source: PythonSource, options: &PythonOptions) -> Result<Self, RewardFailure> {
        let worker = Rc::new(RefCell::new(Worker::spawn(options)?));
        let program = Self { worker, source };
        drop(program.start_run()?);
        Ok(program)
    }

    pub fn source(&self) -> &PythonSource {
        &self.source
    }

    /// A fresh run, as [`RewardProgram::start`] but of the concrete type (for batched calls).
    pub fn start_run(&self) -> Result<PythonRun, RewardFailure> {
        let run = {
            let mut worker = self.worker.borrow_mut();
            worker.next_run += 1;
            worker.next_run
        };
        let mut reply = self
            .worker
            .borrow_mut()
            .request(&load_request(run, &self.source))?;
        if let Some(failure) = reply.failure() {
            return Err(failure);
        }
        Ok(PythonRun {
            worker: self.worker.clone(),
            run,
            calls: 0,
            waypoints_sent: None,
        })
    }
}

impl RewardProgram for PythonProgram {
    fn start(&self) -> Result<Box<dyn RewardFunction>, RewardFailure> {
        Ok(Box::new(self.start_run()?))
    }
}

/// One request to a python3 of its own, and its reply.
pub fn request_once(text: &str, options: &PythonOptions) -> Result<Reply, RewardFailure> {
    Worker::spawn(options)?.request(text)
}

/// flake8 with the DeepRacer-on-AWS validator's flags on `source`, in a python3 of its own.
pub fn lint(
    source: &PythonSource,
    options: &PythonOptions,
) -> Result<Vec<super::LintProblem>, RewardFailure> {
    let mut reply = request_once(&super::lint_request(source), options)?;
    match reply.failure() {
        Some(failure) => Err(failure),
        None => Ok(reply.problems),
    }
}

/// `source` rewritten so that flake8 passes where a tool can do it (autoflake for unused
/// imports, autopep8 for layout), in a python3 of its own.
pub fn fix(source: &PythonSource, options: &PythonOptions) -> Result<String, RewardFailure> {
    let mut reply = request_once(&super::fix_request(source), options)?;
    match reply.failure() {
        Some(failure) => Err(failure),
        None => Ok(reply.code.unwrap_or_default()),
    }
}

/// One run of a Python reward: its module in the worker.
pub struct PythonRun {
    worker: Rc<RefCell<Worker>>,
    run: u64,
    calls: u64,
    /// The waypoints the worker holds for this run.
    waypoints_sent: Option<Arc<[DVec2]>>,
}

impl PythonRun {
    /// `reward_function(params)` for each of `params` in order, in one request: the rewards of
    /// the calls before the first failure, and that failure (with its call's params).
    pub fn totals(&mut self, params: &[&Params]) -> (Vec<f64>, Option<RewardFailure>) {
        let Some(first) = params.first() else {
            return (Vec::new(), None);
        };
        let mut rewards = Vec::with_capacity(params.len());
        // One request per stretch of params that share their waypoints (one track).
        let mut start = 0;
        let mut waypoints = first.waypoints.clone();
        for end in 1..=params.len() {
            let same = end < params.len() && same_points(&params[end].waypoints, &waypoints);
            if same {
                continue;
            }
            let (done, failure) = self.request_stretch(&params[start..end], &waypoints);
            rewards.extend(done);
            if let Some(failure) = failure {
                let failure = match params.get(rewards.len()) {
                    Some(failed) => failure.at_call(failed),
                    None => failure,
                };
                return (rewards, Some(failure));
            }
            if end < params.len() {
                start = end;
                waypoints = params[end].waypoints.clone();
            }
        }
        (rewards, None)
    }

    fn request_stretch(
        &mut self,
        params: &[&Params],
        waypoints: &Arc<[DVec2]>,
    ) -> (Vec<f64>, Option<RewardFailure>) {
        let send = waypoints_to_send(&mut self.waypoints_sent, waypoints);
        let request = call_request(self.run, params, send);
        let mut worker = self.worker.borrow_mut();
        let mut reply = match worker.request(&request) {
            Ok(reply) => reply,
            Err(failure) => return (Vec::new(), Some(failure)),
        };
        if worker.echo_output && !reply.output.is_empty() {
            eprint!("{}", reply.output);
        }
        self.calls += reply.rewards.len() as u64;
        let failure = reply.failure();
        (std::mem::take(&mut reply.rewards), failure)
    }
}

impl RewardFunction for PythonRun {
    fn call_many(&mut self, params: &[&Params]) -> (Vec<Breakdown>, Option<RewardFailure>) {
        let first_call = self.calls;
        let (totals, failure) = self.totals(params);
        (totals_as_breakdowns(&totals, first_call), failure)
    }

    fn call(&mut self, params: &Params) -> Result<Breakdown, RewardFailure> {
        let (mut rewards, failure) = self.call_many(&[params]);
        match (rewards.pop(), failure) {
            (_, Some(failure)) => Err(failure),
            (Some(breakdown), None) => Ok(breakdown),
            (None, None) => Err(RewardFailure::new(
                FailureKind::Runtime,
                "the Python worker returned no reward",
            )
            .at_call(params)),
        }
    }

    fn prefers_batches(&self) -> bool {
        true
    }

    fn fork(&self) -> Option<Box<dyn RewardFunction>> {
        None
    }
}

impl Drop for PythonRun {
    fn drop(&mut self) {
        // Fire and forget: the worker answers nothing, and a dead worker needs no drop.
        let _ = self.worker.borrow_mut().send(&drop_request(self.run));
    }
}

/// The `python3` process.
struct Worker {
    child: Child,
    stdin: BufWriter<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    next_run: u64,
    echo_output: bool,
    /// Set once the process is gone: every later request fails with it.
    gone: Option<RewardFailure>,
}

impl Worker {
    fn spawn(options: &PythonOptions) -> Result<Self, RewardFailure> {
        let interpreter = options.interpreter();
        let bootstrap = format!(
            "import sys; exec(compile(sys.argv[1], {WORKER_FILE:?}, 'exec'), {{'__name__': '__main__'}})"
        );
        let mut child = Command::new(&interpreter)
            .arg("-c")
            .arg(bootstrap)
            .arg(WORKER_PY)
            .env("PYTHONUTF8", "1")
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                RewardFailure::new(
                    FailureKind::Runtime,
                    format!(
                        "could not start {interpreter} ({e}): Python rewards need Python 3 \
                         (set {PYTHON_ENV} to its path)"
                    ),
                )
            })?;
        let stdin = BufWriter::new(child.stdin.take().expect("piped above"));
        let stdout = BufReader::new(child.stdout.take().expect("piped above"));
        let mut worker = Self {
            child,
            stdin,
            stdout,
            next_run: 0,
            echo_output: options.echo_output,
            gone: None,
        };
        worker.send(&limit_request(options.time_limit_secs.max(0.0)))?;
        Ok(worker)
    }

    /// Write one request line.
    fn send(&mut self, line: &str) -> Result<(), RewardFailure> {
        if let Some(gone) = &self.gone {
            return Err(gone.clone());
        }
        let written = self
            .stdin
            .write_all(line.as_bytes())
            .and_then(|()| self.stdin.write_all(b"\n"))
            .and_then(|()| self.stdin.flush());
        written.map_err(|e| self.lost(&format!("could not write to it: {e}")))
    }

    /// Write one request and read its reply.
    fn request(&mut self, line: &str) -> Result<Reply, RewardFailure> {
        self.send(line)?;
        let mut reply = String::new();
        match self.stdout.read_line(&mut reply) {
            Ok(0) => Err(self.lost("it exited")),
            Ok(_) => Reply::parse(reply.trim_end()),
            Err(e) => Err(self.lost(&format!("could not read from it: {e}"))),
        }
    }

    /// The process is gone (or unusable): remember why.
    fn lost(&mut self, what: &str) -> RewardFailure {
        let status = match self.child.try_wait() {
            Ok(Some(status)) => format!(" ({status})"),
            _ => String::new(),
        };
        let failure = RewardFailure::new(
            FailureKind::Runtime,
            format!("the Python worker process failed: {what}{status}"),
        );
        self.gone = Some(failure.clone());
        failure
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
