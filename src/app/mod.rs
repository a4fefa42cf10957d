//! The Reward Studio user interface (egui). Depends on the pure core; nothing in the core
//! depends on this module.
//!
//! Shape (after egui_demo_app): one persisted [`State`]; panels draw from it and return
//! [`Command`]s, which [`RewardStudioApp::apply`] carries out after the frame.

mod designer;
mod export_panel;
mod files;
mod playback;
pub mod plot_panel;
mod side_panel;
pub mod track_view;

use serde::{Deserialize, Serialize};

use crate::catalog;
use crate::driver::{PurePursuit, SpeedPlan};
use crate::reward::{Design, RewardEngine, presets};
use crate::simulator::{Episode, Simulator};
use crate::track::Track;
use crate::track_file;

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
    /// The export panel is open.
    pub show_export: bool,
    /// What the second plot shows.
    pub trace: plot_panel::TraceKind,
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
            show_export: false,
            trace: plot_panel::TraceKind::default(),
        }
    }
}

pub const DEFAULT_PRESET: &str = "paper";

/// The pure-pursuit driver of the live simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DriverSettings {
    pub lookahead_m: f64,
    /// The curvature speed plan's lateral acceleration.
    pub max_lateral_accel_mps2: f64,
}

impl Default for DriverSettings {
    fn default() -> Self {
        Self {
            lookahead_m: 0.5,
            max_lateral_accel_mps2: 2.0,
        }
    }
}

/// A user's track, kept in the saved state in our JSON track format.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UserTrack {
    /// The file it came from.
    pub file: String,
    pub json: String,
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
    /// A changed design (already within its ranges).
    SetDesign(Box<Design>),
    /// Replace the design with a preset.
    SelectPreset(String),
    SetDriver(DriverSettings),
    SetShowExport(bool),
    SetTrace(plot_panel::TraceKind),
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

/// The window of the windowed Menger curvature shown in the app (waypoints each side).
pub const CURVATURE_WINDOW: usize = 2;

