//! Python rewards: a user's `reward_function.py` run by a real CPython — the system `python3`
//! natively (`native`), Pyodide in a Web Worker in the browser (`pyodide`) — through one worker script
//! ([`WORKER_PY`], `src/python/worker.py`) that runs the file as a DeepRacer worker does: one
//! module per run, loaded once, `reward_function(params)` once per step in step order, its
//! globals kept, `float()` of the result, and the job's failures (an exception, a non-number,
//! NaN, ±inf, |r| > 1e5) reported with the traceback instead of being turned into 0.
//!
//! This module holds what both runtimes share: the requests the worker reads and the replies
//! it writes, as JSON (see the worker's docstring for the protocol).

#[cfg(not(target_arch = "wasm32"))]
pub mod native;
#[cfg(target_arch = "wasm32")]
pub mod pyodide;
#[cfg(not(target_arch = "wasm32"))]
pub mod threaded;

#[cfg(target_arch = "wasm32")]
pub use pyodide::on_answer;

use std::sync::Arc;

use glam::DVec2;
use serde::Deserialize;

use crate::deepracer::params::Params;
use crate::reward::host::RewardHost;
use crate::reward::{Breakdown, FailureKind, PythonSource, RewardFailure};

/// The worker script, run natively by `python3 -c` and in the browser by Pyodide: the
/// object-key checker (`object_keys.py`), then the worker (`worker.py`).
pub const WORKER_PY: &str = concat!(
    include_str!("object_keys.py"),
    "\n",
    include_str!("worker.py")
);

/// The name tracebacks give the worker's own frames (it is compiled from a string).
pub const WORKER_FILE: &str = "<reward-studio worker>";

/// The default limit of one call, in seconds: a reward that runs longer stops the run.
pub const DEFAULT_TIME_LIMIT_SECS: f64 = 2.0;

/// How often a UI waiting on a Python answer should look again. Natively a thread drives the
/// file's python3 and the browser's worker answers in a later frame; both wake the UI when an
/// answer comes ([`on_answer`]), so the UI looks only this often meanwhile (in the browser for
/// the silence watchdog — a frame drawn in software costs ~80 ms of CPU the worker could use:
/// docs/measurements.md, "Frames while Python works").
pub const ANSWER_POLL: std::time::Duration = if cfg!(target_arch = "wasm32") {
    std::time::Duration::from_millis(250)
} else {
    std::time::Duration::from_millis(100)
};

/// Called when a Python answer comes (natively from the host's thread).
#[cfg(not(target_arch = "wasm32"))]
type Wake = std::sync::Arc<dyn Fn() + Send + Sync>;

#[cfg(not(target_arch = "wasm32"))]
static WAKE: std::sync::Mutex<Option<Wake>> = std::sync::Mutex::new(None);

/// Have `wake` called whenever a Python host has an answer for a later frame, so that a UI
/// waiting on it need not draw frames to find out (it asks for a repaint).
#[cfg(not(target_arch = "wasm32"))]
pub fn on_answer(wake: impl Fn() + Send + Sync + 'static) {
    *WAKE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(std::sync::Arc::new(wake));
}

#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn wake() {
    let wake = WAKE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone();
    if let Some(wake) = wake {
        wake();
    }
}

/// A host for the runs of `source`: natively its python3, driven by a thread of its own, which
/// answers in a later frame (a file that does not load fails its first batch).
#[cfg(not(target_arch = "wasm32"))]
pub fn host_for(source: &PythonSource) -> Result<Box<dyn RewardHost>, RewardFailure> {
    Ok(Box::new(threaded::ThreadHost::new(
        source,
        &native::PythonOptions::default(),
    )))
}

/// In the browser: the page's Pyodide worker, which answers in a later frame (a file that does
/// not load fails its first batch).
#[cfg(target_arch = "wasm32")]
pub fn host_for(source: &PythonSource) -> Result<Box<dyn RewardHost>, RewardFailure> {
    Ok(Box::new(pyodide::PyodideHost::new(source)))
}

