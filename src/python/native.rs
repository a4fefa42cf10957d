//! The system's CPython as a persistent worker process: one `python3` per loaded file, talking
//! JSON lines over its standard input and output ([`super::WORKER_PY`]). Each run
//! ([`RewardProgram::start`]) is its own module in that process, so a trainer's workers and its
//! report episodes never share globals, and starting one costs a module load, not a process.
//!
//! The interpreter is `python3` on the `PATH`, or `REWARD_STUDIO_PYTHON` (resolved once to the
//! executable it runs, so that a shim such as pyenv's works without the environment). It runs
//! isolated (`-I`: no `PYTHON*` variables, no user site-packages, not the current folder on
//! `sys.path`), in a scratch folder of its own that is also its `HOME` and `TMPDIR`, with an
//! environment reduced to the locale and the search paths: no credentials, no tokens.
//!
//! Limits: inside the worker, `SIGALRM` interrupts a call that runs past the time limit with a
//! traceback. The reward can catch or cancel that, so the parent holds its own wall-clock
//! deadlines, which the reward cannot touch: a call that stays silent past the limit plus
//! [`CALL_SLACK_SECS`] (the worker reports between calls), and a batch that runs past
//! [`PythonOptions::batch_limit_secs`], have the worker's whole process group killed; the
//! program starts a fresh worker for its next run.

