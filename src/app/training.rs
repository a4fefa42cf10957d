//! The trained-policy driver: the fast trainer runs a few candidates per frame against the
//! current design, restarts whenever the design, the track or the action space changes, and
//! its current policy drives the live episode while it learns.

use egui_plot::{Legend, Line, Plot, PlotPoints};

use super::Command;
use crate::lesson::{Lesson, lesson};
use crate::policy::Policy;
use crate::reward::Design;
use crate::simulator::{Episode, Simulator};
use crate::train::{Iteration, TrainSettings, Trainer};

/// Training stops (and can be continued) after this many iterations.
pub const ITERATIONS_PER_RUN: usize = 30;
/// Candidates scored per frame: about 4 × 600 simulated steps each.
pub const CANDIDATES_PER_FRAME: usize = 3;

pub struct TrainingRun {
    /// What the run was trained for (design, track, direction, action space), as text.
    pub key: String,
    trainer: Trainer,
    pub curve: Vec<Iteration>,
    pub paused: bool,
    /// Iterations to run before stopping by itself.
    pub target_iterations: usize,
    pub policy: Policy,
    /// Pure pursuit on the same track, for the lesson.
    pub reference: Episode,
    pub lesson: Option<Lesson>,
}

impl TrainingRun {
    pub fn new(key: String, sim: &Simulator<'_>, design: Design, reference: Episode) -> Self {
        let trainer = Trainer::new(sim, design, TrainSettings::default());
        let policy = trainer.policy();
        Self {
            key,
            trainer,
            curve: Vec::new(),
            paused: false,
            target_iterations: ITERATIONS_PER_RUN,
            policy,
            reference,
            lesson: None,
        }
    }

    pub fn is_running(&self) -> bool {
        !self.paused && self.curve.len() < self.target_iterations
    }

    /// Score a few candidates; true when an iteration finished (the policy changed).
    pub fn work(&mut self, sim: &Simulator<'_>) -> bool {
        if !self.is_running() {
            return false;
        }
        match self.trainer.advance(sim, CANDIDATES_PER_FRAME) {
            Some(iteration) => {
                self.curve.push(iteration);
                self.policy = self.trainer.policy();
                true
            }
            None => false,
        }
    }

    /// Run `more` iterations beyond the current target.
    pub fn extend(&mut self, more: usize) {
        self.target_iterations = self.curve.len() + more;
        self.paused = false;
    }
}

/// The learning curve, the run's state and controls, and what the reward teaches.
pub fn show(ui: &mut egui::Ui, run: Option<&TrainingRun>, commands: &mut Vec<Command>) {
    let Some(run) = run else {
        ui.label("Training starts when this driver is chosen.");
        return;
    };
    let last = run.curve.last();
    ui.label(match last {
        None => "Learning: the first iteration is under way...".to_owned(),
        Some(it) => format!(
            "Iteration {} of {}: {} of 4 starts lap{}, completion {:.0} %, {} steps simulated",
            it.index + 1,
            run.target_iterations,
            it.laps,
            it.lap_time_secs
                .map_or_else(String::new, |t| format!(" in {t:.1} s")),
            it.completion_pct,
            it.steps
        ),
    });
    ui.horizontal(|ui| {
        if run.is_running() {
            if ui
                .button("Pause")
                .on_hover_text("Stop learning for now")
                .clicked()
            {
                commands.push(Command::PauseTraining(true));
            }
        } else if ui
            .button("Continue")
            .on_hover_text(format!("Learn for {ITERATIONS_PER_RUN} more iterations"))
            .clicked()
        {
            commands.push(Command::PauseTraining(false));
        }
        if ui
            .button("Restart")
            .on_hover_text("Forget the policy and learn again from zero")
            .clicked()
        {
            commands.push(Command::RestartTraining);
        }
        if ui
            .button("Download policy.json")
            .on_hover_text(
                "The current policy (reward-studio-policy v1): `reward-studio evaluate --policy`",
            )
            .clicked()
        {
            commands.push(Command::Download {
                file: "policy.json".to_owned(),
                text: run.policy.to_json(),
            });
        }
    });
    let mean: PlotPoints = run
        .curve
        .iter()
        .map(|it| [it.index as f64, it.mean_return])
        .collect();
    let best: PlotPoints = run
        .curve
        .iter()
        .map(|it| [it.index as f64, it.best_return])
        .collect();
    Plot::new("learning_curve")
        .height(110.0)
        .legend(Legend::default())
        .x_axis_label("iteration")
        .y_axis_label("return")
        .allow_scroll(false)
        .show(ui, |plot| {
            plot.line(Line::new("mean return", mean));
            plot.line(Line::new("best return", best));
        });
    if let Some(lesson) = &run.lesson {
        ui.label(egui::RichText::new("What does this reward teach?").strong());
        let lap = |t: Option<f64>| t.map_or_else(|| "no lap".to_owned(), |t| format!("{t:.1} s"));
        ui.label(format!(
            "Trained lap {}, pure pursuit {}.",
            lap(lesson.trained_lap_secs),
            lap(lesson.reference_lap_secs)
        ));
        for warning in &lesson.warnings {
            ui.colored_label(ui.visuals().warn_fg_color, warning);
        }
        if let Some((term, share)) = lesson.top_term {
            ui.label(format!(
                "The reward pays for this mostly through {} ({:.0} % of what it paid).",
                term.label(),
                share * 100.0
            ));
        }
    }
}

/// Refresh the lesson after the policy's episode changed.
pub fn update_lesson(run: &mut TrainingRun, episode: &Episode) {
    run.lesson = Some(lesson(episode, &run.reference));
}