impl LoadedTrack {
    /// The track `state` describes, with its direction and waypoint switches applied.
    fn from_state(state: &State) -> Result<Self, String> {
        let (id, name, description, is_builtin, track) = match &state.user_track {
            Some(user) => {
                let named = track_file::load(&user.file, user.json.as_bytes())
                    .map_err(|e| e.to_string())?;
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
        if self.track.is_ccw() {
            "counter-clockwise"
        } else {
            "clockwise"
        }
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
    inbox: files::FileInbox,
    message: Option<Message>,
    /// The waypoint hovered in the track view or the plot this frame (not persisted).
    hovered_waypoint: Option<usize>,
    frames: u64,
}

impl RewardStudioApp {
    /// Start from saved state when there is one.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let saved: Option<State> = cc
            .storage
            .and_then(|storage| eframe::get_value(storage, STORAGE_KEY));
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
        let episode = simulate(&track.track, &state);
        let export = export_panel::Preview::of(&state.design);
        let mut playback = playback::Playback::default();
        playback.clamp(episode.steps.len());
        Self {
            state,
            track,
            episode,
            export,
            playback,
            inbox: files::FileInbox::default(),
            message,
            hovered_waypoint: None,
            frames: 0,
        }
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

    /// The playback step and whether it is playing.
    pub fn playback(&self) -> (usize, bool) {
        (self.playback.step, self.playback.playing)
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
            "track": self.track.id,
            "track_name": self.track.name,
            "waypoints": self.track.track.waypoints_m().len(),
            "length_m": self.track.track.length_m(),
            "message": self.message.as_ref().map(|m| m.text.clone()),
            "design": self.state.design.name,
            "episode": self.episode.metrics(),
            "playback_step": self.playback.step,
            "playing": self.playback.playing,
        })
        .to_string()
    }

    /// Carry out one command.
    pub fn apply(&mut self, command: Command) {
        match command {
            Command::SelectTrack(stem) => self.change_state(|s| {
                s.track_stem = stem;
                s.user_track = None;
            }),
            Command::LoadFile { file, bytes } if is_design_file(&bytes) => {
                match std::str::from_utf8(&bytes)
                    .map_err(|e| format!("{file}: not UTF-8 text: {e}"))
                    .and_then(|text| Design::from_json(&file, text).map_err(|e| e.to_string()))
                {
                    Ok(design) => {
                        self.state.design = design;
                        self.state.preset = file.clone();
                        self.resimulate();
                        self.message = Some(Message {
                            text: format!("Loaded the design {file}."),
                            is_error: false,
                        });
                    }
                    Err(e) => self.show_error(e),
                }
            }
            Command::LoadFile { file, bytes } => match track_file::load(&file, &bytes) {
                Ok(named) => {
                    let json = track_file::to_json(&named.name, &named.track);
                    self.change_state(|s| {
                        s.user_track = Some(UserTrack { file, json });
                        s.reverse = false;
                    });
                    if self.message.is_none() {
                        self.message = Some(Message {
                            text: format!("Loaded {}.", self.track.id),
                            is_error: false,
                        });
                    }
                }
                // The track in use stays.
                Err(e) => self.show_error(e.to_string()),
            },
            Command::SetReverse(reverse) => self.change_state(|s| s.reverse = reverse),
            Command::SetDropDuplicateWaypoints(drop) => {
                self.change_state(|s| s.drop_duplicate_waypoints = drop)
            }
            Command::SetDesign(design) => match design.validate() {
                Ok(()) => {
                    self.state.design = *design;
                    self.resimulate();
                }
                Err(problem) => self.show_error(format!("the design is not valid: {problem:?}")),
            },
            Command::SelectPreset(name) => match presets::preset(&name) {
                Some(design) => {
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
            Command::SetShowExport(show) => self.state.show_export = show,
            Command::SetTrace(trace) => self.state.trace = trace,
            Command::Download { file, text } => match files::download(&file, &text) {
                Ok(done) => {
                    self.message = Some(Message {
                        text: done,
                        is_error: false,
                    })
                }
                Err(e) => self.show_error(e),
            },
            Command::Play(_)
            | Command::SeekStep(_)
            | Command::StepBy(_)
            | Command::Restart
            | Command::SetPlaybackSpeed(_)
            | Command::ToggleHelp => self.playback.apply(&command, self.episode.steps.len()),
            Command::Notify(text) => {
                self.message = Some(Message {
                    text,
                    is_error: false,
                })
            }
            Command::FitView => self.state.view.fit(),
            Command::DismissMessage => self.message = None,
        }
    }

    fn resimulate(&mut self) {
        let was_at_end = self.playback.step + 1 >= self.episode.steps.len();
        self.episode = simulate(&self.track.track, &self.state);
        if was_at_end {
            self.playback.step = usize::MAX;
        }
        self.playback.clamp(self.episode.steps.len());
        self.export = export_panel::Preview::of(&self.state.design);
    }

    /// Change the track-defining state; if the result does not load, keep everything as it
    /// was and say why.
    fn change_state(&mut self, change: impl FnOnce(&mut State)) {
        let mut next = self.state.clone();
        change(&mut next);
        match LoadedTrack::from_state(&next) {
            Ok(track) => {
                let track_changed = track.id != self.track.id;
                self.track = track;
                self.state = next;
                if track_changed {
                    self.state.view.fit();
                }
                self.message = None;
                self.resimulate();
            }
            Err(text) => self.show_error(text),
        }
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
        let mut commands = Vec::new();
        egui::Panel::top("top_bar").show(ui, |ui| {
            top_bar(
                ui,
                self.message.as_ref(),
                self.state.show_export,
                &mut commands,
            );
        });
        if self.state.show_export {
            egui::Panel::right("export")
                .resizable(true)
                .default_size(460.0)
                .min_size(300.0)
                .show(ui, |ui| {
                    export_panel::show(ui, &self.export, &mut commands);
                });
        }
        egui::Panel::left("designer")
            .resizable(true)
            .default_size(300.0)
            .min_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    side_panel::show(ui, &self.state, &self.track, &mut commands);
                    ui.separator();
                    designer::show(ui, &self.state, &self.episode, &mut commands);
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
                    &self.episode,
                    self.hovered_waypoint,
                    self.playback.step,
                    self.state.trace,
                    &mut commands,
                )
            })
            .inner;
        let view_hover = egui::CentralPanel::no_frame()
            .show(ui, |ui| {
                let overlay =
                    track_view::Overlay::of_episode(&self.episode).at_step(self.playback.step);
                let response = track_view::show(
                    ui,
                    &self.track.track,
                    &mut self.state.view,
                    plot_hover,
                    &overlay,
                );
                if response.fit_requested {
                    commands.push(Command::FitView);
                }
                response.hovered_waypoint
            })
            .inner;
        self.hovered_waypoint = view_hover.or(plot_hover);
        playback::shortcuts(ui.ctx(), &self.playback, &mut commands);
        playback::help_window(ui.ctx(), &self.playback, &mut commands);
        let dt_secs = f64::from(ui.input(|i| i.stable_dt)).min(0.1);
        self.playback.tick(dt_secs, self.episode.steps.len());
        if self.playback.playing {
            ui.ctx().request_repaint();
        }
        commands
    }
}

/// Whether dropped bytes are a design document (JSON whose "format" is ours, or a versioned
/// object without the track format's polylines).
fn is_design_file(bytes: &[u8]) -> bool {
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(bytes) else {
        return false;
    };
    match value.get("format").and_then(|f| f.as_str()) {
        Some(format) => format == crate::reward::design::DESIGN_FORMAT,
        None => value.get("version").is_some() && value.get("centre").is_none(),
    }
}

/// The live episode: pure pursuit from the start line, the design's reward.
fn simulate(track: &Track, state: &State) -> Episode {
    let mut sim = Simulator::new(track);
    sim.is_reversed = state.reverse;
    let mut driver = PurePursuit::new(
        state.driver.lookahead_m,
        SpeedPlan::Curvature {
            max_speed_mps: sim.action_space.max_speed_mps(),
            max_lateral_accel_mps2: state.driver.max_lateral_accel_mps2,
            preview_m: 1.0,
        },
    );
    let mut engine = RewardEngine::new(state.design.clone());
    sim.run_episode(&mut driver, &mut engine, 0.0)
}

fn top_bar(
    ui: &mut egui::Ui,
    message: Option<&Message>,
    show_export: bool,
    commands: &mut Vec<Command>,
) {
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
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frames += 1;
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
