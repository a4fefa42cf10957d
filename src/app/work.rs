//! The work a frame moves on before it draws: built-in tracks arriving, a log read a piece at
//! a time, Python answers, training, and a run's analysis. Called from eframe's `App::logic`
//! (which runs before each frame's `ui`, and also while the window is hidden), and by the
//! tests and the frame benchmark before they draw.

use crate::app::io::log_job;
use crate::app::io::track_downloads::Waiting;
use crate::app::live::{self, Changes, training};
use crate::app::studio::RewardStudioApp;

/// How long a frame works on reading or analysing a run before it draws.
pub const FRAME_WORK_SECS: f64 = 0.04;

impl RewardStudioApp {
    /// Move the background work on by a frame's share, and ask for the next frame while any
    /// is left.
    pub fn work(&mut self, ctx: &egui::Context) {
        self.ui.ctx = Some(ctx.clone());
        self.advance_downloads(ctx);
        if let Some(text) = self.ui.pending_copy.take() {
            ctx.copy_text(text);
        }
        // A run being read or analysed works in pieces for up to FRAME_WORK_SECS a frame: a
        // slow frame (headless Chromium draws in software) then still moves it on apace.
        let started = web_time::Instant::now();
        let within_budget = || started.elapsed().as_secs_f64() < FRAME_WORK_SECS;
        while self.log_job.is_some() && within_budget() {
            self.advance_log_job();
        }
        self.advance_python(ctx);
        self.advance_audit(ctx);
        self.advance_training(ctx);
        if self
            .live
            .preview
            .advance(&self.live.track.track, FRAME_WORK_SECS)
        {
            if self.live.preview.is_waiting() {
                ctx.request_repaint_after(crate::python::ANSWER_POLL);
            } else {
                ctx.request_repaint();
            }
        }
        let analysing = loop {
            let going = self.live.run_analysis.advance(
                self.log.as_ref(),
                &self.live.track.track,
                crate::app::live::run_analysis::ROWS_PER_FRAME,
            );
            // A Python host answers in a later frame: no use asking again in this one.
            if !going || !within_budget() || self.live.run_analysis.is_waiting() {
                break going;
            }
        };
        if self.log_job.is_some() || (analysing && !self.live.run_analysis.is_waiting()) {
            ctx.request_repaint();
        } else if analysing {
            // Waiting on a Python host: its answer asks for the frame.
            ctx.request_repaint_after(crate::python::ANSWER_POLL);
        }
    }

    /// Start the track downloads waiting work needs, and carry out the work whose tracks came.
    fn advance_downloads(&mut self, ctx: &egui::Context) {
        let advance = self.downloads.advance(ctx);
        for error in advance.errors {
            self.show_error(error);
        }
        for work in advance.ready {
            match work {
                Waiting::Command(command) => self.apply_now(command),
                Waiting::Run { file, run } => self.use_run_now(file, *run),
                Waiting::Restore(track) => {
                    let view = self.state.view.clone();
                    self.change_state(|s| s.track = track);
                    self.state.view = view;
                }
            }
        }
    }

    /// Bring the audit and its landscape up to date while they are shown (a design's at once,
    /// a Python file's when its host answers).
    fn advance_audit(&mut self, ctx: &egui::Context) {
        let view = &self.state.view.landscape;
        let landscape = view.shown.then(|| view.settings(&self.state.action_space));
        if self.state.editing || (!self.state.show_audit && landscape.is_none()) {
            return;
        }
        let track = &self.live.track.track;
        let reward_line = self.live.racing_line.line_of_reward(track, &self.state);
        // Borrowed, not copied: this runs every frame while the audit is shown.
        let line = self
            .live
            .racing_line
            .get(track, &self.state)
            .plan
            .as_ref()
            .ok()
            .map(|plan| &plan.line);
        let wanted = live::audit::Wanted {
            battery: self.state.show_audit,
            landscape,
            spot: self.ui.audit_spot,
            line,
            reward_line,
        };
        if self.live.audit.advance(track, &self.state, wanted) {
            ctx.request_repaint_after(crate::python::ANSWER_POLL);
        }
    }

    /// Take the Python host's answer for the live episode when it has come (the browser's
    /// worker answers in a later frame, and its answer asks for that frame); look again every
    /// [`crate::python::ANSWER_POLL`] meanwhile.
    fn advance_python(&mut self, ctx: &egui::Context) {
        self.advance_tools(ctx);
        if !self.live.is_scoring() {
            return;
        }
        ctx.request_repaint_after(crate::python::ANSWER_POLL);
        self.update_live(|live, inputs| live.poll_python(inputs));
    }

    /// Take the validator's verdict and the fixer's rewrite when they have come.
    fn advance_tools(&mut self, ctx: &egui::Context) {
        let code = &mut self.ui.code;
        if let Some(check) = &mut code.pending_check {
            ctx.request_repaint_after(crate::python::ANSWER_POLL);
            if let Some(answer) = self.ui.tools.poll(check.lint) {
                check.flake8 = Some(
                    answer
                        .map(|reply| reply.problems)
                        .map_err(|f| f.to_string()),
                );
            }
            if let Some(answer) = self.ui.tools.poll(check.validate) {
                check.runtime = Some(answer.map(|reply| reply.results).map_err(|f| f.to_string()));
            }
            if let Some(answer) = self.ui.tools.poll(check.objects) {
                check.object_keys = Some(
                    answer
                        .map(|reply| reply.findings)
                        .map_err(|f| f.to_string()),
                );
            }
            if let (Some(flake8), Some(runtime), Some(object_keys)) =
                (&check.flake8, &check.runtime, &check.object_keys)
            {
                code.verdict = Some(crate::app::panels::code_panel::Verdict {
                    rules: crate::export::rules::check(&check.code),
                    code: check.code.clone(),
                    flake8: flake8.clone(),
                    runtime: runtime.clone(),
                    object_keys: object_keys.clone(),
                });
                code.pending_check = None;
            }
        }
        if let Some(id) = code.pending_fix {
            ctx.request_repaint_after(crate::python::ANSWER_POLL);
            if let Some(answer) = self.ui.tools.poll(id) {
                code.pending_fix = None;
                match answer {
                    Ok(reply) => code.proposed_fix = reply.code,
                    Err(failure) => self.show_error(format!("The fixer could not run: {failure}")),
                }
            }
        }
    }

    /// Score a few of the trainer's candidates; show the new policy after each iteration.
    fn advance_training(&mut self, ctx: &egui::Context) {
        let Some(run) = &mut self.live.training else {
            return;
        };
        if !run.is_running() {
            return;
        }
        ctx.request_repaint();
        let sim = live::simulator(&self.live.track.track, &self.state);
        if run.work(&sim, training::WORK_PER_FRAME_SECS) {
            self.refresh(Changes::POLICY);
        }
    }

    /// Read the next piece of the run being loaded; use it once it is read.
    pub(super) fn advance_log_job(&mut self) {
        let Some(job) = self.log_job.as_mut() else {
            return;
        };
        let Some(result) = job.advance(log_job::BYTES_PER_FRAME) else {
            return;
        };
        let file = job.file.clone();
        self.log_job = None;
        match result {
            Ok(run) => self.use_run(file, run),
            Err(e) if e.contains(crate::deepracer::archive::LIMIT_PHRASE) => self.show_error(
                format!("{e}. Raise it with \"Unpack at most\" under the file buttons."),
            ),
            Err(e) => self.show_error(e),
        }
    }
}
