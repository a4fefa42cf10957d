//! The trained-policy driver's panel: the trainer and its hyperparameters, the learning curve,
//! pause/continue/restart, the policy download and the lesson. The run itself is
//! `live/training.rs`.

use egui_plot::{Legend, Line, Plot, PlotPoints};

use crate::app::command::Command;
use crate::app::live::TrainingRun;
use crate::app::state::DriverSettings;
use crate::train::Algorithm;
use crate::train::ppo::{Hyperparameters, LossType};

/// The trainer picker and PPO's hyperparameters, under the console's names.
pub fn trainer_controls(ui: &mut egui::Ui, driver: &mut DriverSettings) {
    ui.horizontal(|ui| {
        ui.label("Trainer");
        ui.selectable_value(&mut driver.algorithm, Algorithm::Cem, "CEM")
            .on_hover_text(
                "The cross-entropy method over a linear policy: 24 candidates per iteration, \
                 each driven from 4 starts, the 6 best set the next mean and spread. Laps in a \
                 fraction of a second: the fast preview of what the reward teaches.",
            );
        ui.selectable_value(&mut driver.algorithm, Algorithm::Ppo, "PPO")
            .on_hover_text(
                "Clipped PPO as DeepRacer trains: episodes from round-robin starts, then epochs \
                 of minibatch Adam steps on the clipped surrogate. Slower; shows how the \
                 console's hyperparameters interact with the reward.",
            );
    });
    if driver.algorithm != Algorithm::Ppo {
        return;
    }
    egui::CollapsingHeader::new("Hyperparameters")
        .id_salt("ppo_hyperparameters")
        .default_open(false)
        .show(ui, |ui| {
            hyperparameter_controls(ui, &mut driver.hyperparameters)
        });
}

fn hyperparameter_controls(ui: &mut egui::Ui, h: &mut Hyperparameters) {
    egui::ComboBox::from_label("Gradient descent batch size")
        .selected_text(h.batch_size.to_string())
        .show_ui(ui, |ui| {
            for size in [32, 64, 128, 256, 512] {
                ui.selectable_value(&mut h.batch_size, size, size.to_string());
            }
        })
        .response
        .on_hover_text("Steps per Adam step (batch_size; console default 64)");
    ui.add(egui::Slider::new(&mut h.num_epochs, 1..=10).text("Number of epochs"))
        .on_hover_text(
            "Passes over the collected steps per iteration (num_epochs; console default 10)",
        );
    ui.add(
        egui::Slider::new(&mut h.lr, 1e-5..=1e-2)
            .logarithmic(true)
            .text("Learning rate"),
    )
    .on_hover_text("Adam's step size: θ ← θ − lr · m̂ / (√v̂ + 1e-8) (lr; console default 0.0003)");
    ui.add(egui::Slider::new(&mut h.beta_entropy, 0.0..=0.1).text("Entropy"))
        .on_hover_text(
            "β in loss = −clipped surrogate − β·H(π): more keeps exploring longer \
             (beta_entropy; console default 0.01)",
        );
    ui.add(egui::Slider::new(&mut h.discount_factor, 0.9..=1.0).text("Discount factor"))
        .on_hover_text(
            "γ in the return Σ γᵏ r_k: 0.999 looks about 1000 steps ahead, 0.9 about 10 \
             (discount_factor; console default 0.999)",
        );
    egui::ComboBox::from_label("Loss type")
        .selected_text(match h.loss_type {
            LossType::Huber => "Huber",
            LossType::MeanSquaredError => "Mean squared error",
        })
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut h.loss_type, LossType::Huber, "Huber");
            ui.selectable_value(
                &mut h.loss_type,
                LossType::MeanSquaredError,
                "Mean squared error",
            );
        })
        .response
        .on_hover_text(
            "The value network's loss on e = V(s) − target: Huber ½e² for |e| ≤ 1, |e| − ½ \
             beyond; or ½e² (loss_type; console default Huber)",
        );
    ui.add(
        egui::Slider::new(&mut h.num_episodes_between_training, 5..=100)
            .text("Episodes between updates"),
    )
    .on_hover_text(
        "Number of experience episodes between each policy-updating iteration, each from the \
         next round-robin start, 0.05 of the lap on (num_episodes_between_training; console \
         default 20)",
    );
    if ui
        .button("Console defaults")
        .on_hover_text(
            "batch 64, 10 epochs, lr 0.0003, entropy 0.01, discount 0.999, Huber, 20 episodes",
        )
        .clicked()
    {
        *h = Hyperparameters::default();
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
            "{} iteration {} of {}: {} of {} starts lap{}{}, completion {:.0} %, {} steps \
             simulated",
            run.algorithm.label(),
            it.index + 1,
            run.target_iterations,
            it.laps,
            run.learner.report_starts(),
            it.lap_time_secs
                .map_or_else(String::new, |t| format!(" in {t:.1} s")),
            if it.crashes > 0 {
                format!(", {} crashed", it.crashes)
            } else {
                String::new()
            },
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
            .on_hover_text(format!(
                "Learn for {} more iterations",
                run.iterations_per_run()
            ))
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
        let line_lap = run
            .line_reference
            .as_ref()
            .and_then(|e| e.metrics().lap_time_secs);
        ui.label(format!(
            "Trained lap {}, pure pursuit {}{}.",
            lap(lesson.trained_lap_secs),
            lap(lesson.reference_lap_secs),
            line_lap.map_or_else(String::new, |t| format!(", the racing line {t:.1} s"))
        ));
        for warning in &lesson.warnings {
            ui.colored_label(ui.visuals().warn_fg_color, warning);
        }
        if let Some(slower) = &lesson.racing_line {
            ui.colored_label(ui.visuals().warn_fg_color, slower.sentence());
        }
        ui.label(
            egui::RichText::new(
                "Pure pursuit's line is the dashed magenta line on the track; speeds below.",
            )
            .small(),
        );
        speed_plot(ui, run);
        if let Some((term, share)) = lesson.top_term {
            ui.label(format!(
                "The reward pays for this mostly through {} ({:.0} % of what it paid).",
                term.label(),
                share * 100.0
            ));
        }
    }
}

/// The trained policy's speed profile against pure pursuit's.
fn speed_plot(ui: &mut egui::Ui, run: &TrainingRun) {
    let dark_mode = ui.visuals().dark_mode;
    Plot::new("lesson_speed")
        .height(90.0)
        .legend(Legend::default())
        .x_axis_label("progress %")
        .y_axis_label("speed m/s")
        .allow_scroll(false)
        .show(ui, |plot| {
            plot.line(Line::new(
                "trained",
                PlotPoints::from(run.trained_speed.clone()),
            ));
            plot.line(
                Line::new(
                    "pure pursuit",
                    PlotPoints::from(run.reference_speed.clone()),
                )
                .color(crate::app::canvas::track_view::reference_colour(dark_mode)),
            );
        });
}
