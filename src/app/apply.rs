//! Carrying out [`Command`]s after the frame: each handler changes the state and says what it
//! changed; [`Live::update`](crate::app::live::Live::update) recomputes what follows.

use crate::app::canvas::editor;
use crate::app::command::Command;
use crate::app::io::file_kind::FileKind;
use crate::app::io::files;
use crate::app::io::log_job::{self, LoadedLog};
use crate::app::io::track_downloads::Waiting;
use crate::app::live::{self, Changes, Inputs, LoadedTrack};
use crate::app::message::Message;
use crate::app::state::{DesignOrigin, DriverKind, State};
use crate::app::studio::RewardStudioApp;
use crate::deepracer::action_space::ModelMetadata;
use crate::deepracer::run::{Run, track_match};
use crate::export::share;
use crate::reward::{Design, PythonSource, presets};
use crate::sim::Status;
use crate::track::Track;
use crate::track::catalog;
use crate::track::file as track_file;
use crate::track::source::TrackSource;

impl RewardStudioApp {
    /// Carry out one command — once the built-in tracks it needs are here (the web build
    /// fetches them when first used) and the commands given before it were carried out.
    pub fn apply(&mut self, command: Command) {
        let needs = self.tracks_needed(&command);
        if self.downloads.is_waiting() || needs.iter().any(|e| !e.is_available()) {
            return self.wait_for_tracks(Waiting::Command(command), needs);
        }
        self.apply_now(command);
    }

    /// Queue `work` until `needs` have come; the next frame (asked for now) starts the fetches.
    fn wait_for_tracks(&mut self, work: Waiting, needs: Vec<&'static catalog::Entry>) {
        self.downloads.wait(work, needs);
        self.request_repaint();
    }

