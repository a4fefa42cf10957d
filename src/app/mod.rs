//! The Reward Studio user interface (egui). Depends on the pure core; nothing in the core
//! depends on this module.
//!
//! Shape (after egui_demo_app): one persisted [`State`]; panels draw from it and return
//! [`Command`]s, which [`RewardStudioApp::apply`] carries out after the frame.

mod compare;
mod designer;
mod driver_panel;
mod editor;
mod export_panel;
mod files;
mod history;
mod log_job;
mod paper_view;
mod playback;
pub mod plot_panel;
mod side_panel;
pub mod track_view;
mod training;

use serde::{Deserialize, Serialize};

use crate::deepracer::action_space::{ActionSpace, ModelMetadata};
use crate::deepracer::simtrace::{self, LogRow};
use crate::drivers::{DriverSpec, EpisodeSource, Greedy, SpeedChoice};
use crate::export::share;
use crate::reward::{Design, RewardEngine, presets};
use crate::sim::{Episode, Simulator};
use crate::track::Track;
use crate::track::catalog;
use crate::track::drawn::DrawnTrack;
use crate::track::file as track_file;
use crate::train::Algorithm;
use crate::train::ppo::Hyperparameters;

use track_view::TrackViewState;

/// Everything a user would lose on reload. `#[serde(default)]` keeps old saves loading after
/// fields are added.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct State {
    /// The built-in track in use, by file stem (`reinvent_base`), when no user track is.
    pub track_stem: String,
    /// A track the user loaded from a file; while set, it is the track in use.
    pub user_track: Option<UserTrack>,
    /// Drive the track the other way (`REVERSE_DIR`: all polylines reversed, `is_reversed`).
    pub reverse: bool,
    /// The community simulator's rule (≥ 2026-03-12): drop duplicated waypoints.
    pub drop_duplicate_waypoints: bool,
    pub view: TrackViewState,
    /// The reward design being edited.
    pub design: Design,
    /// The preset the design started from (for "Reset to preset").
    pub preset: String,
    pub driver: DriverSettings,
    /// The action space the driver maps its commands onto (and the export's metadata).
    pub action_space: ActionSpace,
    /// The export panel is open.
    pub show_export: bool,
    /// The plots beside the reward plot, stacked (linked x axes).
    pub traces: Vec<plot_panel::TraceKind>,
    /// The track editor's drawing (kept while another track is in use).
    pub drawn: DrawnTrack,
    /// The centre of the window shows the track editor.
    pub editing: bool,
    /// Zoom and pan of the editor, and the area it shows at zoom 1 (min x, min y, max x,
    /// max y in metres).
    pub editor_view: TrackViewState,
    pub editor_frame_m: [f64; 4],
    /// Design A of a comparison (the live design is B).
    pub pinned: Option<Design>,
    pub compare_mode: compare::CompareMode,
    /// Colour the trail by B − A (while a design is pinned) instead of by B's reward.
    pub trail_by_difference: bool,
    /// The paper's figures, drawn from the live design.
    pub show_paper: bool,
}

impl Default for State {
    fn default() -> Self {
        Self {
            track_stem: catalog::DEFAULT_TRACK.to_owned(),
            user_track: None,
            reverse: false,
            drop_duplicate_waypoints: false,
            view: TrackViewState::default(),
            design: presets::preset(DEFAULT_PRESET).expect("the default preset exists"),
            preset: DEFAULT_PRESET.to_owned(),
            driver: DriverSettings::default(),
            action_space: ActionSpace::default(),
            show_export: false,
            traces: vec![plot_panel::TraceKind::default()],
            drawn: DrawnTrack::default(),
            editing: false,
            editor_view: TrackViewState::default(),
            editor_frame_m: editor::DEFAULT_FRAME_M,
            pinned: None,
            compare_mode: compare::CompareMode::default(),
            trail_by_difference: false,
            show_paper: false,
        }
    }
}

pub const DEFAULT_PRESET: &str = "paper";

/// Who drives the live episode, and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DriverSettings {
    pub kind: DriverKind,
    pub lookahead_m: f64,
    pub speed_plan: SpeedPlanKind,
    /// The curvature speed plan's lateral acceleration.
    pub max_lateral_accel_mps2: f64,
    /// The constant speed plan's speed.
    pub constant_speed_mps: f64,
    pub greedy_horizon_steps: u32,
    /// The episode of the loaded log that the replay shows.
    pub replay_episode: usize,
    /// The trained driver's trainer, and PPO's hyperparameters.
    pub algorithm: Algorithm,
    pub hyperparameters: Hyperparameters,
}

impl DriverSettings {
    /// The driver these settings describe, when it is one the settings alone make (pure
    /// pursuit stands in for a replay without a log and a policy driver without a policy).
    pub fn spec(&self) -> DriverSpec {
        match self.kind {
            DriverKind::Greedy => DriverSpec::Greedy {
                horizon_steps: self.greedy_horizon_steps,
            },
            _ => DriverSpec::PurePursuit {
                lookahead_m: self.lookahead_m,
                speed: match self.speed_plan {
                    SpeedPlanKind::Curvature => SpeedChoice::Curvature {
                        max_lateral_accel_mps2: self.max_lateral_accel_mps2,
                    },
                    SpeedPlanKind::Constant => SpeedChoice::Constant {
                        speed_mps: self.constant_speed_mps,
                    },
                },
            },
        }
    }
}

