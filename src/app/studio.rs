//! [`RewardStudioApp`]: the app itself, what it holds and how it starts, saves and runs a
//! frame (eframe's `App`). What it does with a command is `apply.rs`, what a frame draws
//! `layout.rs`, the work a frame moves on `work.rs`.

use crate::app::canvas::editor;
use crate::app::command::Command;
use crate::app::io::files;
use crate::app::io::log_job::LoadedLog;
use crate::app::io::log_job::LogJob;
use crate::app::io::track_downloads::{TrackDownloads, Waiting};
use crate::app::live::LoadedTrack;
use crate::app::live::{Inputs, Live};
use crate::app::message::Message;
use crate::app::panels::playback::Playback;
use crate::app::state::{
    DEFAULT_PRESET, STORAGE_KEY, State, UNREADABLE_SAVE_FILE, UNREADABLE_STORAGE_KEY,
};
use crate::app::{code_offer, history};
use crate::deepracer::action_space::ActionSpace;
use crate::policy::Policy;
use crate::reward::{Design, presets};
use crate::sim::Episode;
use crate::track::catalog;
use crate::track::drawn::DrawnTrack;
use crate::track::source::TrackSource;

pub struct RewardStudioApp {
    /// What a reload restores.
    pub(super) state: State,
    /// What is derived from the state and the inputs below (`live/mod.rs`).
    pub(super) live: Live,
    /// Inputs kept in memory only: a log loaded for replay, a policy file (with its name), and
    /// the trained policy at the moment design A was pinned.
    pub(super) log: Option<LoadedLog>,
    pub(super) loaded_policy: Option<(String, Policy)>,
    pub(super) pinned_policy: Option<Policy>,
    /// Undo and redo of the design and of the drawing.
    pub(super) history: history::History<Design>,
    pub(super) drawing_history: history::History<DrawnTrack>,
    /// A log being read, a piece per frame.
    pub(super) log_job: Option<LogJob>,
    /// Built-in tracks being fetched (the web), and the work waiting for them.
    pub(super) downloads: TrackDownloads,
    /// What the UI keeps between frames that is neither saved nor derived.
    pub(super) ui: UiState,
}

#[derive(Default)]
pub(super) struct UiState {
    pub(super) playback: Playback,
    pub(super) editor: editor::EditorUi,
    /// Open the comparison section in the next frame (after a pin).
    pub(super) reveal_compare: bool,
    /// Text for the clipboard, handed over in the next frame (egui takes it inside a frame).
    pub(super) pending_copy: Option<String>,
    /// The last share link made (fragment, without `#`).
    pub(super) last_link: Option<String>,
    /// The address bar shows a share link of the current state (web).
    pub(super) link_in_address_bar: bool,
    pub(super) inbox: files::FileInbox,
    /// The context of the last frame (the file picker reports back through it).
    pub(super) ctx: Option<egui::Context>,
    pub(super) message: Option<Message>,
    /// The waypoint hovered in the track view or the plot this frame.
    pub(super) hovered_waypoint: Option<usize>,
    pub(super) frames: u64,
    /// The time the last frame took on the CPU (logic and paint submission), as eframe
    /// reports it.
    pub(super) last_frame_cpu_secs: Option<f32>,
    /// The Python panel's text between applies.
    pub(super) code: crate::app::panels::code_panel::CodeEditor,
    /// The validator's checks and the fixer, asked of a Python worker.
    pub(super) tools: crate::python::Tools,
    /// Python from elsewhere waiting for the user's yes.
    pub(super) code_offer: Option<code_offer::CodeOffer>,
    /// A save that did not read, to keep aside at the next save (before it is saved over).
    pub(super) unreadable_save: Option<String>,
    /// Why the last save failed, once it has been said.
    pub(super) save_problem: Option<String>,
    /// When the drawing last changed, and when the editor last had the racing line
    /// computed: the line follows a drag at most every [`EDITOR_LINE_REFRESH_SECS`]
    /// and once the drawing has been still for [`EDITOR_LINE_SETTLE_SECS`].
    pub(super) drawing_changed: Option<web_time::Instant>,
    pub(super) editor_line_computed: Option<web_time::Instant>,
    /// The spot the audit's steering × speed grid is for (station m, share of the half
    /// width): the one last hovered while the landscape is shown.
    pub(super) audit_spot: Option<(f64, f64)>,
    /// How the audit's table is sorted.
    pub(super) audit_sort: crate::app::panels::audit_view::Sort,
    /// How the track view mapped metres to the screen in the last frame.
    pub(super) track_transform: Option<crate::app::canvas::track_view::ScreenFromWorld>,
}

