//! Python rewards in the browser: Pyodide (CPython compiled to wasm) in a Web Worker
//! (`web/python_worker.mjs`, started from a `blob:` URL: [`WORKER_JS`]), started the first
//! time a Python reward is used and loaded from the site's own `pyodide/` folder, running the
//! same worker script as natively.
//!
//! The page never waits on the worker: a batch goes out as one request per run and its
//! answer is picked up by [`RewardHost::poll`] in a later frame. One worker serves the user's
//! own files in every host of the page (the live episode, the comparison, training), each run
//! its own module; a file from elsewhere (a link's, [`CodeOrigin::Foreign`]) gets a worker of
//! its own, started for it, so that its code cannot see or change the user's files' modules
//! or the worker's loader they share (the [`MAX_FOREIGN_WORKERS`] used last stay, the others
//! stop when their last host goes). A call
//! that runs past the time limit cannot be interrupted inside the worker, so the page stops
//! the worker when it has been silent (it reports in between calls) for longer than the limit;
//! the batches it was working on fail as timed out, and the next request starts a new one.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;

use glam::DVec2;
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use super::{
    DEFAULT_TIME_LIMIT_SECS, Reply, WORKER_FILE, WORKER_PY, call_request, drop_request,
    load_request, totals_as_breakdowns, waypoints_to_send,
};
use crate::deepracer::params::Params;
use crate::reward::host::{Calls, RewardHost, RunId, Scored, Ticket};
use crate::reward::{CodeOrigin, FailureKind, PythonSource};

/// The worker's JavaScript (`web/python_worker.mjs`), started from a `blob:` URL of this text so
/// that the worker inherits the page's Content-Security-Policy — the `<meta>` tag's too, on a
/// host that sends no header. A worker started from its own URL takes its policy from that
/// response's headers alone.
pub const WORKER_JS: &str = include_str!("../../web/python_worker.mjs");

/// Slack beyond the per-call limit before a silent worker is stopped: its heartbeat comes at
/// most every 100 ms between calls.
const SILENCE_SLACK_MS: f64 = 500.0;

/// What the page knows of the worker.
#[derive(Default)]
struct Shared {
    worker: Option<web_sys::Worker>,
    /// Kept alive as long as the worker may call it.
    _on_message: Option<Closure<dyn FnMut(web_sys::MessageEvent)>>,
    /// Bumped each time a worker is started: runs of an earlier one are gone.
    generation: u64,
    next_request: u64,
    next_run: RunId,
    /// Answers by request, until taken.
    replies: HashMap<u64, String>,
    /// Requests that want an answer and have none yet.
    outstanding: Vec<u64>,
    /// The last time the worker was heard from, or was given work while idle (ms).
    last_heard_ms: f64,
    /// How long Pyodide took to load, once it has.
    pub load_ms: Option<f64>,
    /// How long the worker took over its last answered request (ms).
    last_request_ms: Option<f64>,
    /// Why the worker could not start (then every request fails with it).
    broken: Option<String>,
}

/// How many workers of files from elsewhere stay started when no host uses them.
pub const MAX_FOREIGN_WORKERS: usize = 2;

/// The page's workers: the user's files', and one per file from elsewhere.
struct Workers {
    own: Rc<RefCell<Shared>>,
    /// By file (its name and text), the most recently used last.
    foreign: Vec<(u64, Rc<RefCell<Shared>>)>,
    /// The worker given work last (for the measurements the page reports).
    last_used: std::rc::Weak<RefCell<Shared>>,
}

thread_local! {
    static WORKERS: RefCell<Workers> = RefCell::new(Workers {
        own: Rc::new(RefCell::new(Shared::default())),
        foreign: Vec::new(),
        last_used: std::rc::Weak::new(),
    });
}

/// The worker `source` runs in: the user's files' one, or its own when it is from elsewhere.
fn shared_for(source: &PythonSource) -> Rc<RefCell<Shared>> {
    WORKERS.with(|workers| {
        let mut workers = workers.borrow_mut();
        let shared = match &source.origin {
            CodeOrigin::Own => workers.own.clone(),
            CodeOrigin::Foreign { .. } => {
                use std::hash::{Hash as _, Hasher as _};
                let mut hasher = std::collections::hash_map::DefaultHasher::new();
                (&source.file_name, &source.code).hash(&mut hasher);
                let key = hasher.finish();
                let shared = match workers.foreign.iter().position(|(k, _)| *k == key) {
                    Some(at) => workers.foreign.remove(at).1,
                    None => Rc::new(RefCell::new(Shared::default())),
                };
                workers.foreign.push((key, shared.clone()));
                if workers.foreign.len() > MAX_FOREIGN_WORKERS {
                    // Its hosts keep it while they live; it stops with the last one.
                    workers.foreign.remove(0);
                }
                shared
            }
        };
        workers.last_used = Rc::downgrade(&shared);
        shared
    })
}