impl Default for DriverSettings {
    fn default() -> Self {
        Self {
            kind: DriverKind::PurePursuit,
            lookahead_m: 0.5,
            speed_plan: SpeedPlanKind::Curvature,
            max_lateral_accel_mps2: 2.0,
            constant_speed_mps: 1.0,
            greedy_horizon_steps: Greedy::default().horizon_steps,
            replay_episode: 0,
            algorithm: Algorithm::default(),
            hyperparameters: Hyperparameters::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverKind {
    #[default]
    PurePursuit,
    Greedy,
    /// The loaded log's episode (pure pursuit while no log is loaded).
    Replay,
    /// A policy the fast trainer learns from the design's reward, live.
    Trained,
    /// A policy file the user loaded (pure pursuit while none is).
    LoadedPolicy,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedPlanKind {
    #[default]
    Curvature,
    Constant,
}

/// A simtrace CSV or log, loaded for replay (kept in memory only: logs can be large).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedLog {
    pub file: String,
    pub rows: Vec<LogRow>,
    /// Each episode's rows.
    pub episodes: Vec<std::ops::Range<usize>>,
}

impl LoadedLog {
    pub fn episode_label(&self, k: usize) -> String {
        match self.episodes.get(k) {
            Some(range) => {
                let first = &self.rows[range.start];
                let last = &self.rows[range.end - 1];
                format!(
                    "{k}: episode {}, {} steps, {}",
                    first.episode,
                    range.len(),
                    if last.status.is_empty() {
                        "?"
                    } else {
                        &last.status
                    }
                )
            }
            None => "none".to_owned(),
        }
    }
}

/// A user's track, kept in the saved state in our JSON track format.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UserTrack {
    /// The file it came from.
    pub file: String,
    pub json: String,
    /// The drawing it was made from, when it was drawn in the editor (links then carry the
    /// control points instead of the polylines).
    #[serde(default)]
    pub drawn: Option<DrawnTrack>,
}

/// What the user asked for this frame; applied after the frame in one place.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    SelectTrack(String),
    /// A file's bytes (dropped or opened): a track (.npy or our JSON) or a design (JSON); one
    /// that fails to load leaves everything as it was and says why.
    LoadFile {
        file: String,
        bytes: Vec<u8>,
    },
    SetReverse(bool),
    SetDropDuplicateWaypoints(bool),
    /// A changed design (already within its ranges). `gesture`: the pointer is held down (a
    /// slider drag), so undo treats the changes until it is released as one.
    SetDesign {
        design: Box<Design>,
        gesture: bool,
    },
    Undo,
    Redo,
    /// Replace the design with a preset.
    SelectPreset(String),
    SetDriver(DriverSettings),
    SetActionSpace(ActionSpace),
    SetShowExport(bool),
    SetTraces(Vec<plot_panel::TraceKind>),
    /// Offer a text as a file (a browser download; a file in the working folder natively).
    Download {
        file: String,
        text: String,
    },
    /// Show a plain message.
    Notify(String),
    /// Playback of the live episode.
    Play(bool),
    SeekStep(usize),
    StepBy(i64),
    Restart,
    SetPlaybackSpeed(f64),
    ToggleHelp,
    FitView,
    DismissMessage,
    /// Show the browser's file picker.
    OpenFile,
    /// Stop reading the log being loaded (nothing changes).
    CancelLoad,
    /// Pause (true) or continue (false) the training of the trained-policy driver.
    PauseTraining(bool),
    /// Forget the trained policy and learn again.
    RestartTraining,
    /// Open (true) or close the track editor.
    SetEditing(bool),
    /// A changed drawing; `gesture` as for [`Command::SetDesign`]. A valid drawing becomes
    /// the track in use at once.
    SetDrawn {
        drawn: Box<DrawnTrack>,
        gesture: bool,
    },
    UndoDrawing,
    RedoDrawing,
    /// Show the whole drawing in the editor.
    FitEditorView,
    /// Offer the drawing as a file: our JSON track (`json`) or a DeepRacer `.npy`.
    SaveDrawing {
        npy: bool,
    },
    /// Restore the state of a share link (a URL or its `#rs1.…` fragment).
    OpenLink(String),
    /// Put the share link of the current state on the clipboard (and in the address bar).
    CopyLink,
    /// Pin the live design as A of a comparison (None: unpin).
    Pin(bool),
    SetCompareMode(compare::CompareMode),
    SetTrailByDifference(bool),
    SetShowPaper(bool),
}

/// The track in use, with what is derived from it (not persisted).
pub struct LoadedTrack {
    /// The built-in file stem, or the user's file name.
    pub id: String,
    pub name: String,
    pub description: String,
    pub is_builtin: bool,
    pub track: Track,
    pub curvature_per_m: Vec<f64>,
}

pub use crate::track::CURVATURE_WINDOW;

impl LoadedTrack {
    /// The track `state` describes, with its direction and waypoint switches applied.
    fn from_state(state: &State) -> Result<Self, String> {
        Self::from_state_with(state, None)
    }

    /// As [`Self::from_state`], with the user track already built from its JSON (the editor
    /// has it: a drag then builds the track once, not twice).
    fn from_state_with(state: &State, user_track: Option<Track>) -> Result<Self, String> {
        let (id, name, description, is_builtin, track) = match &state.user_track {
            Some(user) => {
                let named = match user_track {
                    Some(track) => track_file::NamedTrack {
                        // The name `track_file::load` would give the JSON (`use_drawing`
                        // writes it with the drawing's name).
                        name: track_file::name_or_stem(
                            &user.file,
                            user.drawn.as_ref().map_or("", |d| d.name.as_str()),
                        ),
                        track,
                    },
                    None => track_file::load(&user.file, user.json.as_bytes())
                        .map_err(|e| e.to_string())?,
                };
                (
                    user.file.clone(),
                    named.name,
                    String::new(),
                    false,
                    named.track,
                )
            }
            None => {
                let entry = catalog::find(&state.track_stem)
                    .ok_or_else(|| format!("there is no built-in track {:?}", state.track_stem))?;
                let track = entry
                    .load()
                    .map_err(|e| format!("{}.npy: {e}", entry.file_stem))?;
                (
                    entry.file_stem.to_owned(),
                    entry.display_name(),
                    entry.description.clone(),
                    true,
                    track,
                )
            }
        };
        let track = if state.drop_duplicate_waypoints {
            track.without_duplicate_waypoints()
        } else {
            track
        };
        let track = if state.reverse {
            track.reversed()
        } else {
            track
        };
        let curvature_per_m = track.curvature_per_waypoint(CURVATURE_WINDOW);
        Ok(Self {
            id,
            name,
            description,
            is_builtin,
            track,
            curvature_per_m,
        })
    }

    /// Counter-clockwise or clockwise, as driven.
    pub fn direction_label(&self) -> &'static str {
        self.track.direction_label()
    }
}

/// A message for the user, shown until dismissed.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub text: String,
    pub is_error: bool,
}

const STORAGE_KEY: &str = "reward-studio-state";

pub struct RewardStudioApp {
    state: State,
    track: LoadedTrack,
    /// The episode the current design, track and driver give (re-run on every change).
    episode: Episode,
    /// The exported Python of the current design.
    export: export_panel::Preview,
    playback: playback::Playback,
    history: history::History<Design>,
    drawing_history: history::History<DrawnTrack>,
    /// What the editor knows of the drawing (rebuilt on every change).
    drawing: editor::DrawingStatus,
    editor_ui: editor::EditorUi,
    /// A's episodes while a design is pinned.
    comparison: Option<compare::Comparison>,
    /// The trained policy at the moment A was pinned (A's own trajectory drives it).
    pinned_policy: Option<crate::policy::Policy>,
    /// The last share link made (fragment, without `#`).
    last_link: Option<String>,
    /// The address bar shows a share link of the current state (web).
    link_in_address_bar: bool,
    /// Open the comparison section in the next frame (after a pin).
    reveal_compare: bool,
    /// Text for the clipboard, handed over in the next frame (egui takes it inside a frame).
    pending_copy: Option<String>,
    /// A log loaded for replay.
    log: Option<LoadedLog>,
    /// A log being read (a piece per frame).
    log_job: Option<log_job::LogJob>,
    /// The fast trainer's run, while the trained-policy driver is chosen.
    training: Option<training::TrainingRun>,
    /// A policy file loaded by the user (file name, policy); kept in memory only.
    loaded_policy: Option<(String, crate::policy::Policy)>,
    inbox: files::FileInbox,
    /// The context of the last frame (the file picker reports back through it).
    ctx: Option<egui::Context>,
    message: Option<Message>,
    /// The waypoint hovered in the track view or the plot this frame (not persisted).
    hovered_waypoint: Option<usize>,
    frames: u64,
    /// The time the last frame took on the CPU (logic and paint submission), as eframe
    /// reports it.
    last_frame_cpu_secs: Option<f32>,
}