/// A host for the runs of `reward`: a design's engine, answering at once (its line terms
/// measuring against `line`), or a Python file's host ([`host_for`]).
pub fn host_of(
    reward: &crate::reward::RewardSource,
    line: Option<Arc<crate::reward::line::LineTable>>,
) -> Result<Box<dyn RewardHost>, RewardFailure> {
    match reward {
        crate::reward::RewardSource::Design(design) => {
            let program: std::rc::Rc<dyn crate::reward::RewardProgram> =
                std::rc::Rc::new(crate::reward::DesignOnTrack {
                    design: (**design).clone(),
                    line,
                });
            Ok(Box::new(crate::reward::host::SyncHost::new(program)))
        }
        crate::reward::RewardSource::Python(source) => host_for(source),
    }
}

/// A run's module: `load` executes the file once for run `run`.
pub fn load_request(run: u64, source: &PythonSource) -> String {
    serde_json::json!({
        "op": "load",
        "run": run,
        "file": source.file_name,
        "code": source.code,
    })
    .to_string()
}

/// `reward_function(params)` for each of `params`, in order, in run `run`. `waypoints` goes
/// with the request when the run has not been sent this track's yet (each call's dict gets a
/// fresh copy of the last one sent); the params themselves travel without theirs.
pub fn call_request(run: u64, params: &[&Params], waypoints: Option<&[DVec2]>) -> String {
    let mut text = format!("{{\"op\":\"call\",\"run\":{run},");
    if let Some(points) = waypoints {
        let points: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
        text.push_str("\"waypoints\":");
        text.push_str(&serde_json::to_string(&points).expect("finite numbers serialise"));
        text.push(',');
    }
    text.push_str("\"params\":[");
    let no_waypoints: Arc<[DVec2]> = Arc::new([]);
    for (k, p) in params.iter().enumerate() {
        if k > 0 {
            text.push(',');
        }
        // The dict in its order, `waypoints` as [] for the worker to fill in.
        let mut bare = (*p).clone();
        bare.waypoints = no_waypoints.clone();
        text.push_str(&serde_json::to_string(&bare).expect("params serialise"));
    }
    text.push_str("]}");
    text
}

/// flake8 with the validator's flags on a file's text.
pub fn lint_request(source: &PythonSource) -> String {
    serde_json::json!({"op": "lint", "file": source.file_name, "code": source.code}).to_string()
}

/// The file rewritten where a tool can fix what flake8 refuses.
pub fn fix_request(source: &PythonSource) -> String {
    serde_json::json!({"op": "fix", "file": source.file_name, "code": source.code}).to_string()
}

/// The validator's runtime tests on a file's text, with its inputs
/// ([`crate::export::validator::validator_inputs`]).
pub fn validate_request(source: &PythonSource, inputs: &serde_json::Value) -> String {
    serde_json::json!({
        "op": "validate",
        "file": source.file_name,
        "code": source.code,
        "inputs": inputs,
    })
    .to_string()
}

/// The object-key checker on a file's text, with the standard layout to run it on
/// ([`crate::export::object_layout`]; without one, only the reading's findings).
pub fn object_keys_request(
    source: &PythonSource,
    layout: Option<&crate::export::object_layout::StandardLayout>,
) -> String {
    serde_json::json!({
        "op": "objects",
        "file": source.file_name,
        "code": source.code,
        "layout": layout.map(|l| &l.json),
        "time_trial": layout.map(|l| &l.time_trial),
    })
    .to_string()
}

/// Checks and fixes asked of a Python worker, answered a few frames later: natively by a
/// python3 of their own, driven from a thread; in the browser by the page's Pyodide worker.
#[derive(Default)]
pub struct Tools {
    next: u64,
    #[cfg(not(target_arch = "wasm32"))]
    answers:
        std::collections::HashMap<u64, std::sync::mpsc::Receiver<Result<Reply, RewardFailure>>>,
    /// Our id → the request with the worker of the file checked.
    #[cfg(target_arch = "wasm32")]
    sent: std::collections::HashMap<u64, pyodide::ToolRequest>,
}

impl Tools {
    /// flake8 with the validator's flags on `source`; the answer comes from [`Self::poll`].
    pub fn lint(&mut self, source: &PythonSource) -> u64 {
        self.submit(source, &lint_request(source))
    }

    /// The validator's runtime tests on `source` with the inputs of `track`.
    pub fn validate(&mut self, source: &PythonSource, track: &crate::track::Track) -> u64 {
        let inputs = crate::export::validator::validator_inputs(track);
        self.submit(source, &validate_request(source, &inputs))
    }

