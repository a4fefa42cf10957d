//! One frame of the UI: the panels around the central canvas, each drawing from the state and
//! pushing the commands the user gave.

use crate::app::canvas::{editor, track_view};
use crate::app::command::Command;
use crate::app::panels::{
    PanelContext, audit_view, bundle_view, code_offer, code_panel, compare, designer, driver_panel,
    episode, export_panel, paper_view, playback, plot_panel, race_panel, run_view, side_panel,
    top_bar,
};
use crate::app::state::DriverKind;
use crate::app::studio::RewardStudioApp;

impl RewardStudioApp {
    /// Lay out the whole UI and return what the user asked for.
    pub fn draw(&mut self, ui: &mut egui::Ui) -> Vec<Command> {
        let mut commands = Vec::new();
        let job = self
            .log_job
            .as_ref()
            .map(|j| (j.file.as_str(), j.progress()));
        egui::Panel::top("top_bar").show(ui, |ui| {
            top_bar::top_bar(
                ui,
                self.ui.message.as_ref(),
                job,
                self.downloading(),
                &self.state,
                &mut commands,
            );
        });
        if self.state.use_python {
            self.ui.code.follow(self.state.python.as_ref());
            egui::Panel::right("python")
                .resizable(true)
                .default_size(460.0)
                .min_size(320.0)
                .show(ui, |ui| {
                    code_panel::show(
                        ui,
                        self.live.python.as_ref(),
                        &self.live.episode,
                        &mut self.ui.code,
                        self.state.replaced_python.as_ref(),
                        &mut commands,
                    );
                });
        } else if self.state.show_export {
            egui::Panel::right("export")
                .resizable(true)
                .default_size(460.0)
                .min_size(300.0)
                .show(ui, |ui| {
                    export_panel::show(
                        ui,
                        &self.live.export,
                        &self.state.action_space,
                        &mut commands,
                    );
                });
        }
        self.left_panel(ui, &mut commands);
        let plot_hover = self.bottom_panel(ui, &mut commands);
        let view_hover = self.central_panel(ui, plot_hover, &mut commands);
        self.ui.hovered_waypoint = view_hover.or(plot_hover);
        designer::undo_shortcuts(ui.ctx(), self.state.editing, &mut commands);
        if self.state.show_paper {
            paper_view::window(
                ui.ctx(),
                &self.state.design,
                &self.live.track,
                &self.live.episode,
                self.state.active_python().map(|p| p.short_name()),
                &mut commands,
            );
        }
        if self.state.use_python {
            code_panel::fix_window(ui.ctx(), &self.ui.code, &mut commands);
        }
        if self.state.show_audit && !self.state.editing {
            audit_view::window(
                ui.ctx(),
                &self.live.audit,
                &self.state,
                &mut self.ui.audit_sort,
                &mut commands,
            );
        }
        if self.state.show_bundle && !self.state.editing {
            let request = crate::app::live::bundle::request_of(&self.state, &self.live.export);
            let built = request.as_ref().ok().map(|r| self.live.bundle.get(r));
            bundle_view::window(
                ui.ctx(),
                &bundle_view::BundleView {
                    settings: &self.state.bundle,
                    request: &request,
                    built,
                },
                &mut commands,
            );
        }
        if self.state.show_run
            && !self.state.editing
            && let Some(log) = &self.log
        {
            run_view::window(
                ui.ctx(),
                &run_view::RunView {
                    log,
                    analysis: self.live.run_analysis.analysis(),
                    progress: self.live.run_analysis.progress(Some(log)),
                    rescored_by: self.live.run_analysis.rescored_by(),
                    track_id: &self.live.track.id,
                    track_name: &self.live.track.name,
                    heatmap: self.state.view.heatmap,
                    driver: &self.state.driver,
                    preview: run_view::PreviewView {
                        comparison: self.live.preview.comparison(
                            log,
                            &self.live.track.track,
                            &self.state.reward(),
                        ),
                        progress: self.live.preview.progress(),
                        failure: self.live.preview.failure(),
                    },
                },
                &mut commands,
            );
        }
        playback::shortcuts(ui.ctx(), &self.ui.playback, &mut commands);
        if !ui.input(|i| i.pointer.any_down()) {
            self.history.end_gesture();
            self.drawing_history.end_gesture();
        }
        playback::help_window(ui.ctx(), &self.ui.playback, &mut commands);
        if let Some(offer) = &self.ui.code_offer {
            code_offer::prompt(ui.ctx(), offer, self.state.active_python(), &mut commands);
        }
        let dt_secs = f64::from(ui.input(|i| i.stable_dt)).min(0.1);
        self.ui
            .playback
            .tick(dt_secs, self.live.episode.steps.len());
        if self.ui.playback.playing {
            ui.ctx().request_repaint();
        }
        commands
    }