impl RewardStudioApp {
    /// Start from saved state when there is one.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        Self::from_storage(cc.storage)
    }

    /// Start from the state saved in `storage` (the browser's local storage, or eframe's file
    /// natively), or from the defaults.
    pub fn from_storage(storage: Option<&dyn eframe::Storage>) -> Self {
        let saved: Option<State> =
            storage.and_then(|storage| eframe::get_value(storage, STORAGE_KEY));
        Self::with_state(saved.unwrap_or_default())
    }

    /// Start from `state`; a saved track that no longer exists falls back to the default, with
    /// a message saying so.
    pub fn with_state(mut state: State) -> Self {
        let (track, message) = match LoadedTrack::from_state(&state) {
            Ok(track) => (track, None),
            Err(why) => {
                state.track_stem = catalog::DEFAULT_TRACK.to_owned();
                state.user_track = None;
                let track = LoadedTrack::from_state(&state)
                    .expect("the default built-in track loads (checked by the tests)");
                let message = Message {
                    text: format!(
                        "Could not restore the saved track: {why}. Showing re:Invent 2018."
                    ),
                    is_error: true,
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
        let episode = simulate(&track.track, &state, None, None);
        let export = export_panel::Preview::of(&state.design);
        let drawing = editor::DrawingStatus::of(&state.drawn, &state.action_space);
        let mut playback = playback::Playback::default();
        playback.clamp(episode.steps.len());
        let mut app = Self {
            state,
            track,
            episode,
            export,
            playback,
            history: history::History::default(),
            drawing_history: history::History::default(),
            drawing,
            editor_ui: editor::EditorUi::default(),
            comparison: None,
            pinned_policy: None,
            last_link: None,
            pending_copy: None,
            reveal_compare: false,
            link_in_address_bar: false,
            log: None,
            log_job: None,
            training: None,
            loaded_policy: None,
            inbox: files::FileInbox::default(),
            ctx: None,
            message,
            hovered_waypoint: None,
            frames: 0,
            last_frame_cpu_secs: None,
        };
        app.update_comparison();
        app
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn track(&self) -> &LoadedTrack {
        &self.track
    }

    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    /// The last share link made (its fragment, without `#`).
    pub fn last_link(&self) -> Option<&str> {
        self.last_link.as_deref()
    }

    /// Design A's episode in the comparison's mode (None while nothing is pinned).
    pub fn comparison_episode(&self) -> Option<&Episode> {
        self.comparison
            .as_ref()
            .map(|c| c.a(self.state.compare_mode))
    }

    /// The playback step and whether it is playing.
    pub fn playback(&self) -> (usize, bool) {
        (self.playback.step, self.playback.playing)
    }

    /// Iterations the trained-policy driver has learned (`None` when it is not chosen).
    pub fn training_iterations(&self) -> Option<usize> {
        self.training.as_ref().map(|t| t.curve.len())
    }

    /// The share of the log being read (`None` when none is).
    pub fn loading_progress(&self) -> Option<f32> {
        self.log_job.as_ref().map(|j| j.progress())
    }

    /// The file name of the policy loaded by the user.
    pub fn loaded_policy_file(&self) -> Option<&str> {
        self.loaded_policy.as_ref().map(|(f, _)| f.as_str())
    }

    /// The file and row count of the log loaded for replay.
    pub fn loaded_log(&self) -> Option<(&str, usize)> {
        self.log.as_ref().map(|l| (l.file.as_str(), l.rows.len()))
    }

    /// The `reward_function.py` of the current design (`None` if the export failed).
    pub fn export_text(&self) -> Option<&str> {
        self.export.result.as_ref().ok().map(String::as_str)
    }

    /// Switch the colour theme (scripting and tests; the top bar has the same switch).
    pub fn set_theme(&self, preference: egui::ThemePreference) {
        if let Some(ctx) = &self.ctx {
            ctx.set_theme(preference);
            ctx.request_repaint();
        }
    }

    /// Ask for a new frame (after a command from outside the UI).
    pub fn request_repaint(&self) {
        if let Some(ctx) = &self.ctx {
            ctx.request_repaint();
        }
    }

    pub fn message(&self) -> Option<&Message> {
        self.message.as_ref()
    }

    /// How many frames have been drawn: proof for the browser tests that the app runs.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// A JSON summary of what is on screen, for end-to-end tests and scripting.
    pub fn status_json(&self) -> String {
        serde_json::json!({
            "frames": self.frames,
            "frame_cpu_ms": self.last_frame_cpu_secs.map(|s| f64::from(s) * 1e3),
            "track": self.track.id,
            "track_name": self.track.name,
            "waypoints": self.track.track.waypoints_m().len(),
            "length_m": self.track.track.length_m(),
            "message": self.message.as_ref().map(|m| m.text.clone()),
            "design": self.state.design.name,
            "driver": self.state.driver.kind,
            "action_space": self.state.action_space,
            "log": self.loaded_log().map(|(file, _)| file),
            "loading": self.loading_progress(),
            "training_iterations": self.training_iterations(),
            "episode": self.episode.metrics(),
            "playback_step": self.playback.step,
            "playing": self.playback.playing,
            "editing": self.state.editing,
            "drawn_points": self.state.drawn.controls.len(),
            "drawing_error": self.drawing.error,
            "drawing_warnings": self.drawing.warnings,
            "pinned": self.state.pinned.as_ref().map(|d| d.name.clone()),
            "link": self.last_link(),
        })
        .to_string()
    }

    /// Carry out one command.
    pub fn apply(&mut self, command: Command) {
        // A link in the address bar describes the state it was made of: once the state moves
        // on, it goes (a reload then restores the saved state, not the old link).
        let keeps_link = matches!(command, Command::CopyLink | Command::OpenLink(_));
        let before = (self.link_in_address_bar && !keeps_link).then(|| self.state.clone());
        self.apply_command(command);
        if let Some(before) = before
            && self.state != before
        {
            files::clear_link_from_address_bar();
            self.link_in_address_bar = false;
        }
    }

    fn apply_command(&mut self, command: Command) {
        match command {
            Command::SelectTrack(stem) => self.change_state(|s| {
                s.track_stem = stem;
                s.user_track = None;
            }),
            Command::LoadFile { file, bytes } => self.load_file(file, bytes),
            Command::PauseTraining(pause) => {
                if let Some(run) = &mut self.training {
                    if pause {
                        run.paused = true;
                    } else {
                        run.extend(run.iterations_per_run());
                    }
                }
            }
            Command::RestartTraining => {
                self.training = None;
                self.resimulate();
            }
            Command::CancelLoad => {
                if let Some(job) = self.log_job.take() {
                    self.notify(format!("Stopped reading {}.", job.file));
                }
            }
            Command::SetReverse(reverse) => self.change_state(|s| s.reverse = reverse),
            Command::SetDropDuplicateWaypoints(drop) => {
                self.change_state(|s| s.drop_duplicate_waypoints = drop)
            }
            Command::SetDesign { design, gesture } => match design.validate() {
                Ok(()) => {
                    self.history.record(&self.state.design, gesture);
                    self.state.design = *design;
                    self.resimulate();
                }
                Err(problem) => self.show_error(format!("the design is not valid: {problem:?}")),
            },
            Command::Undo => {
                if let Some(design) = self.history.undo(&self.state.design) {
                    self.state.design = design;
                    self.resimulate();
                }
            }
            Command::Redo => {
                if let Some(design) = self.history.redo(&self.state.design) {
                    self.state.design = design;
                    self.resimulate();
                }
            }
            Command::SelectPreset(name) => match presets::preset(&name) {
                Some(design) => {
                    self.history.record(&self.state.design, false);
                    self.state.design = design;
                    self.state.preset = name;
                    self.resimulate();
                }
                None => self.show_error(format!("there is no preset {name:?}")),
            },
            Command::SetDriver(driver) => {
                self.state.driver = driver;
                self.resimulate();
            }
            Command::SetActionSpace(space) => match space.validate() {
                Ok(()) => {
                    self.state.action_space = space;
                    self.resimulate();
                }
                Err(problem) => {
                    self.show_error(format!("the action space is not valid: {problem}"))
                }
            },
            Command::SetShowExport(show) => self.state.show_export = show,
            Command::SetTraces(traces) => self.state.traces = traces,
            Command::Download { file, text } => match files::download(&file, &text) {
                Ok(done) => self.notify(done),
                Err(e) => self.show_error(e),
            },
            Command::Play(_)
            | Command::SeekStep(_)
            | Command::StepBy(_)
            | Command::Restart
            | Command::SetPlaybackSpeed(_)
            | Command::ToggleHelp => self.playback.apply(&command, self.episode.steps.len()),
            Command::Notify(text) => self.notify(text),
            Command::FitView => self.state.view.fit(),
            Command::DismissMessage => self.message = None,
            Command::SetEditing(editing) => {
                if editing && !self.state.editing {
                    self.state.editor_frame_m = editor::frame_for(&self.state.drawn);
                    self.state.editor_view.fit();
                }
                self.state.editing = editing;
            }
            Command::SetDrawn { drawn, gesture } => {
                self.drawing_history.record(&self.state.drawn, gesture);
                self.state.drawn = *drawn;
                self.use_drawing();
            }
            Command::FitEditorView => {
                self.state.editor_frame_m = editor::frame_for(&self.state.drawn);
                self.state.editor_view.fit();
            }
            Command::UndoDrawing => {
                if let Some(drawn) = self.drawing_history.undo(&self.state.drawn) {
                    self.state.drawn = drawn;
                    self.use_drawing();
                }
            }
            Command::RedoDrawing => {
                if let Some(drawn) = self.drawing_history.redo(&self.state.drawn) {
                    self.state.drawn = drawn;
                    self.use_drawing();
                }
            }
            Command::SaveDrawing { npy } => self.save_drawing(npy),
            Command::OpenLink(link) => self.open_link(&link),
            Command::CopyLink => self.copy_link(),
            Command::Pin(pin) => {
                self.state.pinned = pin.then(|| self.state.design.clone());
                self.reveal_compare = pin;
                self.pinned_policy = if pin {
                    self.training.as_ref().map(|run| run.policy.clone())
                } else {
                    None
                };
                self.update_comparison();
            }
            Command::SetCompareMode(mode) => {
                self.state.compare_mode = mode;
                self.update_comparison();
            }
            Command::SetTrailByDifference(on) => self.state.trail_by_difference = on,
            Command::SetShowPaper(show) => self.state.show_paper = show,
            Command::OpenFile => {
                if let Some(ctx) = &self.ctx
                    && let Err(why) = self.inbox.open_dialog(ctx)
                {
                    self.show_error(why);
                }
            }
        }
    }

    /// After any change: the episode again, and the export of the design.
    fn resimulate(&mut self) {
        self.rerun_episode();
        self.export = export_panel::Preview::of(&self.state.design);
    }

    /// The live episode again (the design is unchanged when only the policy learned more).
    fn rerun_episode(&mut self) {
        let was_at_end = self.playback.step + 1 >= self.episode.steps.len();
        if self.state.driver.kind == DriverKind::Trained {
            let key = TrainingKey::of(&self.track, &self.state);
            if self.training.as_ref().is_none_or(|run| run.key != key) {
                let sim = simulator(&self.track.track, &self.state);
                let mut reference_state = self.state.clone();
                reference_state.driver.kind = DriverKind::PurePursuit;
                let reference = simulate(&self.track.track, &reference_state, None, None);
                self.training = Some(training::TrainingRun::new(
                    key,
                    &sim,
                    self.state.design.clone(),
                    reference,
                    training::settings(&self.state.driver),
                ));
            }
        } else {
            self.training = None;
        }
        let policy = match self.state.driver.kind {
            DriverKind::LoadedPolicy => self.loaded_policy.as_ref().map(|(_, p)| p),
            _ => self.training.as_ref().map(|run| &run.policy),
        };
        self.episode = simulate(&self.track.track, &self.state, self.log.as_ref(), policy);
        if let Some(run) = &mut self.training {
            training::update_lesson(run, &self.episode);
        }
        if was_at_end {
            self.playback.step = usize::MAX;
        }
        self.playback.clamp(self.episode.steps.len());
        self.update_comparison();
    }

    /// A's episodes again (after B's episode or A changed).
    fn update_comparison(&mut self) {
        self.comparison = self.state.pinned.as_ref().map(|design_a| {
            let own =
                (self.state.compare_mode == compare::CompareMode::OwnTrajectories).then(|| {
                    let mut state_a = self.state.clone();
                    state_a.design = design_a.clone();
                    let policy = match self.state.driver.kind {
                        DriverKind::LoadedPolicy => self.loaded_policy.as_ref().map(|(_, p)| p),
                        _ => self.pinned_policy.as_ref(),
                    };
                    simulate(&self.track.track, &state_a, self.log.as_ref(), policy)
                });
            compare::Comparison {
                same: self.episode.rescored(design_a.clone()),
                own,
            }
        });
    }

    /// The drawing changed: check it, and make it the track in use when it is valid.
    fn use_drawing(&mut self) {
        self.drawing = editor::DrawingStatus::of(&self.state.drawn, &self.state.action_space);
        let Some(track) = &self.drawing.track else {
            return;
        };
        let drawn = self.state.drawn.clone();
        let user = UserTrack {
            file: editor::file_name(&drawn.name),
            json: track_file::to_json(&drawn.name, track),
            drawn: Some(drawn),
        };
        let track = track.clone();
        self.change_state_with(|s| s.user_track = Some(user), Some(track));
    }

    /// Offer the drawing as our JSON track or as a DeepRacer route file.
    fn save_drawing(&mut self, npy: bool) {
        let Some(track) = &self.drawing.track else {
            let why = self.drawing.error.clone().unwrap_or_default();
            self.show_error(format!("The drawing is not a track yet: {why}"));
            return;
        };
        let stem = editor::file_stem(&self.state.drawn.name);
        let result = if npy {
            files::download_bytes(&format!("{stem}.npy"), &track_file::to_npy(track))
        } else {
            let json = track_file::to_json(&self.state.drawn.name, track);
            files::download(&format!("{stem}.json"), &json)
        };
        match result {
            Ok(done) => self.notify(done),
            Err(e) => self.show_error(e),
        }
    }

    /// What a share link of the current state holds.
    pub fn shared_state(&self) -> share::SharedState {
        let track = match &self.state.user_track {
            Some(UserTrack {
                drawn: Some(drawn), ..
            }) => share::SharedTrack::Drawn {
                drawn: drawn.clone(),
            },
            Some(user) => share::SharedTrack::File {
                name: user.file.clone(),
                json: user.json.clone(),
            },
            None => share::SharedTrack::Builtin {
                stem: self.state.track_stem.clone(),
            },
        };
        share::SharedState {
            design: self.state.design.clone(),
            action_space: self.state.action_space.clone(),
            track,
            reverse: self.state.reverse,
            drop_duplicate_waypoints: self.state.drop_duplicate_waypoints,
        }
    }

    /// Make the share link; copy it, and show it in the address bar on the web.
    fn copy_link(&mut self) {
        let fragment = share::encode(&self.shared_state());
        let url = format!("{}#{fragment}", files::page_url());
        files::show_link_in_address_bar(&fragment);
        self.link_in_address_bar = true;
        self.pending_copy = Some(url.clone());
        self.request_repaint();
        self.notify(format!(
            "Copied the link ({} characters): opening it restores this design, action space and track.",
            url.len()
        ));
        self.last_link = Some(fragment);
    }

    /// Restore a share link's state; a link that fails leaves everything as it was and says
    /// which field is wrong.
    pub fn open_link(&mut self, link: &str) {
        let fragment = link.rsplit_once('#').map_or(link, |(_, f)| f);
        let shared = match share::decode(fragment) {
            Ok(shared) => shared,
            Err(e) => return self.show_error(e.to_string()),
        };
        let mut next = self.state.clone();
        next.design = shared.design;
        next.action_space = shared.action_space;
        next.reverse = shared.reverse;
        next.drop_duplicate_waypoints = shared.drop_duplicate_waypoints;
        match shared.track {
            share::SharedTrack::Builtin { stem } => {
                next.track_stem = stem;
                next.user_track = None;
            }
            share::SharedTrack::Drawn { drawn } => {
                let json = match drawn.polylines().and_then(|l| l.into_track()) {
                    Ok(track) => track_file::to_json(&drawn.name, &track),
                    Err(e) => return self.show_error(format!("link: track.drawn: {e}")),
                };
                next.user_track = Some(UserTrack {
                    file: editor::file_name(&drawn.name),
                    json,
                    drawn: Some(drawn.clone()),
                });
                next.drawn = drawn;
            }
            share::SharedTrack::File { name, json } => {
                next.user_track = Some(UserTrack {
                    file: name,
                    json,
                    drawn: None,
                });
            }
        }
        match LoadedTrack::from_state(&next) {
            Ok(track) => {
                self.history.record(&self.state.design, false);
                if next.drawn != self.state.drawn {
                    // The link's drawing replaces the editor's: undo brings the old one back.
                    self.drawing_history.record(&self.state.drawn, false);
                }
                next.preset = "link".to_owned();
                self.drawing = editor::DrawingStatus::of(&next.drawn, &next.action_space);
                self.track = track;
                self.state = next;
                self.state.view.fit();
                self.resimulate();
                // The page was opened on it (or the fragment changed): it is in the address bar.
                self.link_in_address_bar = true;
                self.notify(format!(
                    "Opened the link: {} on {}.",
                    display_design_name(&self.state.design),
                    self.track.name
                ));
            }
            Err(why) => self.show_error(format!("link: track: {why}")),
        }
    }

    /// Change the track-defining state; if the result does not load, keep everything as it
    /// was and say why.
    fn change_state(&mut self, change: impl FnOnce(&mut State)) {
        self.change_state_with(change, None);
    }

    /// As [`Self::change_state`], with the new user track already built.
    fn change_state_with(&mut self, change: impl FnOnce(&mut State), user_track: Option<Track>) {
        let mut next = self.state.clone();
        change(&mut next);
        match LoadedTrack::from_state_with(&next, user_track) {
            Ok(track) => {
                let track_changed = track.id != self.track.id;
                self.track = track;
                self.state = next;
                if track_changed {
                    self.state.view.fit();
                }
                self.message = None;
                // The track changed, not the design: the export stays as it is.
                self.rerun_episode();
            }
            Err(text) => self.show_error(text),
        }
    }

    /// Score a few of the trainer's candidates; show the new policy after each iteration.
    fn advance_training(&mut self, ctx: &egui::Context) {
        let Some(run) = &mut self.training else {
            return;
        };
        if !run.is_running() {
            return;
        }
        ctx.request_repaint();
        let sim = simulator(&self.track.track, &self.state);
        if run.work(&sim, training::WORK_PER_FRAME_SECS) {
            self.rerun_episode();
        }
    }

    /// A dropped or opened file, by what it is; one that fails to load leaves everything as it
    /// was and says why.
    fn load_file(&mut self, file: String, bytes: Vec<u8>) {
        match FileKind::of(&file, &bytes) {
            FileKind::ModelMetadata => {
                let text = String::from_utf8_lossy(&bytes);
                match ModelMetadata::from_json(&file, &text) {
                    Ok(metadata) => {
                        self.state.action_space = metadata.action_space;
                        self.resimulate();
                        self.notify(format!("Loaded the action space of {file}."));
                    }
                    Err(e) => self.show_error(e.to_string()),
                }
            }
            FileKind::Policy => {
                let text = String::from_utf8_lossy(&bytes);
                match crate::policy::Policy::from_json(&file, &text) {
                    Ok(policy) => {
                        self.loaded_policy = Some((file.clone(), policy));
                        self.state.driver.kind = DriverKind::LoadedPolicy;
                        self.resimulate();
                        self.notify(format!("Loaded the policy {file}: it drives now."));
                    }
                    Err(e) => self.show_error(e.to_string()),
                }
            }
            FileKind::Design => {
                match std::str::from_utf8(&bytes)
                    .map_err(|e| format!("{file}: not UTF-8 text: {e}"))
                    .and_then(|text| Design::from_json(&file, text).map_err(|e| e.to_string()))
                {
                    Ok(design) => {
                        self.history.record(&self.state.design, false);
                        self.state.design = design;
                        self.state.preset = file.clone();
                        self.resimulate();
                        self.notify(format!("Loaded the design {file}."));
                    }
                    Err(e) => self.show_error(e),
                }
            }
            FileKind::Log => match log_job::LogJob::start(file, &bytes) {
                Ok(job) => {
                    self.log_job = Some(job);
                    // A small file is read at once.
                    self.advance_log_job();
                }
                Err(e) => self.show_error(e),
            },
            FileKind::Track => match track_file::load(&file, &bytes) {
                Ok(named) => {
                    let json = track_file::to_json(&named.name, &named.track);
                    self.change_state(|s| {
                        s.user_track = Some(UserTrack {
                            file,
                            json,
                            drawn: None,
                        });
                        s.reverse = false;
                    });
                    if self.message.is_none() {
                        self.notify(format!("Loaded {}.", self.track.id));
                    }
                }
                // The track in use stays.
                Err(e) => self.show_error(e.to_string()),
            },
        }
    }

    /// Read the next piece of the log being loaded; use it once it is read.
    fn advance_log_job(&mut self) {
        let Some(job) = self.log_job.as_mut() else {
            return;
        };
        let Some(result) = job.advance(log_job::BYTES_PER_FRAME) else {
            return;
        };
        let file = job.file.clone();
        self.log_job = None;
        match result {
            Ok(log) => self.use_log(file, log),
            Err(e) => self.show_error(e),
        }
    }

    /// A read simtrace CSV or log: replay it (on the built-in track it was recorded on, when
    /// the track in use is another one).
    fn use_log(&mut self, file: String, log: simtrace::Log) {
        let Some(first) = log.rows.first() else {
            return self.show_error(format!("{file}: the log has no step rows"));
        };
        let track_len_m = first.track_len_m;
        let recorded_on = catalog::recorded_on(
            first.track_len_m,
            glam::DVec2::new(first.x_m, first.y_m),
            first.yaw_deg,
            first.closest_waypoint,
        )
        .map(|entry| entry.file_stem);
        let episodes = simtrace::episode_ranges(&log.rows);
        let mut note = String::new();
        if (track_len_m - self.track.track.length_m()).abs() > 1e-6 {
            match recorded_on {
                Some(stem) => {
                    self.change_state(|s| {
                        s.track_stem = stem.to_owned();
                        s.user_track = None;
                        s.reverse = false;
                    });
                    note = format!(" It was recorded on {}: switched to it.", self.track.name);
                }
                None => {
                    note = format!(
                        " Its track_len {track_len_m} m matches no built-in track; replayed on {} ({:.3} m).",
                        self.track.name,
                        self.track.track.length_m()
                    )
                }
            }
        }
        if !log.skipped.is_empty() {
            note.push_str(&format!(
                " {} malformed lines skipped (first: {}).",
                log.skipped.len(),
                log.skipped[0]
            ));
        }
        let summary = format!(
            "Loaded {file}: {} episodes, {} rows.{note}",
            episodes.len(),
            log.rows.len()
        );
        self.log = Some(LoadedLog {
            file,
            rows: log.rows,
            episodes,
        });
        self.state.driver.kind = DriverKind::Replay;
        self.state.driver.replay_episode = 0;
        self.playback.step = 0;
        self.resimulate();
        self.notify(summary);
    }

    fn notify(&mut self, text: String) {
        self.message = Some(Message {
            text,
            is_error: false,
        });
    }

    fn show_error(&mut self, text: String) {
        log::warn!("{text}");
        self.message = Some(Message {
            text,
            is_error: true,
        });
    }

    /// Lay out the whole UI and return what the user asked for.
    pub fn draw(&mut self, ui: &mut egui::Ui) -> Vec<Command> {
        self.ctx = Some(ui.ctx().clone());
        if let Some(text) = self.pending_copy.take() {
            ui.ctx().copy_text(text);
        }
        self.advance_log_job();
        self.advance_training(ui.ctx());
        if self.log_job.is_some() {
            ui.ctx().request_repaint();
        }
        let mut commands = Vec::new();
        let job = self
            .log_job
            .as_ref()
            .map(|j| (j.file.as_str(), j.progress()));
        egui::Panel::top("top_bar").show(ui, |ui| {
            top_bar(ui, self.message.as_ref(), job, &self.state, &mut commands);
        });
        if self.state.show_export {
            egui::Panel::right("export")
                .resizable(true)
                .default_size(460.0)
                .min_size(300.0)
                .show(ui, |ui| {
                    export_panel::show(ui, &self.export, &self.state.action_space, &mut commands);
                });
        }
        egui::Panel::left("designer")
            .resizable(true)
            .default_size(300.0)
            .min_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    if self.state.editing {
                        let is_drawing = self
                            .state
                            .user_track
                            .as_ref()
                            .is_some_and(|u| u.drawn.is_some());
                        editor::panel(
                            ui,
                            (!is_drawing).then_some((self.track.name.as_str(), &self.track.track)),
                            &self.state.drawn,
                            &self.drawing,
                            &mut self.editor_ui,
                            &editor::UndoState {
                                can_undo: self.drawing_history.can_undo(),
                                can_redo: self.drawing_history.can_redo(),
                            },
                            &mut commands,
                        );
                    } else {
                        side_panel::show(ui, &self.state, &self.track, &mut commands);
                    }
                    ui.separator();
                    egui::CollapsingHeader::new("Compare A/B")
                        .default_open(self.state.pinned.is_some())
                        .open(std::mem::take(&mut self.reveal_compare).then_some(true))
                        .show(ui, |ui| {
                            compare::section(
                                ui,
                                self.state.pinned.as_ref(),
                                &self.state.design,
                                self.state.compare_mode,
                                self.state.trail_by_difference,
                                self.comparison
                                    .as_ref()
                                    .map(|c| (c.a(self.state.compare_mode), &self.episode)),
                                &mut commands,
                            );
                        });
                    ui.separator();
                    designer::show(
                        ui,
                        &self.state,
                        &self.episode,
                        &driver_panel::DriverContext {
                            log: self.log.as_ref(),
                            training: self.training.as_ref(),
                            loaded_policy: self.loaded_policy.as_ref().map(|(f, _)| f.as_str()),
                        },
                        &designer::UndoState {
                            can_undo: self.history.can_undo(),
                            can_redo: self.history.can_redo(),
                        },
                        &mut commands,
                    );
                });
            });
        let plot_hover = egui::Panel::bottom("traces")
            .resizable(true)
            .default_size(210.0)
            .min_size(120.0)
            .show(ui, |ui| {
                playback::controls(ui, &self.playback, self.episode.steps.len(), &mut commands);
                plot_panel::show(
                    ui,
                    &self.track,
                    (
                        &self.episode,
                        self.comparison
                            .as_ref()
                            .map(|c| c.a(self.state.compare_mode)),
                    ),
                    self.hovered_waypoint,
                    self.playback.step,
                    &self.state.traces,
                    &mut commands,
                )
            })
            .inner;
        let view_hover = egui::CentralPanel::no_frame()
            .show(ui, |ui| {
                if self.state.editing {
                    editor::view(
                        ui,
                        &self.state.drawn,
                        &self.drawing,
                        &mut self.state.editor_view,
                        self.state.editor_frame_m,
                        &mut self.editor_ui,
                        &mut commands,
                    );
                    return None;
                }
                let overlay = match &self.comparison {
                    Some(c) if self.state.trail_by_difference => {
                        track_view::Overlay::of_difference(&self.episode, &c.same)
                    }
                    _ => track_view::Overlay::of_episode(&self.episode),
                }
                .at_step(self.playback.step);
                let design = &self.state.design;
                // Only an overlay that shows it needs the design's curvature.
                let curvature_per_m =
                    if self.state.view.centre_colour == track_view::CentreColour::Plain {
                        Vec::new()
                    } else {
                        self.track
                            .track
                            .curvature_per_waypoint(design.curvature.window as usize)
                    };
                let pure_pursuit = self.state.driver.kind == DriverKind::PurePursuit
                    || (self.state.driver.kind == DriverKind::Replay && self.log.is_none());
                let extras = track_view::Extras {
                    curvature_per_m: &curvature_per_m,
                    curve_threshold_per_m: design.segments.threshold_per_m,
                    lookahead_m: pure_pursuit.then_some(self.state.driver.lookahead_m),
                    reference_line_m: self
                        .training
                        .as_ref()
                        .map(|run| run.reference_line_m.as_slice()),
                };
                let response = track_view::show(
                    ui,
                    &self.track.track,
                    &mut self.state.view,
                    plot_hover,
                    &overlay,
                    &extras,
                );
                if response.fit_requested {
                    commands.push(Command::FitView);
                }
                response.hovered_waypoint
            })
            .inner;
        self.hovered_waypoint = view_hover.or(plot_hover);
        designer::undo_shortcuts(ui.ctx(), self.state.editing, &mut commands);
        if self.state.show_paper {
            paper_view::window(
                ui.ctx(),
                &self.state.design,
                &self.track,
                &self.episode,
                &mut commands,
            );
        }
        playback::shortcuts(ui.ctx(), &self.playback, &mut commands);
        if !ui.input(|i| i.pointer.any_down()) {
            self.history.end_gesture();
            self.drawing_history.end_gesture();
        }
        playback::help_window(ui.ctx(), &self.playback, &mut commands);
        let dt_secs = f64::from(ui.input(|i| i.stable_dt)).min(0.1);
        self.playback.tick(dt_secs, self.episode.steps.len());
        if self.playback.playing {
            ui.ctx().request_repaint();
        }
        commands
    }
}