impl RewardStudioApp {
    /// Start from saved state when there is one.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        // The web build carries cut-down fonts and lets the browser draw the rest
        // (`fonts.rs`); the desktop keeps egui's whole ones.
        #[cfg(target_arch = "wasm32")]
        cc.egui_ctx.set_fonts(crate::app::fonts::definitions());
        // The Python hosts' answers ask for the frame that takes them.
        crate::python::on_answer({
            let ctx = cc.egui_ctx.clone();
            move || ctx.request_repaint()
        });
        Self::from_storage(cc.storage)
    }

    /// Start from the state saved in `storage` (the browser's local storage, or eframe's file
    /// natively), or from the defaults: JSON, or RON as apps before 0.4.0 saved it.
    /// A save that no longer reads starts the defaults, with a message saying why.
    pub fn from_storage(storage: Option<&dyn eframe::Storage>) -> Self {
        let Some(text) = storage.and_then(|storage| storage.get_string(STORAGE_KEY)) else {
            return Self::with_state(State::default());
        };
        let state = if text.trim_start().starts_with('{') {
            serde_json::from_str::<State>(&text).map_err(|e| e.to_string())
        } else {
            // Saved in RON (before 0.4.0): read as the JSON it maps to.
            crate::util::ron_to_json::ron_to_json(&text)
                .map_err(|e| e.to_string())
                .and_then(|json| serde_json::from_str::<State>(&json).map_err(|e| e.to_string()))
        };
        match state {
            Ok(state) => Self::with_state(state),
            Err(e) => {
                // The save is kept aside before anything is saved over it ([`Self::save`]).
                let mut app = Self::with_state(State::default());
                app.show_error(format!(
                    "Could not restore the saved session ({e}); starting from the defaults. \
                     The save is kept aside, under {UNREADABLE_STORAGE_KEY}."
                ));
                if let Some(message) = &mut app.ui.message {
                    message.download = Some((UNREADABLE_SAVE_FILE.to_owned(), text.clone()));
                }
                app.ui.unreadable_save = Some(text);
                app
            }
        }
    }

    /// Start from `state`; a saved track that no longer exists falls back to the default, with
    /// a message saying so.
    pub fn with_state(mut state: State) -> Self {
        // A saved built-in track the web build has still to fetch: the default one until it
        // has come.
        let mut downloads = TrackDownloads::default();
        if let Some(entry) = state.track.builtin_stem().and_then(catalog::find)
            && !entry.is_available()
        {
            let saved = std::mem::take(&mut state.track);
            downloads.wait(Waiting::Restore(saved), vec![entry]);
        }
        let (track, message) = match LoadedTrack::from_state(&state) {
            Ok(track) => (track, None),
            Err(why) => {
                state.track = TrackSource::default();
                let track = LoadedTrack::from_state(&state)
                    .expect("the default built-in track loads (checked by the tests)");
                let message = Message {
                    text: format!(
                        "Could not restore the saved track: {why}. Showing re:Invent 2018."
                    ),
                    is_error: true,
                    download: None,
                };
                (track, Some(message))
            }
        };
        if let Err(problem) = state.design.validate() {
            log::warn!("the saved design is not valid ({problem:?}); using the paper preset");
            state.design = presets::preset(DEFAULT_PRESET).expect("the default preset exists");
        }
        if let Some(Err(problem)) = state.pinned.as_ref().map(Design::validate) {
            log::warn!("the saved design A is not valid ({problem:?}); unpinned");
            state.pinned = None;
        }
        if let Err(problem) = state.action_space.validate() {
            log::warn!("the saved action space is not valid ({problem}); using the default");
            state.action_space = ActionSpace::default();
        }
        let live = Live::new(
            track,
            Inputs {
                state: &state,
                log: None,
                loaded_policy: None,
                pinned_policy: None,
            },
        );
        let mut ui = UiState {
            message,
            ..UiState::default()
        };
        ui.playback.clamp(live.episode.steps.len());
        Self {
            state,
            live,
            log: None,
            loaded_policy: None,
            pinned_policy: None,
            history: history::History::default(),
            drawing_history: history::History::default(),
            log_job: None,
            downloads,
            ui,
        }
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn track(&self) -> &LoadedTrack {
        &self.live.track
    }

    pub fn episode(&self) -> &Episode {
        &self.live.episode
    }

    /// The last share link made (its fragment, without `#`).
    pub fn last_link(&self) -> Option<&str> {
        self.ui.last_link.as_deref()
    }

    /// Design A's episode in the comparison's mode (None while nothing is pinned).
    pub fn comparison_episode(&self) -> Option<&Episode> {
        self.live
            .comparison
            .as_ref()
            .map(|c| c.a(self.state.compare_mode))
    }

    /// The playback step and whether it is playing.
    pub fn playback(&self) -> (usize, bool) {
        (self.ui.playback.step, self.ui.playback.playing)
    }

    /// Iterations the trained-policy driver has learned (`None` when it is not chosen).
    pub fn training_iterations(&self) -> Option<usize> {
        self.live.training.as_ref().map(|t| t.curve.len())
    }

    /// The share of the log being read (`None` when none is).
    pub fn loading_progress(&self) -> Option<f32> {
        self.log_job.as_ref().map(|j| j.progress())
    }

    /// The built-in tracks being fetched, by name, while work waits for them.
    pub fn downloading(&self) -> Option<String> {
        let names: Vec<String> = self
            .downloads
            .in_flight()
            .map(|entry| entry.display_name())
            .collect();
        (!names.is_empty()).then(|| names.join(", "))
    }

    /// The file name of the policy loaded by the user.
    pub fn loaded_policy_file(&self) -> Option<&str> {
        self.loaded_policy.as_ref().map(|(f, _)| f.as_str())
    }

    /// The file and row count of the log loaded for replay.
    pub fn loaded_log(&self) -> Option<(&str, usize)> {
        self.log.as_ref().map(|l| (l.file.as_str(), l.rows().len()))
    }

    /// The loaded run, when there is one.
    pub fn loaded_run(&self) -> Option<&crate::deepracer::run::Run> {
        self.log.as_ref().map(|l| l.run.as_ref())
    }

    /// The share of the loaded run analysed, while an analysis is made.
    pub fn run_analysis_progress(&self) -> Option<f32> {
        self.live.run_analysis.progress(self.log.as_ref())
    }

    /// The loaded run's last finished analysis.
    pub fn run_analysis(&self) -> Option<&crate::analysis::run::RunAnalysis> {
        self.live.run_analysis.analysis()
    }

    /// Whether the racing line computed last is the one of the track in use and the state
    /// (the editor lets it lag a drag: [`EDITOR_LINE_REFRESH_SECS`]).
    pub fn racing_line_is_current(&self) -> bool {
        self.live
            .racing_line
            .is_current(&self.live.track.track, &self.state)
    }

    /// The fit to the racing line made last on this track, with what it found.
    pub fn fitted_actions(&self) -> Option<&crate::drivers::racing_line::LineActions> {
        self.live.fitted_actions.as_ref()
    }

    /// The `reward_function.py` of the current design (`None` if the export failed).
    pub fn export_text(&self) -> Option<&str> {
        self.live.export.result.as_ref().ok().map(String::as_str)
    }

    /// Switch the colour theme (scripting and tests; the top bar has the same switch).
    pub fn set_theme(&self, preference: egui::ThemePreference) {
        if let Some(ctx) = &self.ui.ctx {
            ctx.set_theme(preference);
            ctx.request_repaint();
        }
    }

    /// Ask for a new frame (after a command from outside the UI).
    pub fn request_repaint(&self) {
        if let Some(ctx) = &self.ui.ctx {
            ctx.request_repaint();
        }
    }

    pub fn message(&self) -> Option<&Message> {
        self.ui.message.as_ref()
    }

    /// The last comparison of the loaded run with the preview's training of it.
    pub fn preview(&self) -> Option<&crate::analysis::preview::PreviewComparison> {
        self.live.preview.last()
    }

    /// The preview's training under way: (seed, iterations done, iterations a seed).
    pub fn preview_progress(&self) -> Option<(u64, usize, usize)> {
        self.live.preview.progress()
    }

    /// The "Train for real" window's last bundle (or why the target refused it).
    pub fn bundle(
        &self,
    ) -> Option<&Result<crate::export::bundle::Bundle, crate::export::bundle::BundleError>> {
        self.live.bundle.last()
    }

    /// Whether something waits on a Python answer: the live episode's or design A's scoring,
    /// a run's re-scoring, a check or a fix.
    pub fn is_waiting_on_python(&self) -> bool {
        self.live.is_scoring()
            || self.live.audit.is_waiting()
            || self.live.run_analysis.is_waiting()
            || self.live.preview.is_waiting()
            || self.ui.code.pending_check.is_some()
            || self.ui.code.pending_fix.is_some()
    }

    /// Say that the session was not saved, and why (once for each reason, not at every save).
    fn save_failed(&mut self, why: String) {
        if self.ui.save_problem.as_deref() == Some(why.as_str()) {
            return;
        }
        self.show_error(format!(
            "The session was not saved: {why}. What changed since the last save will not come \
             back after a reload."
        ));
        self.ui.save_problem = Some(why);
        self.request_repaint();
    }

    /// The Python file from elsewhere waiting for the user's answer.
    pub fn code_offer(&self) -> Option<&code_offer::CodeOffer> {
        self.ui.code_offer.as_ref()
    }

    /// What the last accepted offer replaced (its undo is available while this is `Some`).
    pub fn replaced_python(&self) -> Option<&code_offer::Replaced> {
        self.state.replaced_python.as_ref()
    }

    /// How many frames have been drawn: proof for the browser tests that the app runs.
    pub fn frames(&self) -> u64 {
        self.ui.frames
    }

    /// Where on the screen (points) the track view drew the centre-line point at `fraction`
    /// of the lap, moved `offset_m` to its left: for scripts that click the track.
    pub fn track_screen_point(&self, fraction: f64, offset_m: f64) -> Option<[f32; 2]> {
        let transform = self.ui.track_transform?;
        let centre = self.live.track.track.centre_line();
        let length_m = centre.length_m();
        let at = |f: f64| centre.interpolate(crate::util::math::rem_euclid(f, 1.0) * length_m);
        let (here, ahead) = (at(fraction), at(fraction + 0.001));
        let along = (ahead - here).try_normalize()?;
        let point = here + along.perp() * offset_m;
        let p = transform.apply(point);
        Some([p.x, p.y])
    }

    /// A JSON summary of what is on screen, for end-to-end tests and scripting.
    pub fn status_json(&self) -> String {
        let bundle = self.bundle_status();
        // Apart: the summary is already as deep as `json!` expands.
        let race = serde_json::json!({
            "type": self.state.race.race_type.code(),
            "objects": self.live.episode.steps.first()
                .and_then(|s| s.scene.as_ref())
                .map_or(0, |scene| scene.objects().len()),
            "placing_boxes": self.state.view.placing_boxes,
            // A fixed layout's boxes: [fraction of the lap, lane code].
            "positions": match &self.state.race.obstacles.layout {
                crate::deepracer::objects::ObstacleLayout::Fixed { positions } => positions
                    .iter()
                    .map(|p| serde_json::json!([p.fraction, p.lane.code()]))
                    .collect::<Vec<_>>(),
                _ => Vec::new(),
            },
            "plans_round_objects": self.state.driver.plan_round_objects,
        });
        let mut status = serde_json::json!({
            "frames": self.ui.frames,
            "frame_cpu_ms": self.ui.last_frame_cpu_secs.map(|s| f64::from(s) * 1e3),
            "track": self.live.track.id,
            "track_name": self.live.track.name,
            "waypoints": self.live.track.track.waypoints_m().len(),
            "length_m": self.live.track.track.length_m(),
            "message": self.ui.message.as_ref().map(|m| m.text.clone()),
            "design": self.state.design.name,
            "driver": self.state.driver.kind,
            "action_space": self.state.action_space,
            "log": self.loaded_log().map(|(file, _)| file),
            "loading": self.loading_progress(),
            "downloading": self.downloading(),
            "wasm_memory_bytes": wasm_memory_bytes(),
            "run": self.log.as_ref().map(|log| serde_json::json!({
                "episodes": log.run.episodes.len(),
                "files": log.run.files.len(),
                "workers": log.run.workers,
                "world_name": log.run.facts.world_name,
                "found": log.found.as_ref().map(|f| f.entry.file_stem),
                "track_note": log.found.as_ref().and_then(|f| f.note()),
                "analysed": self.run_analysis().is_some(),
                "analysing": self.live.run_analysis.progress(Some(log)).is_some(),
                "rescored_by": self.live.run_analysis.rescored_by(),
                "mean_reward_rescored_0": self.run_analysis().and_then(|a| a.iterations.first()).and_then(|r| r.mean_reward_rescored),
                "iterations": self.run_analysis().map(|a| a.iterations.len()),
                "evaluation": self.run_analysis().map(|a| a.evaluation.iter().map(|r| serde_json::json!({
                    "trial": r.trial,
                    "lap_s": r.lap_secs,
                    "lap_s_metrics": r.metrics_lap_secs,
                })).collect::<Vec<_>>()),
                "show_window": self.state.show_run,
                "heatmap": self.state.view.heatmap,
            })),
            "training_iterations": self.training_iterations(),
            "episode": self.live.episode.metrics(),
            "playback_step": self.ui.playback.step,
            "playing": self.ui.playback.playing,
            "editing": self.state.editing,
            "drawn_points": self.state.drawn.controls.len(),
            "drawing_error": self.live.drawing.error,
            "drawing_warnings": self.live.drawing.warnings,
            "pinned": self.state.reward_a().map(|a| a.name().to_owned()),
            "a_episode": self.comparison_episode().map(Episode::metrics),
            "link": self.last_link(),
            "traces": self.state.traces,
            "racing_line": self.state.view.show_racing_line.then(|| self.live.racing_line.last()).flatten().map(|line| match &line.plan {
                Ok(plan) => serde_json::json!({
                    "lap_from_rest_s": plan.line.profile.lap_from_rest_secs,
                    "centre_lap_from_rest_s": plan.centre.lap_from_rest_secs,
                    "length_m": plan.line.length_m(),
                    "compute_ms": line.compute_ms,
                }),
                Err(why) => serde_json::json!({ "error": why }),
            }),
            "code_offer": self.ui.code_offer.as_ref().map(|o| serde_json::json!({
                "file": o.source.file_name,
                "from": o.from(),
                "lines": o.source.code.lines().count(),
            })),
            "undo_code_offer": self.state.replaced_python.as_ref().map(code_offer::Replaced::restores),
            "python": self.state.python.as_ref().map(|p| serde_json::json!({
                "file": p.file_name,
                "origin": p.origin,
                "in_use": self.state.use_python,
                "scoring": self.live.python.as_ref().is_some_and(|l| l.is_scoring()),
                "last_scoring_ms": self.live.python.as_ref().and_then(|l| l.last_scoring_ms),
            })),
            "verdict": self.ui.code.verdict.as_ref().map(|v| serde_json::json!({
                "passes": v.passes(),
                "rules": v.rules.iter().map(ToString::to_string).collect::<Vec<_>>(),
                "flake8": v.flake8.as_ref().map(|p| {
                    p.iter().map(|p| format!("{}:{}: {} {}", p.line, p.col, p.code, p.message))
                        .collect::<Vec<_>>()
                }).map_err(Clone::clone),
                "runtime": v.runtime,
            })),
            "checking": self.ui.code.pending_check.is_some() || self.ui.code.pending_fix.is_some(),
            "fix_proposed": self.ui.code.proposed_fix.is_some(),
            "failure": self.live.episode.failure.as_ref().map(|f| serde_json::json!({
                "kind": f.kind,
                "message": f.to_string(),
                "line": f.line,
                "steps": f.steps(),
                "traceback": f.traceback,
            })),
        });
        status["race"] = race;
        status["audit"] = self.audit_json();
        status["bundle"] = bundle;
        if self.log.is_some() {
            status["run"]["preview"] = serde_json::json!({
                "progress": self.live.preview.progress(),
                "failure": self.live.preview.failure(),
                "comparison": self.live.preview.last(),
            });
        }
        if let Some(verdict) = &self.ui.code.verdict {
            // The object-key checker's findings by rule and line (the macro is at its limit).
            status["verdict"]["object_keys"] = match &verdict.object_keys {
                Ok(findings) => serde_json::json!(findings),
                Err(why) => serde_json::json!({ "error": why }),
            };
        }
        // The trained driver's trainer (the macro is at its limit).
        status["algorithm"] = serde_json::json!(self.state.driver.algorithm);
        status.to_string()
    }

    /// The "Train for real" window as the page's scripts read it: its target, the values and
    /// findings it shows, the files it writes.
    fn bundle_status(&self) -> serde_json::Value {
        let finding = |f: &crate::export::bundle::Finding| serde_json::json!({ "input": format!("{:?}", f.input), "text": f.text });
        let (values, warnings, problems, files) = match self.live.bundle.last() {
            Some(Ok(bundle)) => (
                bundle
                    .values
                    .iter()
                    .map(|v| serde_json::json!({ "file": v.file, "key": v.key, "value": v.value }))
                    .collect(),
                bundle.warnings.iter().map(finding).collect(),
                Vec::new(),
                bundle.files.iter().map(|f| f.path).collect(),
            ),
            Some(Err(e)) => (
                Vec::new(),
                Vec::new(),
                e.problems.iter().map(finding).collect(),
                Vec::new(),
            ),
            None => (Vec::new(), Vec::new(), Vec::new(), Vec::new()),
        };
        serde_json::json!({
            "shown": self.state.show_bundle,
            "target": self.state.bundle.target,
            "values": values,
            "warnings": warnings,
            "problems": problems,
            "files": files,
        })
    }

    /// The audit as the page's scripts read it: shown, its ranking and warnings (or why the
    /// reward failed), and the landscape drawn.
    fn audit_json(&self) -> serde_json::Value {
        let audit = &self.live.audit;
        let battery = audit.battery().map(|paid| match paid {
            Ok(paid) => serde_json::json!({
                "ranking": paid.audit.ranking,
                "warnings": paid.audit.warnings,
                "fast_lap_tau": paid.audit.fast_lap_tau,
                "paid_ms": audit.battery_ms(),
            }),
            Err(failure) => serde_json::json!({ "error": failure.to_string() }),
        });
        let landscape = audit.landscape().map(|paid| match paid {
            Ok(paid) => serde_json::json!({
                "probes": paid.values.len(),
                "range": crate::analysis::landscape::finite_range(&paid.values),
                "speed_mps": paid.settings.speed_mps,
            }),
            Err(failure) => serde_json::json!({ "error": failure.to_string() }),
        });
        serde_json::json!({
            "reward": audit.battery_reward().map(|r| r.name().to_owned()),
            "shown": self.state.show_audit,
            "waiting": audit.is_waiting(),
            "battery": battery,
            "landscape_shown": self.state.view.landscape.shown,
            "landscape": landscape,
            "actions": audit.actions().map(|a| a.as_ref().map(|a| a.values.len()).ok()),
        })
    }

    /// The live episode's called steps as JSON lines, as `reward-studio score` writes them
    /// (`params`, `reward`): for checking the page's rewards against CPython.
    pub fn trace_json(&self) -> String {
        let mut out = String::new();
        for step in &self.live.episode.steps {
            if let Some(reward) = &step.reward {
                let line = serde_json::json!({"params": step.params, "reward": reward.total});
                out.push_str(&line.to_string());
                out.push('\n');
            }
        }
        out
    }
}