/// What the worker given work last reports.
fn last_used<T>(read: impl FnOnce(&Shared) -> T) -> Option<T> {
    WORKERS.with(|workers| {
        let shared = workers.borrow().last_used.upgrade()?;
        let shared = shared.borrow();
        Some(read(&shared))
    })
}

thread_local! {
    /// Called when the worker answers (see [`on_answer`]).
    static ON_ANSWER: RefCell<Option<Box<dyn Fn()>>> = const { RefCell::new(None) };
}

/// Have `wake` called whenever the worker answers — a reply, its start, or its failure to
/// start — so that a page waiting on it need not draw frames to find out (the UI asks for a
/// repaint). Its heartbeats between calls wake nobody: the silence watchdog runs when the
/// page polls, at [`super::ANSWER_POLL`].
pub fn on_answer(wake: impl Fn() + 'static) {
    ON_ANSWER.with(|slot| *slot.borrow_mut() = Some(Box::new(wake)));
}

fn wake() {
    ON_ANSWER.with(|slot| {
        if let Some(wake) = slot.borrow().as_ref() {
            wake();
        }
    });
}

fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}

/// How long Pyodide took to load in the worker given work last, once it has (for the docs'
/// measurements).
pub fn load_ms() -> Option<f64> {
    last_used(|shared| shared.load_ms).flatten()
}

/// How many Python workers the page has started (for the tests: a file from elsewhere starts
/// one of its own).
pub fn workers_started() -> u64 {
    WORKERS_STARTED.with(std::cell::Cell::get)
}