    /// The left panel: the track and its facts (or the editor's panel), the comparison, the
    /// designer.
    fn left_panel(&mut self, ui: &mut egui::Ui, commands: &mut Vec<Command>) {
        let reveal_compare = std::mem::take(&mut self.ui.reveal_compare);
        let cx = PanelContext {
            state: &self.state,
            live: &self.live,
            log: self.log.as_ref(),
            loaded_policy: self.loaded_policy.as_ref().map(|(file, _)| file.as_str()),
            undo: self.history.undo_state(),
        };
        egui::Panel::left("designer")
            .resizable(true)
            .default_size(300.0)
            .min_size(240.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    if self.state.editing {
                        let is_drawing = self.state.track.drawn().is_some();
                        editor::panel(
                            ui,
                            (!is_drawing)
                                .then_some((self.live.track.name.as_str(), &self.live.track.track)),
                            editor::Drawing {
                                drawn: &self.state.drawn,
                                status: &self.live.drawing,
                            },
                            &mut self.ui.editor,
                            &self.drawing_history.undo_state(),
                            (
                                self.state.view.show_racing_line,
                                // A drawing that is no track has no line: the last one
                                // computed is another track's.
                                self.live
                                    .drawing
                                    .track
                                    .as_ref()
                                    .and(self.live.racing_line.last()),
                            ),
                            commands,
                        );
                    } else {
                        side_panel::show(ui, &cx, commands);
                    }
                    ui.separator();
                    // One header per race type: choosing boxes or bots opens it.
                    egui::CollapsingHeader::new("Race")
                        .id_salt(("race", self.state.race.race_type.code()))
                        .default_open(
                            self.state.race.race_type
                                != crate::deepracer::objects::RaceType::TimeTrial,
                        )
                        .show(ui, |ui| race_panel::show(ui, &cx, commands));
                    ui.separator();
                    egui::CollapsingHeader::new("Compare A/B")
                        .default_open(self.state.pinned.is_some())
                        .open(reveal_compare.then_some(true))
                        .show(ui, |ui| compare::section(ui, &cx, commands));
                    ui.separator();
                    designer::show(ui, &cx, commands);
                    ui.separator();
                    ui.heading("Driver");
                    driver_panel::show(ui, &cx, commands);
                    ui.separator();
                    episode::stats(ui, &self.live.episode);
                    episode::objects(
                        ui,
                        &self.live.track.track,
                        &self.live.episode,
                        self.ui.playback.step,
                    );
                });
            });
    }

    /// The bottom panel: the playback bar and the plots; the waypoint hovered in a plot.
    fn bottom_panel(&mut self, ui: &mut egui::Ui, commands: &mut Vec<Command>) -> Option<usize> {
        egui::Panel::bottom("traces")
            .resizable(true)
            .default_size(210.0)
            .min_size(120.0)
            .show(ui, |ui| {
                playback::controls(
                    ui,
                    &self.ui.playback,
                    self.live.episode.steps.len(),
                    commands,
                );
                // The line's speed and curvature join the plots while it is shown or driven.
                let racing_line = (self.state.view.show_racing_line
                    || self.state.driver.kind == DriverKind::RacingLine)
                    .then(|| {
                        self.live
                            .racing_line
                            .get(&self.live.track.track, &self.state)
                    });
                plot_panel::show(
                    ui,
                    &self.live.track,
                    (
                        &self.live.episode,
                        self.live
                            .comparison
                            .as_ref()
                            .map(|c| c.a(self.state.compare_mode)),
                    ),
                    self.ui.hovered_waypoint,
                    self.ui.playback.step,
                    (
                        &self.state.traces,
                        self.state.driver.hyperparameters.discount_factor,
                        racing_line,
                    ),
                    commands,
                )
            })
            .inner
    }

    /// The centre: the track view (or the editor's canvas); the waypoint hovered in it.
    fn central_panel(
        &mut self,
        ui: &mut egui::Ui,
        plot_hover: Option<usize>,
        commands: &mut Vec<Command>,
    ) -> Option<usize> {
        egui::CentralPanel::no_frame()
            .show(ui, |ui| {
                if self.state.editing {
                    let racing_line = self
                        .update_editor_racing_line(ui.ctx())
                        .then(|| self.live.racing_line.last())
                        .flatten();
                    editor::view(
                        ui,
                        editor::Drawing {
                            drawn: &self.state.drawn,
                            status: &self.live.drawing,
                        },
                        &mut self.state.editor_view,
                        self.state.editor_frame_m,
                        &mut self.ui.editor,
                        racing_line,
                        commands,
                    );
                    return None;
                }
                let overlay = match &self.live.comparison {
                    Some(c) if self.state.trail_by_difference => {
                        track_view::Overlay::of_difference(&self.live.episode, &c.same)
                    }
                    _ => track_view::Overlay::of_episode(&self.live.episode),
                }
                .at_step(self.ui.playback.step);
                let design = &self.state.design;
                // Only an overlay that shows it needs the design's curvature.
                let curvature_per_m =
                    if self.state.view.centre_colour == track_view::CentreColour::Plain {
                        Vec::new()
                    } else {
                        self.live
                            .track
                            .track
                            .curvature_per_waypoint(design.curvature.window as usize)
                    };
                let pure_pursuit = self.state.driver.kind == DriverKind::PurePursuit
                    || (self.state.driver.kind == DriverKind::Replay && self.log.is_none());
                let racing_line = self.state.view.show_racing_line.then(|| {
                    self.live
                        .racing_line
                        .get(&self.live.track.track, &self.state)
                });
                let heatmap = self
                    .state
                    .view
                    .heatmap
                    .filter(|_| self.log.is_some())
                    .zip(self.live.run_analysis.analysis())
                    .map(|(layer, analysis)| track_view::Heat {
                        maps: &analysis.heatmaps,
                        layer,
                    });
                let placing_boxes = self.state.view.placing_boxes
                    && self.state.race.race_type
                        == crate::deepracer::objects::RaceType::ObjectAvoidance;
                let landscape = match self.live.audit.landscape() {
                    Some(Ok(paid)) if self.state.view.landscape.shown => Some(paid),
                    _ => None,
                };
                let extras = track_view::Extras {
                    landscape,
                    placing_boxes,
                    heatmap,
                    racing_line,
                    curvature_per_m: &curvature_per_m,
                    curve_threshold_per_m: design.segments.threshold_per_m,
                    lookahead_m: pure_pursuit.then_some(self.state.driver.lookahead_m),
                    reference_line_m: self
                        .live
                        .training
                        .as_ref()
                        .map(|run| run.reference_line_m.as_slice()),
                };
                let response = track_view::show(
                    ui,
                    &self.live.track.track,
                    &mut self.state.view,
                    plot_hover,
                    &overlay,
                    &extras,
                );
                if response.fit_requested {
                    commands.push(Command::FitView);
                }
                self.ui.track_transform = response.transform;
                if self.state.view.landscape.shown
                    && let Some(p_m) = response.hovered_m
                {
                    let spot = crate::analysis::landscape::spot_of(&self.live.track.track, p_m);
                    if self.ui.audit_spot != Some(spot) {
                        self.ui.audit_spot = Some(spot);
                        // The next frame's work pays the grid at the new spot.
                        ui.ctx().request_repaint();
                    }
                }
                if let Some((point_m, remove)) = response.clicked_m
                    && placing_boxes
                {
                    commands.push(Command::BoxAt { point_m, remove });
                }
                if let Some((from_m, to_m)) = response.moved_box_m
                    && placing_boxes
                {
                    commands.push(Command::MoveBox { from_m, to_m });
                }
                response.hovered_waypoint
            })
            .inner
    }
}