/// A design's name for messages ("unnamed design" when it has none).
fn display_design_name(design: &Design) -> String {
    if design.name.trim().is_empty() {
        "unnamed design".to_owned()
    } else {
        format!("{:?}", design.name)
    }
}

/// What a dropped or opened file is, from its content (and, for logs, its name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FileKind {
    /// A JSON object with an `action_space`.
    ModelMetadata,
    /// A JSON object whose "format" is the policy format.
    Policy,
    /// JSON whose "format" is ours, or a versioned object without the track format's
    /// polylines.
    Design,
    /// Named `.csv`/`.log`/`.txt`, or text that is neither JSON nor `.npy`.
    Log,
    /// Anything else: a `.npy` route file or our JSON track (the track loader says what is
    /// wrong with it otherwise).
    Track,
}

impl FileKind {
    fn of(file: &str, bytes: &[u8]) -> Self {
        // The content is parsed once; the loader of the kind then parses it for real.
        if let Ok(value) = serde_json::from_slice::<serde_json::Value>(bytes) {
            let format = value.get("format").and_then(|f| f.as_str());
            if value.get("action_space").is_some() {
                return Self::ModelMetadata;
            }
            if format == Some(crate::policy::POLICY_FORMAT) {
                return Self::Policy;
            }
            let is_design = match format {
                Some(format) => format == crate::reward::design::DESIGN_FORMAT,
                None => value.get("version").is_some() && value.get("centre").is_none(),
            };
            if is_design {
                return Self::Design;
            }
        }
        let lower = file.to_lowercase();
        let log_named = [".csv", ".log", ".txt"].iter().any(|e| lower.ends_with(e));
        let plain_text = !bytes.starts_with(b"\x93NUMPY")
            && !bytes.trim_ascii_start().starts_with(b"{")
            && std::str::from_utf8(bytes).is_ok();
        if log_named || plain_text {
            Self::Log
        } else {
            Self::Track
        }
    }
}