    /// The built-in tracks `command` loads: the one chosen, a link's, the object-key checker's
    /// standard layout.
    fn tracks_needed(&self, command: &Command) -> Vec<&'static catalog::Entry> {
        if matches!(command, Command::CheckPython) {
            return crate::export::object_layout::LAYOUT_TRACKS
                .iter()
                .filter_map(|stem| catalog::find(stem))
                .collect();
        }
        let stem = match command {
            Command::SelectTrack(stem) => Some(stem.clone()),
            Command::OpenLink(link) => share::decode(link)
                .ok()
                .and_then(|shared| shared.track.builtin_stem().map(str::to_owned)),
            _ => None,
        };
        stem.and_then(|stem| catalog::find(&stem))
            .into_iter()
            .collect()
    }

    /// Play the audit's behaviour `k` as the live episode (until what the episode depends on
    /// changes).
    fn play_behaviour(&mut self, k: usize) {
        let name = self.live.audit.names().get(k).cloned().unwrap_or_default();
        match self.live.audit.episode(k) {
            Some(episode) => {
                self.live.episode = episode;
                self.ui.playback.step = 0;
                self.ui.playback.playing = true;
                self.notify(format!(
                    "Playing the audit's {name:?}; change any setting to go back to the driver's lap."
                ));
            }
            None => self.notify("The audit is still being paid.".to_owned()),
        }
    }

    pub(super) fn apply_now(&mut self, command: Command) {
        // A link in the address bar describes the state it was made of: once the state moves
        // on, it goes (a reload then restores the saved state, not the old link).
        let keeps_link = matches!(
            command,
            Command::CopyLink | Command::CopyBundleLink | Command::OpenLink(_)
        );
        let before = (self.ui.link_in_address_bar && !keeps_link).then(|| self.state.clone());
        self.apply_command(command);
        if let Some(before) = before
            && self.state != before
        {
            files::clear_link_from_address_bar();
            self.ui.link_in_address_bar = false;
        }
    }

    fn apply_command(&mut self, command: Command) {
        match command {
            Command::SelectTrack(stem) => {
                self.change_state(|s| s.track = TrackSource::Builtin { stem })
            }
            Command::LoadFile { file, bytes } => self.load_file(file, bytes),
            Command::LoadFiles(files) => self.load_files(files),
            Command::SetShowRun(show) => self.state.show_run = show,
            Command::SetUnpackLimit(mib) => {
                let range = crate::app::state::UNPACK_LIMIT_RANGE_MIB;
                self.state.unpack_limit_mib = mib.clamp(*range.start(), *range.end());
            }
            Command::ComparePreview => self.compare_preview(),
            Command::CancelPreview => self.live.preview.cancel(),
            Command::CancelRunAnalysis => {
                if self.live.run_analysis.cancel() {
                    self.notify("Stopped analysing the run.".to_owned());
                }
            }
            Command::SetHeatmap(layer) => self.state.view.heatmap = layer,
            Command::OpenFolder => {
                if let Some(ctx) = &self.ui.ctx
                    && let Err(why) = self.ui.inbox.open_folder_dialog(ctx)
                {
                    self.show_error(why);
                }
            }
            Command::PauseTraining(pause) => {
                if let Some(run) = &mut self.live.training {
                    if pause {
                        run.paused = true;
                    } else {
                        run.extend(run.iterations_per_run());
                    }
                }
            }
            Command::RestartTraining => {
                self.live.training = None;
                self.refresh(Changes::POLICY);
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
            Command::SetDesign { design, gesture } => self.set_design(*design, gesture),
            Command::Undo => self.step_design(false),
            Command::Redo => self.step_design(true),
            Command::SelectPreset(name) => self.select_preset(name),
            Command::SetPython(source) => self.set_python(source),
            Command::OfferPython(source) => self.offer_python(source),
            Command::AnswerCodeOffer(yes) => self.answer_code_offer(yes),
            Command::UndoCodeOffer => self.undo_code_offer(),
            Command::CheckPython => self.check_python(),
            Command::FixPython => {
                let id = self.ui.tools.fix(&self.ui.code.source());
                self.ui.code.pending_fix = Some(id);
            }
            Command::AcceptFix(accept) => {
                if let Some(fixed) = self.ui.code.proposed_fix.take().filter(|_| accept) {
                    self.ui.code.text = fixed;
                    self.set_python(self.ui.code.source());
                    self.apply(Command::CheckPython);
                }
            }
            Command::SetDiscountFactor(gamma) => {
                self.state.driver.hyperparameters.discount_factor = gamma.clamp(0.9, 1.0);
                self.refresh(Changes::DRIVER);
            }
            Command::UsePython(on) => self.use_python(on),
            Command::SetDriver(driver) => {
                self.state.driver = driver;
                self.refresh(Changes::DRIVER);
            }
            Command::SetRace(race) => match race.validate() {
                Ok(()) => {
                    self.state.race = *race;
                    self.refresh(Changes::DRIVER);
                }
                Err((field, why)) => self.show_error(format!("race: {field}: {why}")),
            },
            Command::BoxAt { point_m, remove } => self.box_at(point_m, remove),
            Command::MoveBox { from_m, to_m } => self.move_box(from_m, to_m),
            Command::SetPlacingBoxes(on) => self.state.view.placing_boxes = on,
            Command::SetActionSpace(space) => match space.validate() {
                Ok(()) => {
                    self.state.action_space = space;
                    self.refresh(Changes::ACTION_SPACE);
                }
                Err(problem) => {
                    self.show_error(format!("the action space is not valid: {problem}"))
                }
            },
            Command::SetActionFit(settings) => self.state.action_fit = settings,
            Command::FitActionSpace(settings) => self.fit_action_space(settings),
            Command::SetShowExport(show) => self.state.show_export = show,
            Command::SetTraces(traces) => self.state.traces = traces,
            Command::Download { file, text } => match files::download(&file, &text) {
                Ok(done) => self.notify(done),
                Err(e) => self.show_error(e),
            },
            Command::DownloadBytes { file, bytes } => match files::download_bytes(&file, &bytes) {
                Ok(done) => self.notify(done),
                Err(e) => self.show_error(e),
            },
            Command::Play(_)
            | Command::SeekStep(_)
            | Command::StepBy(_)
            | Command::Restart
            | Command::SetPlaybackSpeed(_)
            | Command::ToggleHelp => self
                .ui
                .playback
                .apply(&command, self.live.episode.steps.len()),
            Command::Notify(text) => self.notify(text),
            Command::FitView => self.state.view.fit(),
            // The line itself is computed by the next frame that draws it.
            Command::ShowRacingLine(on) => self.state.view.show_racing_line = on,
            Command::DismissMessage => self.ui.message = None,
            Command::SetEditing(editing) => self.set_editing(editing),
            Command::SetDrawn { drawn, gesture } => {
                self.ui.drawing_changed = Some(web_time::Instant::now());
                self.drawing_history.record(&self.state.drawn, gesture);
                self.state.drawn = *drawn;
                self.use_drawing();
            }
            Command::FitEditorView => self.fit_editor_view(),
            Command::UndoDrawing => self.step_drawing(false),
            Command::RedoDrawing => self.step_drawing(true),
            Command::SaveDrawing { npy } => self.save_drawing(npy),
            Command::OpenLink(link) => self.open_link(&link),
            Command::CopyLink => self.copy_link(false),
            Command::CopyBundleLink => self.copy_link(true),
            Command::Pin(pin) => self.pin(pin),
            Command::SetCompareMode(mode) => {
                self.state.compare_mode = mode;
                self.refresh(Changes::COMPARISON);
            }
            Command::SetTrailByDifference(on) => self.state.trail_by_difference = on,
            Command::SetShowPaper(show) => self.state.show_paper = show,
            Command::SetShowAudit(show) => self.state.show_audit = show,
            Command::SetShowBundle(show) => self.state.show_bundle = show,
            Command::SetBundle(settings) => self.state.bundle = settings,
            Command::SetLandscape(view) => self.state.view.landscape = view,
            Command::PlayBehaviour(k) => self.play_behaviour(k),
            Command::OpenFile => {
                if let Some(ctx) = &self.ui.ctx
                    && let Err(why) = self.ui.inbox.open_dialog(ctx)
                {
                    self.show_error(why);
                }
            }
        }
    }

    /// A new design from the designer: recorded for undo unless it continues a gesture.
    fn set_design(&mut self, design: Design, gesture: bool) {
        match design.validate() {
            Ok(()) => {
                self.history.record(&self.state.design, gesture);
                self.state.design = design;
                self.refresh(Changes::DESIGN);
            }
            Err(problem) => self.show_error(format!("the design is not valid: {problem:?}")),
        }
    }

    /// Undo (`forward` false) or redo a design change.
    fn step_design(&mut self, forward: bool) {
        if let Some(design) = self.history.step(forward, &self.state.design) {
            self.state.design = design;
            self.refresh(Changes::DESIGN);
        }
    }

    fn select_preset(&mut self, name: String) {
        match presets::preset(&name) {
            Some(design) => {
                self.history.record(&self.state.design, false);
                self.state.design = design;
                self.state.design_origin = DesignOrigin::Preset { name };
                self.refresh(Changes::DESIGN);
            }
            None => self.show_error(format!("there is no preset {name:?}")),
        }
    }

    /// Ask the validator's checks of the editor's text (answered in a later frame).
    fn check_python(&mut self) {
        let source = self.ui.code.source();
        self.ui.code.pending_check = Some(crate::app::panels::code_panel::PendingCheck {
            lint: self.ui.tools.lint(&source),
            validate: self.ui.tools.validate(&source, &self.live.track.track),
            objects: self.ui.tools.object_keys(&source),
            code: source.code,
            flake8: None,
            runtime: None,
            object_keys: None,
        });
    }

    /// Pay the car with the Python file (the centre-line sample when there is none yet), or
    /// with the design.
    fn use_python(&mut self, on: bool) {
        if on && self.state.python.is_none() {
            let starter = PythonSource::new(
                "reward_function.py",
                crate::app::panels::code_panel::STARTER,
            );
            self.state.python = Some(starter);
        }
        self.state.use_python = on;
        self.refresh(Changes::DESIGN);
    }

    /// Fit the action space to the racing line's commands, and use the fit.
    fn fit_action_space(&mut self, settings: crate::app::state::ActionFitSettings) {
        self.state.action_fit = settings;
        let fitted = self
            .live
            .racing_line
            .fit_actions(&self.live.track.track, &self.state);
        match fitted {
            Ok(fitted) => {
                let laps = fitted.fitted_lap.status == Status::LapComplete;
                let space = fitted.space.clone();
                self.live.fitted_actions = Some(fitted);
                self.apply(Command::SetActionSpace(space));
                if !laps {
                    self.show_error(
                        "Within the fitted action space the racing-line driver does \
                             not lap: fit more actions."
                            .to_owned(),
                    );
                }
            }
            Err(e) => self.show_error(format!("{}: {e}", self.live.track.id)),
        }
    }

    /// Pin the reward in use as A (with the trained policy of the moment), or unpin it.
    fn pin(&mut self, pin: bool) {
        self.state.pinned = pin.then(|| self.state.design.clone());
        self.state.pinned_python = self.state.active_python().filter(|_| pin).cloned();
        self.ui.reveal_compare = pin;
        self.pinned_policy = if pin {
            self.live.training.as_ref().map(|run| run.policy.clone())
        } else {
            None
        };
        self.refresh(Changes::COMPARISON);
    }

    fn set_editing(&mut self, editing: bool) {
        if editing && !self.state.editing {
            self.fit_editor_view();
        }
        self.state.editing = editing;
    }

    fn fit_editor_view(&mut self) {
        self.state.editor_frame_m = editor::frame_for(&self.state.drawn);
        self.state.editor_view.fit();
    }

    /// Undo (`forward` false) or redo a change of the drawing.
    fn step_drawing(&mut self, forward: bool) {
        if let Some(drawn) = self.drawing_history.step(forward, &self.state.drawn) {
            self.state.drawn = drawn;
            self.use_drawing();
        }
    }

    /// Recompute what follows from `changes` (`live/mod.rs` knows what that is); the playback
    /// stays at the end of the episode when it was there.
    pub(super) fn refresh(&mut self, changes: Changes) {
        self.update_live(|live, inputs| live.update(changes, inputs));
    }

    /// Run `update` on the derived data; when it says the live episode changed, keep the
    /// playback at the end if it was there, else where it was (within the new episode).
    pub(super) fn update_live(&mut self, update: impl FnOnce(&mut live::Live, Inputs<'_>) -> bool) {
        let was_at_end = self.ui.playback.step + 1 >= self.live.episode.steps.len();
        let inputs = Inputs {
            state: &self.state,
            log: self.log.as_ref(),
            loaded_policy: self.loaded_policy.as_ref().map(|(_, p)| p),
            pinned_policy: self.pinned_policy.as_ref(),
        };
        if update(&mut self.live, inputs) {
            if was_at_end {
                self.ui.playback.step = usize::MAX;
            }
            self.ui.playback.clamp(self.live.episode.steps.len());
        }
    }

    /// The drawing changed: check it, and make it the track in use when it is valid.
    fn use_drawing(&mut self) {
        self.refresh(Changes::DRAWING);
        let Some(track) = &self.live.drawing.track else {
            return;
        };
        let drawn = self.state.drawn.clone();
        let track = track.clone();
        self.change_state_with(|s| s.track = TrackSource::Drawn { drawn }, Some(track));
    }

    /// Offer the drawing as our JSON track or as a DeepRacer route file.
    fn save_drawing(&mut self, npy: bool) {
        let Some(track) = &self.live.drawing.track else {
            let why = self.live.drawing.error.clone().unwrap_or_default();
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

    /// Train the preview as the loaded run was trained (its analysis made first), paid by the
    /// reward in use on the track in use.
    fn compare_preview(&mut self) {
        let line = self
            .live
            .racing_line
            .line_of_reward(&self.live.track.track, &self.state);
        let (Some(log), Some(analysis)) = (&self.log, self.live.run_analysis.analysis()) else {
            return self.notify("The run is still being analysed.".to_owned());
        };
        self.live.preview.start(
            log,
            analysis,
            &self.live.track.track,
            self.state.reward(),
            line,
        );
        if let Some(why) = self.live.preview.failure() {
            let why = why.to_owned();
            self.show_error(format!("The preview cannot train: {why}"));
        }
        self.request_repaint();
    }

    /// What a share link of the current state holds.
    pub fn shared_state(&self) -> share::SharedState {
        share::SharedState {
            design: self.state.design.clone(),
            action_space: self.state.action_space.clone(),
            track: self.state.track.clone(),
            reverse: self.state.reverse,
            drop_duplicate_waypoints: self.state.drop_duplicate_waypoints,
            python: self.state.active_python().cloned(),
            race: self.state.race.clone(),
            training: None,
        }
    }

    /// A click on the road while boxes are placed: add a box there (the layout becomes the
    /// fixed one it was showing, if it was not), or remove the box nearest a right-click.
    fn box_at(&mut self, point_m: glam::DVec2, remove: bool) {
        let Some(mut positions) = self.box_positions() else {
            return;
        };
        if remove {
            let Some(i) = self.box_near(&positions, point_m) else {
                return self.notify("No box there to remove (right-click on a box).".to_owned());
            };
            positions.remove(i);
        } else {
            if positions.len() >= crate::deepracer::objects::scenario::MAX_OBJECTS {
                return self.notify("That is as many boxes as a race may hold.".to_owned());
            }
            match self.box_on_road(point_m) {
                Ok(placed) => positions.push(placed),
                Err(why) => return self.notify(why),
            }
        }
        self.set_boxes(positions);
    }

    /// A drag that carried the box nearest `from_m` to `to_m`: the box goes there, or, off the
    /// road, stays where it was.
    fn move_box(&mut self, from_m: glam::DVec2, to_m: glam::DVec2) {
        let Some(mut positions) = self.box_positions() else {
            return;
        };
        let Some(i) = self.box_near(&positions, from_m) else {
            return self.notify("No box there to move (drag a box).".to_owned());
        };
        match self.box_on_road(to_m) {
            Ok(moved) => positions[i] = moved,
            Err(why) => return self.notify(format!("{why} The box stays where it was.")),
        }
        self.set_boxes(positions);
    }

    /// The boxes' fixed positions while the race is object avoidance: its fixed layout, or the
    /// one the first episode of its other layout shows, kept as it is.
    fn box_positions(&self) -> Option<Vec<crate::deepracer::objects::FixedObstacle>> {
        use crate::deepracer::objects::{FixedObstacle, ObstacleLayout, RaceType};
        let race = &self.state.race;
        if race.race_type != RaceType::ObjectAvoidance {
            return None;
        }
        let length_m = self.live.track.track.length_m();
        Some(match &race.obstacles.layout {
            ObstacleLayout::Fixed { positions } => positions.clone(),
            _ => race
                .obstacles
                .positions(length_m, 0)
                .into_iter()
                .map(|(d, lane)| FixedObstacle {
                    fraction: d / length_m,
                    lane,
                })
                .collect(),
        })
    }

    /// The index of the box nearest `point_m`, if one stands within half a metre of it.
    fn box_near(
        &self,
        positions: &[crate::deepracer::objects::FixedObstacle],
        point_m: glam::DVec2,
    ) -> Option<usize> {
        let track = &self.live.track.track;
        let length_m = track.length_m();
        let lanes = crate::deepracer::objects::Lanes::new(track);
        positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let pose = lanes.place(track, p.fraction * length_m, p.lane);
                (i, pose.position_m.distance(point_m))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, d)| *d < 0.5)
            .map(|(i, _)| i)
    }

    /// A box at `point_m`: the fraction of the lap it projects to (to 0.001) on the nearer
    /// lane, or why not (off the road).
    fn box_on_road(
        &self,
        point_m: glam::DVec2,
    ) -> Result<crate::deepracer::objects::FixedObstacle, String> {
        let track = &self.live.track.track;
        let projection = track.centre_line().project(point_m);
        if projection.distance_m > track.width_range_m().1 / 2.0 {
            return Err("Boxes go on the road: click between the borders.".to_owned());
        }
        Ok(crate::deepracer::objects::FixedObstacle {
            fraction: (projection.s_m / track.length_m() * 1000.0).round() / 1000.0,
            lane: crate::deepracer::objects::Lanes::new(track).nearest(point_m),
        })
    }

    /// Make `positions` the race's fixed layout, in track order as DeepRacer-on-AWS stores
    /// them (list index = order along it).
    fn set_boxes(&mut self, mut positions: Vec<crate::deepracer::objects::FixedObstacle>) {
        positions.sort_by(|a, b| a.fraction.total_cmp(&b.fraction));
        let mut race = self.state.race.clone();
        race.obstacles.count = positions.len();
        race.obstacles.layout = crate::deepracer::objects::ObstacleLayout::Fixed { positions };
        self.apply(Command::SetRace(Box::new(race)));
    }

    /// Make the share link; copy it, and show it in the address bar on the web.
    fn copy_link(&mut self, training: bool) {
        let mut shared = self.shared_state();
        if training {
            shared.training = Some(share::SharedTraining {
                bundle: self.state.bundle.clone(),
                hyperparameters: self.state.driver.hyperparameters.clone(),
            });
        }
        let fragment = share::encode(&shared);
        let url = format!("{}#{fragment}", files::page_url());
        files::show_link_in_address_bar(&fragment);
        self.ui.link_in_address_bar = true;
        self.ui.pending_copy = Some(url.clone());
        self.request_repaint();
        self.notify(format!(
            "Copied the link ({} characters): opening it restores this design, action space and track.",
            url.len()
        ));
        self.ui.last_link = Some(fragment);
    }

    /// Restore a share link's state; a link that fails leaves everything as it was and says
    /// which field is wrong.
    pub fn open_link(&mut self, link: &str) {
        let shared = match share::decode(link) {
            Ok(shared) => shared,
            Err(e) => return self.show_error(e.to_string()),
        };
        let mut next = self.state.clone();
        next.design = shared.design;
        next.action_space = shared.action_space;
        next.reverse = shared.reverse;
        next.drop_duplicate_waypoints = shared.drop_duplicate_waypoints;
        next.race = shared.race;
        if let Some(training) = shared.training {
            next.bundle = training.bundle;
            next.driver.hyperparameters = training.hyperparameters;
            next.show_bundle = true;
        }
        // The link's reward: its design, or its Python file once the user says yes to it (a
        // file of one's own is kept meanwhile, and on no). A file the user has already taken
        // — the link reopened by a reload — is in use at once.
        let mut offer = None;
        match shared.python {
            None => next.use_python = false,
            Some(python) => {
                if self.holds_python(&python) {
                    next.use_python = true;
                } else {
                    offer = Some(crate::app::code_offer::CodeOffer { source: python });
                }
            }
        }
        let mut drawn_track = None;
        if let TrackSource::Drawn { drawn } = &shared.track {
            match drawn.polylines().and_then(|l| l.into_track()) {
                Ok(track) => drawn_track = Some(track),
                Err(e) => return self.show_error(format!("link: track.drawn: {e}")),
            }
            // The link's drawing is the editor's drawing too.
            next.drawn = drawn.clone();
        }
        next.track = shared.track;
        match LoadedTrack::from_state_with(&next, drawn_track) {
            Ok(track) => {
                self.history.record(&self.state.design, false);
                if next.drawn != self.state.drawn {
                    // The link's drawing replaces the editor's: undo brings the old one back.
                    self.drawing_history.record(&self.state.drawn, false);
                }
                next.design_origin = DesignOrigin::Link;
                self.live.track = track;
                self.state = next;
                self.state.view.fit();
                self.refresh(
                    Changes::TRACK | Changes::DESIGN | Changes::ACTION_SPACE | Changes::DRAWING,
                );
                // The page was opened on it (or the fragment changed): it is in the address bar.
                self.ui.link_in_address_bar = true;
                let waits = match &offer {
                    Some(offer) => format!(
                        " Its Python file, {}, has not run: it waits for your answer.",
                        offer.source.short_name()
                    ),
                    None => String::new(),
                };
                // A newer link's file replaces an unanswered one.
                self.ui.code_offer = offer;
                self.notify(format!(
                    "Opened the link: {} on {}.{waits}",
                    display_design_name(&self.state.design),
                    self.live.track.name
                ));
            }
            Err(why) => self.show_error(format!("link: track: {why}")),
        }
    }

    /// Change the track-defining state; if the result does not load, keep everything as it
    /// was and say why.
    pub(super) fn change_state(&mut self, change: impl FnOnce(&mut State)) {
        self.change_state_with(change, None);
    }

    /// As [`Self::change_state`], with the new user track already built.
    fn change_state_with(&mut self, change: impl FnOnce(&mut State), drawn_track: Option<Track>) {
        let mut next = self.state.clone();
        change(&mut next);
        match LoadedTrack::from_state_with(&next, drawn_track) {
            Ok(track) => {
                let track_changed = track.id != self.live.track.id;
                self.live.track = track;
                self.state = next;
                if track_changed {
                    self.state.view.fit();
                }
                self.ui.message = None;
                self.refresh(Changes::TRACK);
            }
            Err(text) => self.show_error(text),
        }
    }

    /// Whether `source` is the state's Python file already (its name and text): a file from
    /// elsewhere the user said yes to before, which needs no second question.
    fn holds_python(&self, source: &PythonSource) -> bool {
        self.state
            .python
            .as_ref()
            .is_some_and(|p| p.same_file(source))
    }

    /// Hold `source` for the user's answer; a file already the reward's is used at once.
    fn offer_python(&mut self, source: PythonSource) {
        if source.origin.is_own() {
            return self.set_python(source);
        }
        if self.holds_python(&source) {
            self.state.use_python = true;
            return self.refresh(Changes::DESIGN);
        }
        self.ui.code_offer = Some(crate::app::code_offer::CodeOffer { source });
    }

    /// Run the Python file waiting for an answer (`yes`), or let it go.
    fn answer_code_offer(&mut self, yes: bool) {
        let Some(offer) = self.ui.code_offer.take() else {
            return;
        };
        let name = offer.source.short_name().to_owned();
        if !yes {
            let kept = match self.state.active_python() {
                Some(python) => format!("{} still pays the car", python.short_name()),
                None => "the design pays the car".to_owned(),
            };
            return self.notify(format!("Did not run {name} from {}: {kept}.", offer.from()));
        }
        let replaced = crate::app::code_offer::Replaced {
            python: self.state.python.clone(),
            use_python: self.state.use_python,
            accepted: name,
        };
        self.set_python(offer.source);
        if !self.ui.message.as_ref().is_some_and(|m| m.is_error) {
            self.notify(format!(
                "{} is the reward now, {}. Undo in the Python panel brings back {}.",
                replaced.accepted,
                crate::app::code_offer::WHERE_IT_RUNS,
                replaced.restores()
            ));
        }
        self.state.replaced_python = Some(replaced);
    }

    /// Bring back what the last accepted offer replaced.
    fn undo_code_offer(&mut self) {
        let Some(replaced) = self.state.replaced_python.take() else {
            return;
        };
        let restores = replaced.restores();
        self.state.python = replaced.python;
        self.state.use_python = replaced.use_python;
        self.ui.code.follow(self.state.python.as_ref());
        self.refresh(Changes::DESIGN);
        self.notify(format!("Undid {}: {restores} is back.", replaced.accepted));
    }

    /// Make `source` the reward; say whether it loaded.
    fn set_python(&mut self, source: PythonSource) {
        let name = source.short_name().to_owned();
        // The user's own file: what an accepted offer replaced is no longer one undo away.
        if source.origin.is_own() {
            self.state.replaced_python = None;
        }
        // The editor shows (and a check or fix that follows reads) the new file at once.
        self.ui.code.follow(Some(&source));
        self.state.python = Some(source);
        self.state.use_python = true;
        self.refresh(Changes::DESIGN);
        match self.live.python.as_ref().and_then(|p| p.load_failure()) {
            Some(failure) => self.show_error(format!("{name}: {failure}")),
            None => self.notify(format!("{name} is the reward now.")),
        }
    }

    /// A dropped or opened file, by what it is; one that fails to load leaves everything as it
    /// was and says why.
    fn load_file(&mut self, file: String, bytes: Vec<u8>) {
        match FileKind::of(&file, &bytes) {
            FileKind::Python => match String::from_utf8(bytes) {
                Ok(code) => self.set_python(PythonSource::new(file, code)),
                Err(e) => self.show_error(format!("{file}: not UTF-8 text: {e}")),
            },
            FileKind::ModelMetadata => {
                let text = String::from_utf8_lossy(&bytes);
                match ModelMetadata::from_json(&file, &text) {
                    Ok(metadata) => {
                        self.state.action_space = metadata.action_space;
                        self.refresh(Changes::ACTION_SPACE);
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
                        self.refresh(Changes::DRIVER);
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
                        self.state.design_origin = DesignOrigin::File { name: file.clone() };
                        self.refresh(Changes::DESIGN);
                        self.notify(format!("Loaded the design {file}."));
                    }
                    Err(e) => self.show_error(e),
                }
            }
            FileKind::Log | FileKind::Archive | FileKind::Metrics => {
                self.start_run(vec![(file, bytes)])
            }
            FileKind::Track => match track_file::load(&file, &bytes) {
                Ok(named) => {
                    let json = track_file::to_json(&named.name, &named.track);
                    self.change_state(|s| {
                        s.track = TrackSource::File { name: file, json };
                        s.reverse = false;
                    });
                    if self.ui.message.is_none() {
                        self.notify(format!("Loaded {}.", self.live.track.id));
                    }
                }
                // The track in use stays.
                Err(e) => self.show_error(e.to_string()),
            },
        }
    }

    /// Files dropped or picked together: the run's files (logs, simtrace CSVs, archives, and
    /// the JSON files beside them) are read as one run; each of the others as itself.
    fn load_files(&mut self, files: Vec<(String, Vec<u8>)>) {
        let kinds: Vec<FileKind> = files.iter().map(|(f, b)| FileKind::of(f, b)).collect();
        let has_run = kinds
            .iter()
            .any(|k| matches!(k, FileKind::Log | FileKind::Archive | FileKind::Metrics));
        let mut run = Vec::new();
        for ((file, bytes), kind) in files.into_iter().zip(kinds) {
            let beside_a_run = has_run
                && (matches!(kind, FileKind::ModelMetadata)
                    || (kind == FileKind::Track && file.to_lowercase().ends_with(".json")));
            if matches!(kind, FileKind::Log | FileKind::Archive | FileKind::Metrics) || beside_a_run
            {
                run.push((file, bytes));
            } else {
                self.load_file(file, bytes);
            }
        }
        if !run.is_empty() {
            self.start_run(run);
        }
    }

    /// Start reading files as one run (a small one is read at once).
    fn start_run(&mut self, files: Vec<(String, Vec<u8>)>) {
        let limit_bytes = self.state.unpack_limit_mib.saturating_mul(1 << 20);
        self.log_job = Some(log_job::LogJob::start(files).with_limit(limit_bytes));
        self.advance_log_job();
    }

    /// A read run: replay it on the built-in track it was recorded on (found by its track_len,
    /// else by its positions), with its action space; analyse it (the run window). The web
    /// build first fetches the tracks it may have been recorded on.
    pub(super) fn use_run(&mut self, file: String, run: Run) {
        let (candidates, _) = track_match::candidates(&run.rows, run.facts.world_name.as_deref());
        if self.downloads.is_waiting() || candidates.iter().any(|e| !e.is_available()) {
            let run = Box::new(run);
            return self.wait_for_tracks(Waiting::Run { file, run }, candidates);
        }
        self.use_run_now(file, run);
    }

    pub(super) fn use_run_now(&mut self, file: String, run: Run) {
        let found = track_match::identify(&run.rows, run.facts.world_name.as_deref());
        let logged_m = run.rows.first().map_or(0.0, |r| r.track_len_m);
        let mut notes = Vec::new();
        let current_fits = !self.live.track.is_builtin
            && catalog::logged_length_matches(logged_m, self.live.track.track.length_m());
        match &found {
            Some(found) if !current_fits => {
                if self.state.track.builtin_stem() != Some(found.entry.file_stem)
                    || self.state.reverse
                {
                    let stem = found.entry.file_stem;
                    self.change_state(|s| {
                        s.track = TrackSource::builtin(stem);
                        s.reverse = false;
                    });
                    notes.push(format!(
                        "It was recorded on {}: switched to it.",
                        self.live.track.name
                    ));
                }
                if let Some(note) = found.note() {
                    notes.push(format!("It was {note}."));
                }
            }
            Some(_) => {}
            None if current_fits => {}
            None => notes.push(format!(
                "Its track_len {logged_m} m matches no built-in track; replayed on {} ({:.3} m).",
                self.live.track.name,
                self.live.track.track.length_m()
            )),
        }
        let mut changes = Changes::DRIVER;
        if let Some(space) = &run.facts.action_space
            && *space != self.state.action_space
        {
            self.state.action_space = space.clone();
            changes |= Changes::ACTION_SPACE;
            notes.push(format!(
                "Its action space (from {}) is in use now.",
                run.facts
                    .action_space_from
                    .as_deref()
                    .and_then(|p| p.rsplit('/').next())
                    .unwrap_or("its logs")
            ));
        }
        // What the run had on its track: the race its logs' keys describe.
        match run.facts.scenario() {
            Ok(scenario) if !run.facts.scenario_keys.is_empty() => {
                let race = crate::deepracer::objects::Race::of(&scenario);
                if race != self.state.race {
                    notes.push(format!("On its track: {}.", scenario.summary()));
                    self.state.race = race;
                }
            }
            Ok(_) => {}
            Err(e) => notes.push(format!("Its object settings are unreadable ({e}).")),
        }
        if let Some((path, skipped)) = run.skipped.first() {
            notes.push(format!(
                "{} malformed lines skipped (first: {path} {skipped}).",
                run.skipped.len()
            ));
        }
        let iterations = run
            .episodes
            .iter()
            .filter_map(|e| e.iteration)
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        let summary = format!(
            "Loaded {file}: {} episodes, {} rows{}.{}",
            run.episodes.len(),
            run.rows.len(),
            if iterations > 1 {
                format!(", {iterations} iterations")
            } else {
                String::new()
            },
            notes.iter().map(|n| format!(" {n}")).collect::<String>()
        );
        self.log = Some(LoadedLog::new(file, run, found));
        self.state.driver.kind = DriverKind::Replay;
        self.state.driver.replay_episode = 0;
        self.state.show_run = true;
        self.ui.playback.step = 0;
        self.refresh(changes);
        self.notify(summary);
    }

    fn notify(&mut self, text: String) {
        self.ui.message = Some(Message {
            text,
            is_error: false,
            download: None,
        });
    }

    pub(super) fn show_error(&mut self, text: String) {
        log::warn!("{text}");
        self.ui.message = Some(Message {
            text,
            is_error: true,
            download: None,
        });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deepracer::action_space::ActionSpace;
    use crate::track::drawn::DrawnTrack;

    /// A log whose every line is malformed is an error naming the file, and nothing changes.
    #[test]
    fn a_log_without_readable_rows_is_an_error_naming_the_file_and_nothing_changes() {
        let mut app = RewardStudioApp::with_state(State::default());
        let before = app.state.clone();
        app.apply(Command::LoadFile {
            file: "empty.log".to_owned(),
            bytes: b"SIM_TRACE_LOG:0,1,2\n".to_vec(),
        });
        let message = app.ui.message.clone().expect("a message");
        assert!(message.is_error, "{message:?}");
        assert!(
            message.text.starts_with("empty.log: no steps")
                && message.text.contains(
                    "empty.log: no readable step rows (line 1: SIM_TRACE_LOG line with 3 fields"
                ),
            "{}",
            message.text
        );
        assert!(app.log.is_none());
        assert_eq!(app.state, before);
    }

    fn pentagon() -> DrawnTrack {
        let mut drawn = DrawnTrack::default();
        for (x, y) in [(0.0, 0.0), (6.0, 0.0), (7.0, 4.0), (3.0, 6.0), (-1.0, 4.0)] {
            drawn.push(x, y);
        }
        drawn
    }

    /// The drawing's checks depend on the action space's top speed (`live/mod.rs`'s table): a
    /// faster action space re-checks the drawing at once.
    #[test]
    fn a_faster_action_space_rechecks_the_drawing() {
        let mut app = RewardStudioApp::with_state(State::default());
        app.apply(Command::SetDrawn {
            drawn: Box::new(pentagon()),
            gesture: false,
        });
        let tight = |app: &RewardStudioApp| {
            app.live
                .drawing
                .warnings
                .iter()
                .any(|w| w.contains("the car turns no tighter"))
        };
        assert!(!tight(&app), "{:?}", app.live.drawing.warnings);
        let fast = ActionSpace::continuous(0.5, 4.0, 30.0);
        app.apply(Command::SetActionSpace(fast));
        assert!(tight(&app), "{:?}", app.live.drawing.warnings);
    }

    /// A state saved with the trained driver trains again after a reload.
    #[test]
    fn the_trained_driver_trains_from_the_start() {
        let mut state = State::default();
        state.driver.kind = DriverKind::Trained;
        let app = RewardStudioApp::with_state(state);
        assert!(app.live.training.is_some());
    }

    #[test]
    fn what_a_change_touches() {
        assert!(Changes::TRACK.episode() && Changes::POLICY.episode());
        assert!(!Changes::DRAWING.episode() && !Changes::COMPARISON.episode());
        let both = Changes::DESIGN | Changes::DRAWING;
        assert!(both.contains(Changes::DESIGN) && both.contains(Changes::DRAWING));
        assert!(!both.contains(Changes::TRACK));
        assert_eq!(Changes::NONE | Changes::NONE, Changes::default());
    }
}