/// While a drag changes the drawing, the editor's racing line is computed at most this often…
pub const EDITOR_LINE_REFRESH_SECS: f64 = 0.3;
/// …and once the drawing has been still this long.
pub const EDITOR_LINE_SETTLE_SECS: f64 = 0.15;

impl RewardStudioApp {
    /// Bring the editor's racing line up to date when it is due: none is shown unless "Show
    /// racing line" is on and the drawing is a track (false); the drawing's line is computed
    /// at most every [`EDITOR_LINE_REFRESH_SECS`] during a drag and once the drawing has been
    /// still for [`EDITOR_LINE_SETTLE_SECS`]; in between the last line stays, and a frame is
    /// asked for when the next is due.
    fn update_editor_racing_line(&mut self, ctx: &egui::Context) -> bool {
        if !self.state.view.show_racing_line || self.live.drawing.track.is_none() {
            return false;
        }
        let track = &self.live.track.track;
        if self.live.racing_line.is_current(track, &self.state) {
            return true;
        }
        let since = |at: Option<web_time::Instant>| {
            at.map_or(f64::INFINITY, |at| at.elapsed().as_secs_f64())
        };
        let wait = editor_line_wait_secs(
            since(self.ui.drawing_changed),
            since(self.ui.editor_line_computed),
        );
        if let Some(wait) = wait {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(wait));
            return true;
        }
        self.live.racing_line.get(track, &self.state);
        // From the end of the computation: a slow one does not make every frame due.
        self.ui.editor_line_computed = Some(web_time::Instant::now());
        true
    }
}

/// How long to wait before the editor's racing line is computed again, `still_secs` after
/// the drawing last changed and `computed_secs` after the line was last computed: `None`
/// when it is due now.
///
/// ```
/// # use reward_studio::app::editor_line_wait_secs;
/// assert_eq!(editor_line_wait_secs(1.0, 0.01), None); // still: now
/// assert_eq!(editor_line_wait_secs(0.01, 0.5), None); // dragging, last long ago: now
/// assert_eq!(editor_line_wait_secs(0.05, 0.1), Some(0.1)); // dragging: when still
/// assert_eq!(editor_line_wait_secs(0.01, 0.25), Some(0.05)); // or when due, if sooner
/// assert_eq!(editor_line_wait_secs(0.149, 0.0), Some(0.01)); // a frame at least 10 ms on
/// ```
pub fn editor_line_wait_secs(still_secs: f64, computed_secs: f64) -> Option<f64> {
    if still_secs >= EDITOR_LINE_SETTLE_SECS || computed_secs >= EDITOR_LINE_REFRESH_SECS {
        return None;
    }
    let wait = (EDITOR_LINE_SETTLE_SECS - still_secs).min(EDITOR_LINE_REFRESH_SECS - computed_secs);
    Some(((wait * 1e3).round() / 1e3).max(0.01))
}