use std::cell::RefCell;
use std::io::{BufRead, BufReader, BufWriter, Read as _, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::rc::Rc;
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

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

/// How long past the time limit a silent call runs before the parent kills its worker: the
/// worker's own alarm comes first, and its answer needs a moment.
pub const CALL_SLACK_SECS: f64 = 1.0;

/// The default of [`PythonOptions::batch_base_secs`].
pub const DEFAULT_BATCH_BASE_SECS: f64 = 5.0;

/// The default of [`PythonOptions::batch_secs_per_call`]: a DeepRacer step is 1/15 s of sim
/// time for the camera, the policy and the reward together, so a reward that needs 20 ms a
/// call on average cannot train anyway.
pub const DEFAULT_BATCH_SECS_PER_CALL: f64 = 0.02;

/// The deadline of a check or a fix (flake8's start, the validator's eight tests of 5 s).
pub const TOOL_LIMIT_SECS: f64 = 90.0;

/// The longest line the worker may answer (a batch's rewards and its printed output are far
/// less): a longer one is the worker's failure, not an allocation.
pub const MAX_REPLY_BYTES: u64 = 64 << 20;

/// How to run Python rewards.
#[derive(Clone, Debug, PartialEq)]
pub struct PythonOptions {
    /// The interpreter; `None`: `REWARD_STUDIO_PYTHON`, else `python3`.
    pub interpreter: Option<String>,
    /// The limit of one call, and of loading the file (0: no limit at all, not even the
    /// batch's).
    pub time_limit_secs: f64,
    /// A batch of n calls may take `batch_base_secs + n × batch_secs_per_call` in all.
    pub batch_base_secs: f64,
    pub batch_secs_per_call: f64,
    /// Copy what the reward prints to standard error (the CLI does; the app shows it).
    pub echo_output: bool,
    /// Set when the reward is no longer wanted: the request under way stops its worker.
    pub stop: StopSignal,
}

/// Set from any thread to stop a worker's requests (the app's host of the file is gone).
#[derive(Clone, Debug, Default)]
pub struct StopSignal(Arc<std::sync::atomic::AtomicBool>);

impl StopSignal {
    pub fn set(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    pub fn is_set(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Options are equal when they stop together.
impl PartialEq for StopSignal {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// How often a request waiting on the worker looks at its [`StopSignal`].
const STOP_POLL: Duration = Duration::from_millis(100);

impl Default for PythonOptions {
    fn default() -> Self {
        Self {
            interpreter: None,
            time_limit_secs: DEFAULT_TIME_LIMIT_SECS,
            batch_base_secs: DEFAULT_BATCH_BASE_SECS,
            batch_secs_per_call: DEFAULT_BATCH_SECS_PER_CALL,
            echo_output: false,
            stop: StopSignal::default(),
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

    /// The wall-clock limit of a batch of `calls` calls (`None`: no limits).
    ///
    /// ```
    /// use reward_studio::python::native::PythonOptions;
    /// assert_eq!(PythonOptions::default().batch_limit_secs(3000), Some(65.0));
    /// let unlimited = PythonOptions { time_limit_secs: 0.0, ..PythonOptions::default() };
    /// assert_eq!(unlimited.batch_limit_secs(3000), None);
    /// ```
    pub fn batch_limit_secs(&self, calls: usize) -> Option<f64> {
        (self.time_limit_secs > 0.0)
            .then_some(self.batch_base_secs + calls as f64 * self.batch_secs_per_call)
    }
}

/// What a request may take before the parent stops the worker.
#[derive(Clone, Copy, Debug)]
enum Deadline {
    /// A load or a batch of this many calls: each call may be silent for the time limit
    /// and the slack, the whole for [`PythonOptions::batch_limit_secs`].
    Calls(usize),
    /// A check or a fix: [`TOOL_LIMIT_SECS`] in all.
    Tool,
}

/// A loaded `reward_function.py`: the worker process it runs in, and the file.
#[derive(Clone)]
pub struct PythonProgram {
    worker: Rc<RefCell<Worker>>,
    source: PythonSource,
    options: PythonOptions,
}

impl PythonProgram {
    /// Start the interpreter and load the file once, so that a file that does not load (a
    /// syntax error, a failed import, no `reward_function`) fails here, with its traceback.
    pub fn load(source: PythonSource, options: &PythonOptions) -> Result<Self, RewardFailure> {
        let worker = Rc::new(RefCell::new(Worker::spawn(options)?));
        let program = Self {
            worker,
            source,
            options: options.clone(),
        };
        drop(program.start_run()?);
        Ok(program)
    }

    pub fn source(&self) -> &PythonSource {
        &self.source
    }

    /// A fresh run, as [`RewardProgram::start`] but of the concrete type (for batched calls).
    ///
    /// A worker stopped at a deadline is replaced first: its runs are gone, not the file.
    pub fn start_run(&self) -> Result<PythonRun, RewardFailure> {
        if self.worker.borrow().gone.is_some() {
            let fresh = Worker::spawn(&self.options)?;
            *self.worker.borrow_mut() = fresh;
        }
        let (run, process) = {
            let mut worker = self.worker.borrow_mut();
            worker.next_run += 1;
            (worker.next_run, worker.process)
        };
        let mut reply = self
            .worker
            .borrow_mut()
            .request(&load_request(run, &self.source), Deadline::Calls(1))?;
        if let Some(failure) = reply.failure() {
            return Err(failure);
        }
        Ok(PythonRun {
            worker: self.worker.clone(),
            process,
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

/// One request to a python3 of its own, and its reply (within [`TOOL_LIMIT_SECS`]).
pub fn request_once(text: &str, options: &PythonOptions) -> Result<Reply, RewardFailure> {
    Worker::spawn(options)?.request(text, Deadline::Tool)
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
    /// The worker process the module was loaded in ([`Worker::process`]).
    process: u64,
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
        let mut worker = self.worker.borrow_mut();
        if worker.process != self.process {
            let why = "its python3 was stopped at a deadline: this run's module is gone";
            return (
                Vec::new(),
                Some(RewardFailure::new(FailureKind::Runtime, why)),
            );
        }
        let send = waypoints_to_send(&mut self.waypoints_sent, waypoints);
        let request = call_request(self.run, params, send);
        let mut reply = match worker.request(&request, Deadline::Calls(params.len())) {
            Ok(reply) => reply,
            Err(failure) => return (Vec::new(), Some(failure)),
        };
        if worker.options.echo_output && !reply.output.is_empty() {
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
        // Fire and forget: the worker answers nothing, and a dead or newer worker needs no
        // drop of this run.
        let Ok(mut worker) = self.worker.try_borrow_mut() else {
            return;
        };
        if worker.process == self.process {
            let _ = worker.send(&drop_request(self.run));
        }
    }
}

/// A line from the worker, or why there is none.
type Line = Result<String, String>;

/// The `python3` process.
struct Worker {
    child: Child,
    stdin: BufWriter<ChildStdin>,
    /// Its lines, read by a thread of their own, so that the parent can wait with a deadline.
    lines: mpsc::Receiver<Line>,
    /// Its working folder, `HOME` and `TMPDIR` (removed when it is stopped).
    folder: Scratch,
    /// Which worker process this is, in this program's life (runs name theirs).
    process: u64,
    next_run: u64,
    /// What it was started with (its time limit at least 0).
    options: PythonOptions,
    /// Set once the process is gone: every later request fails with it.
    gone: Option<RewardFailure>,
    /// The child has been waited for: its id may belong to another process now.
    reaped: bool,
}

/// Numbers the worker processes.
static PROCESSES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Worker {
    fn spawn(options: &PythonOptions) -> Result<Self, RewardFailure> {
        let interpreter = options.interpreter();
        let not_started = |e: &dyn std::fmt::Display| {
            RewardFailure::new(
                FailureKind::Runtime,
                format!(
                    "could not start {interpreter} ({e}): Python rewards need Python 3 \
                     (set {PYTHON_ENV} to its path)"
                ),
            )
        };
        let folder = Scratch::new().map_err(|e| not_started(&e))?;
        let bootstrap = format!(
            "import sys; exec(compile(sys.argv[1], {WORKER_FILE:?}, 'exec'), {{'__name__': '__main__'}})"
        );
        let mut command = Command::new(executable(&interpreter));
        command
            // Isolated, UTF-8 whatever the locale, no bytecode written beside anything.
            .args(["-I", "-X", "utf8", "-B", "-c"])
            .arg(bootstrap)
            .arg(WORKER_PY)
            .current_dir(folder.path())
            .env_clear()
            .envs(reduced_environment(folder.path()))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        // Its own process group: what the reward starts is stopped with it.
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut command, 0);
        let mut child = command.spawn().map_err(|e| not_started(&e))?;
        let stdin = BufWriter::new(child.stdin.take().expect("piped above"));
        let stdout = child.stdout.take().expect("piped above");
        let (sender, lines) = mpsc::channel();
        std::thread::Builder::new()
            .name("python worker reader".to_owned())
            .spawn(move || read_lines(stdout, &sender))
            .map_err(|e| not_started(&e))?;
        let mut worker = Self {
            child,
            stdin,
            lines,
            folder,
            process: PROCESSES.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
            next_run: 0,
            options: PythonOptions {
                time_limit_secs: options.time_limit_secs.max(0.0),
                ..options.clone()
            },
            gone: None,
            reaped: false,
        };
        worker.send(&limit_request(worker.options.time_limit_secs))?;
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

    /// Write one request and read its reply within `deadline`; past it, the worker is killed.
    fn request(&mut self, line: &str, deadline: Deadline) -> Result<Reply, RewardFailure> {
        self.send(line)?;
        let started = Instant::now();
        let limit_secs = self.options.time_limit_secs;
        let (whole_secs, silence_secs) = match deadline {
            Deadline::Calls(calls) => (
                self.options.batch_limit_secs(calls),
                (limit_secs > 0.0).then_some(limit_secs + CALL_SLACK_SECS),
            ),
            Deadline::Tool => (Some(TOOL_LIMIT_SECS), None),
        };
        let whole = whole_secs.map(|secs| started + Duration::from_secs_f64(secs));
        let mut heard = started;
        loop {
            if self.options.stop.is_set() {
                return Err(self.stop("the reward is no longer needed".to_owned()));
            }
            let now = Instant::now();
            if let (Some(at), Some(secs)) = (whole, whole_secs)
                && now >= at
            {
                let why = self.past_batch(secs, deadline);
                return Err(self.stop(why));
            }
            let silence = silence_secs.map(|secs| heard + Duration::from_secs_f64(secs));
            if silence.is_some_and(|at| now >= at) {
                let why = format!(
                    "a call ran past {limit_secs} s and did not stop at its alarm (it was silent \
                     for {:.1} s)",
                    (now - heard).as_secs_f64()
                );
                return Err(self.stop(why));
            }
            // Wake at the nearer deadline, and at least every STOP_POLL for the stop signal.
            let wait = [whole, silence]
                .into_iter()
                .flatten()
                .map(|at| at - now)
                .fold(STOP_POLL, Duration::min);
            match self.lines.recv_timeout(wait) {
                Ok(Ok(line)) if line.trim() == ALIVE => heard = Instant::now(),
                Ok(Ok(line)) => return Reply::parse(line.trim_end()),
                Ok(Err(why)) => return Err(self.lost(&why)),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => return Err(self.lost("it exited")),
            }
        }
    }

    /// Why a request ran past its whole deadline of `secs`.
    fn past_batch(&self, secs: f64, deadline: Deadline) -> String {
        match deadline {
            Deadline::Calls(calls) => format!(
                "{calls} calls ran past their {secs} s ({} s and {} ms a call)",
                self.options.batch_base_secs,
                self.options.batch_secs_per_call * 1e3
            ),
            Deadline::Tool => format!("the check ran past {secs} s"),
        }
    }

    /// Kill the worker at a deadline: its whole process group, whatever it does with signals.
    fn stop(&mut self, why: String) -> RewardFailure {
        self.kill();
        let failure = RewardFailure::new(
            FailureKind::TimedOut,
            format!("{why}: its python3 was stopped (the next run starts a fresh one)"),
        );
        self.gone = Some(failure.clone());
        failure
    }

    /// Kill the process group while its leader is not reaped (its id cannot be reused until
    /// then), then the child, and reap it; a second call (a stop, then the drop) signals nothing.
    fn kill(&mut self) {
        #[cfg(unix)]
        if !self.reaped
            && let Ok(group) = libc::pid_t::try_from(self.child.id())
        {
            // SAFETY: killpg only sends a signal; the group is the worker's own (process_group
            // above), led by the child we have not yet reaped, so its id is not reused.
            unsafe {
                libc::killpg(group, libc::SIGKILL);
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.reaped = true;
        self.folder.remove();
    }

    /// The process is gone (or unusable): remember why.
    fn lost(&mut self, what: &str) -> RewardFailure {
        let status = match self.child.try_wait() {
            Ok(Some(status)) => {
                self.reaped = true;
                format!(" ({status})")
            }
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
        self.kill();
    }
}

/// The worker's heartbeat between calls (`worker.py`), which no reply is.
const ALIVE: &str = r#"{"alive": true}"#;

/// Send the worker's lines to `sender` until it closes its output, a line is longer than
/// [`MAX_REPLY_BYTES`], or nobody listens.
fn read_lines(stdout: ChildStdout, sender: &mpsc::Sender<Line>) {
    let mut reader = BufReader::new(stdout);
    loop {
        let mut line = String::new();
        let read = (&mut reader).take(MAX_REPLY_BYTES).read_line(&mut line);
        let line = match read {
            Ok(0) => return,
            Ok(_) if !line.ends_with('\n') && line.len() as u64 >= MAX_REPLY_BYTES => Err(format!(
                "it answered a line longer than {}",
                crate::deepracer::archive::format_bytes(MAX_REPLY_BYTES)
            )),
            Ok(_) => Ok(line),
            Err(e) => Err(format!("could not read from it: {e}")),
        };
        let last = line.is_err();
        if sender.send(line).is_err() || last {
            return;
        }
    }
}

/// The executable `interpreter` runs, found once per interpreter (a pyenv or asdf shim is a
/// script that needs the environment the worker does not get); `interpreter` itself when it
/// does not say.
fn executable(interpreter: &str) -> String {
    static FOUND: std::sync::Mutex<Vec<(String, String)>> = std::sync::Mutex::new(Vec::new());
    let mut found = FOUND
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((_, exe)) = found.iter().find(|(name, _)| name == interpreter) {
        return exe.clone();
    }
    let exe = Command::new(interpreter)
        .args(["-I", "-c", "import sys; print(sys.executable)"])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .ok()
        .filter(|out| out.status.success())
        .and_then(|out| String::from_utf8(out.stdout).ok())
        .map(|text| text.trim().to_owned())
        .filter(|path| !path.is_empty() && Path::new(path).is_file())
        .unwrap_or_else(|| interpreter.to_owned());
    found.push((interpreter.to_owned(), exe.clone()));
    exe
}

/// What the worker's environment keeps of ours: the locale, the search paths of programs
/// and libraries, the time zone, and on Windows what a process needs to start; its home and
/// temporary folder are `folder`. Nothing else — no keys, no tokens, no `AWS_*`.
fn reduced_environment(folder: &Path) -> Vec<(String, std::ffi::OsString)> {
    const KEPT: [&str; 12] = [
        "PATH",
        "LANG",
        "LANGUAGE",
        "LC_ALL",
        "LC_CTYPE",
        "TZ",
        "LD_LIBRARY_PATH",
        "DYLD_LIBRARY_PATH",
        "SYSTEMROOT",
        "WINDIR",
        "COMSPEC",
        "PATHEXT",
    ];
    let mut env: Vec<(String, std::ffi::OsString)> = KEPT
        .iter()
        .filter_map(|name| Some(((*name).to_owned(), std::env::var_os(name)?)))
        .collect();
    for name in ["HOME", "USERPROFILE", "TMPDIR", "TEMP", "TMP"] {
        env.push((name.to_owned(), folder.as_os_str().to_owned()));
    }
    env
}

/// A folder of the worker's own under the system's temporary folder, removed with it.
struct Scratch {
    path: Option<PathBuf>,
}

impl Scratch {
    fn new() -> std::io::Result<Self> {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let base = std::env::temp_dir();
        loop {
            let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let path = base.join(format!("reward-studio-python-{}-{n}", std::process::id()));
            match std::fs::create_dir(&path) {
                Ok(()) => return Ok(Self { path: Some(path) }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
    }

    fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new("."))
    }

    fn remove(&mut self) {
        if let Some(path) = self.path.take() {
            let _ = std::fs::remove_dir_all(path);
        }
    }
}