/// The live episode from the start line under the design's reward: the chosen driver, or the
/// loaded log's episode replayed and re-scored (as an episode of its own).
fn simulate(
    track: &Track,
    state: &State,
    log: Option<&LoadedLog>,
    policy: Option<&crate::policy::Policy>,
) -> Episode {
    let settings = &state.driver;
    let replay = log
        .filter(|_| settings.kind == DriverKind::Replay)
        .and_then(|log| {
            let last = log.episodes.len().checked_sub(1)?;
            let range = log.episodes[settings.replay_episode.min(last)].clone();
            Some(&log.rows[range])
        });
    let policy = policy.filter(|_| {
        matches!(
            settings.kind,
            DriverKind::Trained | DriverKind::LoadedPolicy
        )
    });
    let source = match (replay, policy) {
        (Some(rows), _) => EpisodeSource::Replay(rows),
        (None, Some(policy)) => EpisodeSource::Policy(policy),
        (None, None) => EpisodeSource::Drive(settings.spec()),
    };
    source.run(
        &simulator(track, state),
        &mut RewardEngine::new(state.design.clone()),
    )
}

/// The simulator of the live episode: the track in use, its direction, the action space.
fn simulator<'t>(track: &'t Track, state: &State) -> Simulator<'t> {
    let mut sim = Simulator::new(track);
    sim.is_reversed = state.reverse;
    sim.action_space = state.action_space.clone();
    sim
}