    /// The object-key checker on `source`, read and run on the standard layout.
    pub fn object_keys(&mut self, source: &PythonSource) -> u64 {
        let layout = crate::export::object_layout::standard_layout()
            .inspect_err(|e| log::warn!("the object-key checker runs without a layout: {e}"))
            .ok();
        self.submit(source, &object_keys_request(source, layout))
    }

    /// `source` rewritten for the validator; the answer comes from [`Self::poll`].
    pub fn fix(&mut self, source: &PythonSource) -> u64 {
        self.submit(source, &fix_request(source))
    }

    /// Send `text`, a request about `source`, where `source` runs (in the browser a file from
    /// elsewhere is checked in its own worker: the validator's tests run its code).
    fn submit(&mut self, source: &PythonSource, text: &str) -> u64 {
        self.next += 1;
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = source;
            let (answer, answered) = std::sync::mpsc::channel();
            let text = text.to_owned();
            let started = std::thread::Builder::new()
                .name("python check".to_owned())
                .spawn(move || {
                    let _ = answer.send(native::request_once(
                        &text,
                        &native::PythonOptions::default(),
                    ));
                    wake();
                });
            if let Err(e) = started {
                log::warn!("could not start the Python check's thread: {e}");
            }
            self.answers.insert(self.next, answered);
        }
        #[cfg(target_arch = "wasm32")]
        self.sent
            .insert(self.next, pyodide::send_tool(source, text));
        self.next
    }

    /// The answer to `id`, once it has come (taken): the reply, or why there is none.
    pub fn poll(&mut self, id: u64) -> Option<Result<Reply, RewardFailure>> {
        #[cfg(not(target_arch = "wasm32"))]
        let answer = {
            let answer = match self.answers.get(&id)?.try_recv() {
                Ok(answer) => answer,
                Err(std::sync::mpsc::TryRecvError::Empty) => return None,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => Err(RewardFailure::new(
                    FailureKind::Runtime,
                    "the Python check's thread stopped without an answer",
                )),
            };
            self.answers.remove(&id);
            Some(answer)
        };
        #[cfg(target_arch = "wasm32")]
        let answer = {
            let text = self.sent.get(&id)?.take()?;
            self.sent.remove(&id);
            Some(Reply::parse(&text))
        };
        answer.map(|reply| {
            let mut reply = reply?;
            match reply.failure() {
                Some(failure) => Err(failure),
                None => Ok(reply),
            }
        })
    }
}

/// A problem flake8 found, with the validator's flags.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
pub struct LintProblem {
    pub line: u32,
    pub col: u32,
    /// F401, E302, ….
    pub code: String,
    pub message: String,
}

impl std::fmt::Display for LintProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}:{}: {} {}",
            self.line, self.col, self.code, self.message
        )
    }
}

/// The same waypoints (the same `Arc`, or equal points).
pub(crate) fn same_points(a: &Arc<[DVec2]>, b: &Arc<[DVec2]>) -> bool {
    Arc::ptr_eq(a, b) || **a == **b
}

/// The waypoints a run's next call request must carry: `waypoints`, unless the worker holds
/// them already (`sent`, which then records them).
pub(crate) fn waypoints_to_send<'w>(
    sent: &mut Option<Arc<[DVec2]>>,
    waypoints: &'w Arc<[DVec2]>,
) -> Option<&'w [DVec2]> {
    if sent.as_ref().is_some_and(|s| same_points(s, waypoints)) {
        return None;
    }
    *sent = Some(waypoints.clone());
    Some(&waypoints[..])
}

/// The rewards of a run's calls from call `first_call` on, known by their totals alone.
pub(crate) fn totals_as_breakdowns(totals: &[f64], first_call: u64) -> Vec<Breakdown> {
    totals
        .iter()
        .zip(first_call..)
        .map(|(total, call)| Breakdown::total_only(*total, call))
        .collect()
}

/// A run that is no longer needed.
pub fn drop_request(run: u64) -> String {
    format!("{{\"op\":\"drop\",\"run\":{run}}}")
}

/// The time limit of every later call.
pub fn limit_request(secs: f64) -> String {
    format!("{{\"op\":\"limit\",\"secs\":{secs}}}")
}