thread_local! {
    static WORKERS_STARTED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// A check or a fix with a worker: its answer comes to [`ToolRequest::take`].
pub struct ToolRequest {
    shared: Rc<RefCell<Shared>>,
    id: u64,
}

/// Send a check or a fix of `source` (`text`, the request) to the worker `source` runs in.
pub fn send_tool(source: &PythonSource, text: &str) -> ToolRequest {
    let shared = shared_for(source);
    let id = Shared::send(&shared, text, true, true);
    ToolRequest { shared, id }
}

impl ToolRequest {
    /// The answer, once it has come (taken); a silent worker is stopped meanwhile (its
    /// requests then answer as timed out).
    pub fn take(&self) -> Option<String> {
        let mut shared = self.shared.borrow_mut();
        // A check or a fix may take a while (flake8 starts on the first): a generous limit.
        shared.watch(30.0);
        shared.replies.remove(&self.id)
    }
}

/// How long the worker given work last spent on its last answered request (ms): a batch's
/// calls.
pub fn last_request_ms() -> Option<f64> {
    last_used(|shared| shared.last_request_ms).flatten()
}

/// A worker no host uses any more stops (a `Worker` dropped in Rust would run on).
impl Drop for Shared {
    fn drop(&mut self) {
        if let Some(worker) = self.worker.take() {
            worker.terminate();
        }
    }
}

impl Shared {
    /// The worker, started (and sent the worker script) when there is none.
    fn ensure_worker(this: &Rc<RefCell<Self>>) -> Result<(), String> {
        if this.borrow().worker.is_some() {
            return Ok(());
        }
        let options = web_sys::WorkerOptions::new();
        options.set_type(web_sys::WorkerType::Module);
        let refused = |e: JsValue| format!("the browser refused the Python worker: {e:?}");
        let parts = js_sys::Array::of1(&WORKER_JS.into());
        let kind = web_sys::BlobPropertyBag::new();
        kind.set_type("text/javascript");
        let blob =
            web_sys::Blob::new_with_str_sequence_and_options(&parts, &kind).map_err(refused)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(refused)?;
        let worker = web_sys::Worker::new_with_options(&url, &options);
        // The worker holds the script from its construction on.
        let _ = web_sys::Url::revoke_object_url(&url);
        let worker = worker.map_err(refused)?;
        let weak = Rc::downgrade(this);
        let on_message = Closure::<dyn FnMut(web_sys::MessageEvent)>::new(
            move |event: web_sys::MessageEvent| {
                if let Some(shared) = weak.upgrade() {
                    shared.borrow_mut().receive(&event.data());
                }
            },
        );
        worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        let init = js_sys::Object::new();
        set(&init, "type", &"init".into());
        set(&init, "script", &WORKER_PY.into());
        set(&init, "file", &WORKER_FILE.into());
        let page = web_sys::window()
            .and_then(|w| w.location().href().ok())
            .unwrap_or_default();
        set(&init, "base", &page.into());
        worker
            .post_message(&init)
            .map_err(|e| format!("could not start the Python worker: {e:?}"))?;
        WORKERS_STARTED.with(|n| n.set(n.get() + 1));
        let mut shared = this.borrow_mut();
        shared.worker = Some(worker);
        shared._on_message = Some(on_message);
        shared.generation += 1;
        shared.last_heard_ms = now_ms();
        Ok(())
    }

    fn receive(&mut self, data: &JsValue) {
        self.last_heard_ms = now_ms();
        let kind = get(data, "type").as_string().unwrap_or_default();
        match kind.as_str() {
            "reply" => {
                let id = get(data, "id").as_f64().unwrap_or(-1.0) as u64;
                let text = get(data, "text").as_string().unwrap_or_default();
                self.outstanding.retain(|r| *r != id);
                self.replies.insert(id, text);
                self.last_request_ms = get(data, "ms").as_f64();
            }
            "ready" => self.load_ms = get(data, "ms").as_f64(),
            "failed" => {
                let message = get(data, "message").as_string().unwrap_or_default();
                self.broken = Some(format!("Python (Pyodide) did not start: {message}"));
                self.fail_outstanding(
                    FailureKind::Runtime,
                    self.broken.clone().unwrap_or_default(),
                );
            }
            _ => return,
        }
        wake();
    }

    /// Send one request; its id (answers come to [`Shared::replies`] when `reply`; `tools`:
    /// it needs the validator's flake8 and the fixer unpacked first).
    fn send(this: &Rc<RefCell<Self>>, text: &str, reply: bool, tools: bool) -> u64 {
        let started = Self::ensure_worker(this);
        let mut shared = this.borrow_mut();
        shared.next_request += 1;
        let id = shared.next_request;
        if let Err(why) = started {
            shared.broken = Some(why);
        }
        if let Some(why) = shared.broken.clone() {
            if reply {
                shared
                    .replies
                    .insert(id, failed_reply(FailureKind::Runtime, &why));
            }
            return id;
        }
        if shared.outstanding.is_empty() {
            shared.last_heard_ms = now_ms();
        }
        let message = js_sys::Object::new();
        set(&message, "type", &"request".into());
        set(&message, "id", &(id as f64).into());
        set(&message, "text", &text.into());
        set(&message, "reply", &reply.into());
        set(&message, "tools", &tools.into());
        let posted = shared
            .worker
            .as_ref()
            .map(|w| w.post_message(&message).is_ok())
            .unwrap_or(false);
        if reply {
            if posted {
                shared.outstanding.push(id);
            } else {
                shared.replies.insert(
                    id,
                    failed_reply(FailureKind::Runtime, "could not reach the Python worker"),
                );
            }
        }
        id
    }

    /// Stop a worker that has been silent past the limit while it had work: its calls fail
    /// as timed out, and the next request starts a new worker.
    fn watch(&mut self, limit_secs: f64) {
        if self.outstanding.is_empty() || self.worker.is_none() {
            return;
        }
        let silent_ms = now_ms() - self.last_heard_ms;
        // Loading Pyodide itself is not a call: it gets its own, longer allowance.
        let allowance_ms = if self.load_ms.is_some() {
            limit_secs * 1000.0 + SILENCE_SLACK_MS
        } else {
            60_000.0
        };
        if silent_ms <= allowance_ms {
            return;
        }
        if let Some(worker) = self.worker.take() {
            worker.terminate();
        }
        self._on_message = None;
        self.load_ms = None;
        self.fail_outstanding(
            FailureKind::TimedOut,
            format!(
                "a call ran past {limit_secs} s (the worker was silent for {:.1} s and was \
                 stopped; the next run starts a fresh Python)",
                silent_ms / 1000.0
            ),
        );
    }

    fn fail_outstanding(&mut self, kind: FailureKind, message: String) {
        for id in std::mem::take(&mut self.outstanding) {
            self.replies.insert(id, failed_reply(kind, &message));
        }
    }
}

/// A reply that says the request failed.
fn failed_reply(kind: FailureKind, message: &str) -> String {
    serde_json::json!({
        "ok": false,
        "failure": {"kind": kind, "message": message},
    })
    .to_string()
}

fn set(object: &js_sys::Object, key: &str, value: &JsValue) {
    let _ = js_sys::Reflect::set(object, &key.into(), value);
}

fn get(object: &JsValue, key: &str) -> JsValue {
    js_sys::Reflect::get(object, &key.into()).unwrap_or(JsValue::UNDEFINED)
}

/// A run of the file in the worker.
struct Run {
    load: u64,
    generation: u64,
    waypoints_sent: Option<Arc<[DVec2]>>,
    calls: u64,
}

/// A batch with the worker: per [`Calls`], its run, its request and its params.
struct Batch {
    parts: Vec<(RunId, u64, Vec<Params>)>,
}

/// The runs of one Python file in the page's worker.
pub struct PyodideHost {
    shared: Rc<RefCell<Shared>>,
    source: PythonSource,
    time_limit_secs: f64,
    runs: HashMap<RunId, Run>,
    batches: HashMap<Ticket, Batch>,
    next_ticket: Ticket,
}

impl PyodideHost {
    pub fn new(source: &PythonSource) -> Self {
        Self {
            shared: shared_for(source),
            source: source.clone(),
            time_limit_secs: DEFAULT_TIME_LIMIT_SECS,
            runs: HashMap::new(),
            batches: HashMap::new(),
            next_ticket: 0,
        }
    }

    /// The answer of a request, once there is one (taken).
    fn take(&self, id: u64) -> Option<String> {
        self.shared.borrow_mut().replies.remove(&id)
    }

    fn has(&self, id: u64) -> bool {
        self.shared.borrow().replies.contains_key(&id)
    }
}

impl RewardHost for PyodideHost {
    fn open_run(&mut self) -> RunId {
        let run = {
            let mut shared = self.shared.borrow_mut();
            shared.next_run += 1;
            shared.next_run
        };
        let load = Shared::send(&self.shared, &load_request(run, &self.source), true, false);
        let generation = self.shared.borrow().generation;
        self.runs.insert(
            run,
            Run {
                load,
                generation,
                waypoints_sent: None,
                calls: 0,
            },
        );
        run
    }

    fn close_run(&mut self, run: RunId) {
        if let Some(info) = self.runs.remove(&run) {
            self.shared.borrow_mut().replies.remove(&info.load);
            if info.generation == self.shared.borrow().generation {
                Shared::send(&self.shared, &drop_request(run), false, false);
            }
        }
    }

    fn submit(&mut self, batch: Vec<Calls>) -> Ticket {
        let mut parts = Vec::with_capacity(batch.len());
        let generation = self.shared.borrow().generation;
        for Calls { run, params } in batch {
            let Some(info) = self.runs.get_mut(&run) else {
                continue;
            };
            if info.generation != generation {
                // The worker that held this run's module was stopped.
                let mut shared = self.shared.borrow_mut();
                shared.next_request += 1;
                let id = shared.next_request;
                shared.replies.insert(
                    id,
                    failed_reply(
                        FailureKind::Runtime,
                        "the Python worker was restarted after a call ran past the time limit: \
                         this run's module is gone",
                    ),
                );
                drop(shared);
                parts.push((run, id, params));
                continue;
            }
            // A run's calls are of one track: the waypoints of the first go with the request
            // when the worker does not hold them yet.
            let waypoints = params.first().map(|p| p.waypoints.clone());
            let send = waypoints
                .as_ref()
                .and_then(|w| waypoints_to_send(&mut info.waypoints_sent, w));
            let refs: Vec<&Params> = params.iter().collect();
            let text = call_request(run, &refs, send);
            let id = Shared::send(&self.shared, &text, true, false);
            parts.push((run, id, params));
        }
        self.next_ticket += 1;
        self.batches.insert(self.next_ticket, Batch { parts });
        self.next_ticket
    }

    fn poll(&mut self, ticket: Ticket) -> Option<Scored> {
        self.shared.borrow_mut().watch(self.time_limit_secs);
        let batch = self.batches.get(&ticket)?;
        let ready = batch.parts.iter().all(|(run, id, _)| {
            self.has(*id) && self.runs.get(run).is_none_or(|r| self.has(r.load))
        });
        if !ready {
            return None;
        }
        let batch = self.batches.remove(&ticket)?;
        let mut scored = Scored::default();
        for (k, (run, id, params)) in batch.parts.into_iter().enumerate() {
            let text = self.take(id).unwrap_or_default();
            let Some(info) = self.runs.get_mut(&run) else {
                continue;
            };
            // A run whose file did not load fails with that, whatever its calls answered.
            let load_failure = self
                .shared
                .borrow()
                .replies
                .get(&info.load)
                .and_then(|t| Reply::parse(t).ok())
                .and_then(|mut r| r.failure());
            let mut reply = match Reply::parse(&text) {
                Ok(reply) => reply,
                Err(failure) => {
                    scored.rewards.push(Vec::new());
                    scored.failure = Some((k, failure));
                    break;
                }
            };
            let rewards = totals_as_breakdowns(&reply.rewards, info.calls);
            info.calls += rewards.len() as u64;
            let failure = load_failure.or_else(|| reply.failure());
            let done = rewards.len();
            scored.rewards.push(rewards);
            if let Some(failure) = failure {
                let failure = match params.get(done) {
                    Some(p) => failure.at_call(p),
                    None => failure,
                };
                scored.failure = Some((k, failure));
                break;
            }
        }
        Some(scored)
    }
}