/// What a training run is trained for: a change of any of these starts a new run.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainingKey {
    track_id: String,
    /// The track's geometry, not only its name: a drawing keeps its name while it is edited.
    geometry: u64,
    reverse: bool,
    drop_duplicate_waypoints: bool,
    design: Design,
    action_space: ActionSpace,
    algorithm: Algorithm,
    /// PPO's; none for CEM (they do not enter it).
    hyperparameters: Option<Hyperparameters>,
}

impl TrainingKey {
    fn of(track: &LoadedTrack, state: &State) -> Self {
        Self {
            track_id: track.id.clone(),
            geometry: track.track.geometry_digest(),
            reverse: state.reverse,
            drop_duplicate_waypoints: state.drop_duplicate_waypoints,
            design: state.design.clone(),
            action_space: state.action_space.clone(),
            algorithm: state.driver.algorithm,
            hyperparameters: (state.driver.algorithm == Algorithm::Ppo)
                .then(|| state.driver.hyperparameters.clone()),
        }
    }
}

fn top_bar(
    ui: &mut egui::Ui,
    message: Option<&Message>,
    job: Option<(&str, f32)>,
    state: &State,
    commands: &mut Vec<Command>,
) {
    let show_export = state.show_export;
    ui.horizontal(|ui| {
        ui.heading("Reward Studio");
        ui.label(
            egui::RichText::new(concat!("v", env!("CARGO_PKG_VERSION")))
                .small()
                .weak(),
        );
        ui.separator();
        theme_picker(ui);
        if ui
            .button("Fit view")
            .on_hover_text("Show the whole track (or double-click the track)")
            .clicked()
        {
            commands.push(Command::FitView);
        }
        if ui
            .selectable_label(show_export, "Export")
            .on_hover_text("Show the reward_function.py of this design, to copy or download")
            .clicked()
        {
            commands.push(Command::SetShowExport(!show_export));
        }
        if ui
            .selectable_label(state.editing, "Draw track")
            .on_hover_text(
                "The track editor: click control points of a closed smooth curve; the drawing is the track in use as soon as it is valid",
            )
            .clicked()
        {
            commands.push(Command::SetEditing(!state.editing));
        }
        if ui
            .selectable_label(state.show_paper, "Paper")
            .on_hover_text("The paper's five figures, drawn from this design and the live lap")
            .clicked()
        {
            commands.push(Command::SetShowPaper(!state.show_paper));
        }
        link_menu(ui, commands);
        if let Some((file, progress)) = job {
            ui.separator();
            ui.add(
                egui::ProgressBar::new(progress)
                    .desired_width(160.0)
                    .text(format!("Reading {file}: {:.0} %", progress * 100.0)),
            );
            if ui
                .button("Cancel")
                .on_hover_text("Stop reading the log; nothing changes")
                .clicked()
            {
                commands.push(Command::CancelLoad);
            }
        }
        if let Some(message) = message {
            ui.separator();
            let colour = if message.is_error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().text_color()
            };
            ui.colored_label(colour, &message.text);
            if ui.small_button("Dismiss").clicked() {
                commands.push(Command::DismissMessage);
            }
        }
    });
}