/// The worker's answer to `load` or `call`.
#[derive(Debug, Deserialize)]
pub struct Reply {
    pub ok: bool,
    /// One per call that succeeded, in order.
    #[serde(default)]
    pub rewards: Vec<f64>,
    /// What the reward printed during the calls (its last characters).
    #[serde(default)]
    pub output: String,
    #[serde(default)]
    pub failure: Option<WireFailure>,
    /// `lint`: what flake8 found.
    #[serde(default)]
    pub problems: Vec<LintProblem>,
    /// `fix`: the rewritten file.
    #[serde(default)]
    pub code: Option<String>,
    /// `validate`: a line per runtime test.
    #[serde(default)]
    pub results: Vec<String>,
    /// `objects`: what the object-key checker found.
    #[serde(default)]
    pub findings: Vec<ObjectFinding>,
}

/// A use of the object keys that their definition makes wrong (the object-key checker's
/// finding), with the specification's section that says why.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
pub struct ObjectFinding {
    /// 1-based; 0 for the whole file.
    pub line: u32,
    /// A short name: "objects_distance is not a distance", "term never fires", ….
    pub rule: String,
    /// Where the specification says it: "OBJECTS.md §6, §11.1".
    pub section: String,
    pub message: String,
}

impl std::fmt::Display for ObjectFinding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: ", self.line)?;
        }
        write!(f, "{} ({})", self.message, self.section)
    }
}

/// A failure as the worker reports it.
#[derive(Debug, Deserialize)]
pub struct WireFailure {
    pub kind: FailureKind,
    pub message: String,
    #[serde(default)]
    pub traceback: String,
    #[serde(default)]
    pub line: Option<u32>,
}

impl Reply {
    /// A reply line; a line that is not one is the runtime's failure.
    pub fn parse(line: &str) -> Result<Self, RewardFailure> {
        serde_json::from_str(line).map_err(|e| {
            RewardFailure::new(
                FailureKind::Runtime,
                format!("the Python worker answered something unreadable ({e}): {line:.200}"),
            )
        })
    }

    /// The failure this reply carries: its own, or one that says a failed reply named none.
    pub fn failure(&mut self) -> Option<RewardFailure> {
        if self.ok {
            return None;
        }
        let failure = match self.failure.take() {
            Some(wire) => RewardFailure {
                kind: wire.kind,
                message: wire.message,
                traceback: wire.traceback,
                line: wire.line,
                output: std::mem::take(&mut self.output),
                params: None,
            },
            None => RewardFailure::new(FailureKind::Runtime, "the Python worker failed silently"),
        };
        Some(failure)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deepracer::params::{BasePose, ParamsBuilder};
    use crate::track::catalog;

    #[test]
    fn a_call_request_carries_the_params_and_the_waypoints_once() {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let params = ParamsBuilder::new(&track, 0.0).params(
            &BasePose::spawn(&track, 0.0),
            1.0,
            0.0,
            2.0,
            None,
        );
        let with = call_request(7, &[&params, &params], Some(&params.waypoints));
        let value: serde_json::Value = serde_json::from_str(&with).unwrap();
        assert_eq!(value["run"], 7);
        assert_eq!(
            value["waypoints"].as_array().unwrap().len(),
            params.waypoints.len()
        );
        assert_eq!(value["params"][1]["waypoints"], serde_json::json!([]));
        assert_eq!(value["params"][0]["steps"], 2.0);
        let without = call_request(7, &[&params], None);
        assert!(!without.contains("\"waypoints\":[["));
    }

    #[test]
    fn a_failed_reply_becomes_the_failure_with_what_was_printed() {
        let mut reply = Reply::parse(
            r#"{"ok": false, "rewards": [1.0], "output": "hi\n", "failure": {"kind": "raised",
            "message": "ZeroDivisionError: division by zero", "traceback": "Traceback ...", "line": 4}}"#,
        )
        .unwrap();
        assert_eq!(reply.rewards, [1.0]);
        let failure = reply.failure().unwrap();
        assert_eq!(failure.kind, FailureKind::Raised);
        assert_eq!(failure.line, Some(4));
        assert_eq!(failure.output, "hi\n");
        assert_eq!(
            failure.to_string(),
            "the reward function raised an exception at line 4: ZeroDivisionError: division by zero"
        );
        assert_eq!(
            Reply::parse("nonsense").unwrap_err().kind,
            FailureKind::Runtime
        );
    }
}