/// The wasm module's linear memory (it only grows: its size is the peak); none natively.
fn wasm_memory_bytes() -> Option<u64> {
    #[cfg(target_arch = "wasm32")]
    {
        Some(core::arch::wasm32::memory_size(0) as u64 * 65_536)
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        None
    }
}

impl eframe::App for RewardStudioApp {
    /// The work the frame moves on (`work.rs`), before it draws; also while the window is
    /// hidden.
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.work(ctx);
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.ui.frames += 1;
        self.ui.last_frame_cpu_secs = frame.info().cpu_usage;
        let mut commands = Vec::new();
        for batch in self.ui.inbox.collect(ui.ctx()) {
            let mut read = Vec::with_capacity(batch.len());
            for (file, bytes) in batch {
                match bytes {
                    Ok(bytes) => read.push((file, bytes)),
                    Err(why) => self.show_error(format!("{file}: could not read the file: {why}")),
                }
            }
            match read.len() {
                0 => {}
                1 => {
                    let (file, bytes) = read.pop().expect("one");
                    commands.push(Command::LoadFile { file, bytes });
                }
                _ => commands.push(Command::LoadFiles(read)),
            }
        }
        commands.extend(self.draw(ui));
        files::show_drop_hint(ui.ctx());
        for command in commands {
            self.apply(command);
        }
    }

    /// The state as JSON, which the app reads and writes anyway (designs, links): RON, what
    /// eframe's `set_value` writes, would put a second serialiser of every state type in the
    /// page (0.3 MB of the module). On the web that is all that is kept: eframe's
    /// `persistence` (egui's memory — panel sizes, windows — in RON) is the desktop's only.
    ///
    /// A save that did not read is first kept aside under [`UNREADABLE_STORAGE_KEY`], and the
    /// state is not saved over it unless that worked; a save that fails says why in the app
    /// (once per reason).
    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if let Some(text) = self.ui.unreadable_save.take()
            && let Err(why) = files::store(storage, UNREADABLE_STORAGE_KEY, &text)
        {
            self.ui.unreadable_save = Some(text);
            return self.save_failed(why);
        }
        let stored = serde_json::to_string(&self.state)
            .map_err(|e| e.to_string())
            .and_then(|text| files::store(storage, STORAGE_KEY, &text));
        match stored {
            Ok(()) => self.ui.save_problem = None,
            Err(why) => self.save_failed(why),
        }
    }

    /// eframe's default, spelt out: the session is saved this often, and when the page is
    /// hidden or the window closes.
    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(30)
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