/// Copy a share link of the current state, or open one (pasted).
fn link_menu(ui: &mut egui::Ui, commands: &mut Vec<Command>) {
    ui.menu_button("Link", |ui| {
        if ui
            .button("Copy link")
            .on_hover_text(
                "A link to this design, action space and track (a drawn track travels with it); opening it restores exactly this state",
            )
            .clicked()
        {
            commands.push(Command::CopyLink);
            ui.close();
        }
        ui.separator();
        let id = ui.scope_id().with("pasted_link");
        let mut text: String = ui.data_mut(|d| d.get_temp(id).unwrap_or_default());
        ui.add(
            egui::TextEdit::singleline(&mut text)
                .hint_text("Paste a link (…#rs1.…)")
                .desired_width(240.0),
        );
        if ui
            .add_enabled(!text.trim().is_empty(), egui::Button::new("Open link"))
            .clicked()
        {
            commands.push(Command::OpenLink(std::mem::take(&mut text)));
            ui.close();
        }
        ui.data_mut(|d| d.insert_temp(id, text));
    });
}

/// System / Dark / Light, in words (egui's own switch uses emoji that the bundled fonts lack).
fn theme_picker(ui: &mut egui::Ui) {
    let mut preference = ui.options(|o| o.theme_preference);
    let before = preference;
    for (value, label) in [
        (egui::ThemePreference::System, "System"),
        (egui::ThemePreference::Dark, "Dark"),
        (egui::ThemePreference::Light, "Light"),
    ] {
        ui.selectable_value(&mut preference, value, label)
            .on_hover_text("Colour theme");
    }
    if preference != before {
        ui.set_theme(preference);
    }
}

impl eframe::App for RewardStudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.frames += 1;
        self.last_frame_cpu_secs = frame.info().cpu_usage;
        let mut commands = Vec::new();
        for (file, read) in self.inbox.collect(ui.ctx()) {
            match read {
                Ok(bytes) => commands.push(Command::LoadFile { file, bytes }),
                Err(why) => self.show_error(format!("{file}: could not read the file: {why}")),
            }
        }
        commands.extend(self.draw(ui));
        files::show_drop_hint(ui.ctx());
        for command in commands {
            self.apply(command);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, &self.state);
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parser never hands on a log without rows today; the app does not rely on that.
    #[test]
    fn a_log_without_rows_is_an_error_naming_the_file_and_nothing_changes() {
        let mut app = RewardStudioApp::with_state(State::default());
        let before = app.state.clone();
        let empty = simtrace::Log {
            format: simtrace::LogFormat::SimTraceLog,
            rows: Vec::new(),
            summaries: Vec::new(),
            skipped: Vec::new(),
        };
        app.use_log("empty.log".to_owned(), empty);
        let message = app.message.clone().expect("a message");
        assert!(message.is_error, "{message:?}");
        assert_eq!(message.text, "empty.log: the log has no step rows");
        assert!(app.log.is_none());
        assert_eq!(app.state, before);
    }
}
