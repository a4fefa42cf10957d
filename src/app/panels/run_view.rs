//! The run window: a loaded run's facts, its learning curves (logged and re-scored by the
//! design), its episodes by start and one by one (a click replays one), its evaluation's lap
//! times from both sources, and what each of its files was.

use egui_plot::{Legend, Line, Plot, PlotPoints};

use crate::analysis::run::{HeatLayer, RunAnalysis, iterations_csv, number_or_dash as cell};
use crate::app::command::Command;
use crate::app::io::log_job::LoadedLog;
use crate::app::state::DriverSettings;
use crate::deepracer::action_space::ActionSpace;
use crate::deepracer::run::Phase;
use crate::deepracer::run::track_match::MatchedBy;

/// What the window shows beside the run.
pub struct RunView<'a> {
    pub log: &'a LoadedLog,
    pub analysis: Option<&'a RunAnalysis>,
    /// The share analysed while an analysis is made.
    pub progress: Option<f32>,
    /// What re-scored the finished analysis: the design's name or the Python file's.
    pub rescored_by: Option<&'a str>,
    /// The track replayed on (the user may pick another than the one found): its id (a
    /// built-in's file stem) and its name.
    pub track_id: &'a str,
    pub track_name: &'a str,
    pub heatmap: Option<HeatLayer>,
    pub driver: &'a DriverSettings,
    /// The run against the preview's training of it.
    pub preview: PreviewView<'a>,
}

/// The preview's side: its comparison for this run, track and reward, its training under way
/// (seed, iterations done, iterations a seed), and why it stopped short.
pub struct PreviewView<'a> {
    pub comparison: Option<&'a crate::analysis::preview::PreviewComparison>,
    pub progress: Option<(u64, usize, usize)>,
    pub failure: Option<&'a str>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Tab {
    #[default]
    Curves,
    Starts,
    Episodes,
    Evaluation,
    Files,
}

pub fn window(ctx: &egui::Context, view: &RunView<'_>, commands: &mut Vec<Command>) {
    let mut open = true;
    // At the right, over the track view's far side: the left panel and most of the track stay
    // in sight.
    let screen = ctx.content_rect();
    egui::Window::new("Run")
        .open(&mut open)
        .default_size([600.0, (screen.height() - 120.0).clamp(300.0, 640.0)])
        .default_pos(egui::pos2((screen.right() - 620.0).max(0.0), 40.0))
        .resizable(true)
        .vscroll(true)
        .show(ctx, |ui| contents(ui, view, commands));
    if !open {
        commands.push(Command::SetShowRun(false));
    }
}

fn contents(ui: &mut egui::Ui, view: &RunView<'_>, commands: &mut Vec<Command>) {
    let run = &view.log.run;
    ui.label(egui::RichText::new(&view.log.file).strong());
    facts(ui, view, commands);
    if let Some(progress) = view.progress {
        ui.horizontal(|ui| {
            if ui
                .button("Stop")
                .on_hover_text("Stop analysing (a change of the design or track starts again)")
                .clicked()
            {
                commands.push(Command::CancelRunAnalysis);
            }
            ui.add(
                egui::ProgressBar::new(progress)
                    .show_percentage()
                    .text(format!("Analysing {} rows", run.rows.len())),
            );
        });
    }
    ui.horizontal(|ui| {
        let mut layer = view.heatmap;
        egui::ComboBox::from_label("Heatmap on the track")
            .selected_text(layer.map_or("Off", HeatLayer::label))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut layer, None, "Off");
                for l in HeatLayer::ALL {
                    ui.selectable_value(&mut layer, Some(l), l.label());
                }
            })
            .response
            .on_hover_text(
                "The training steps binned on a grid over the track: how many were in each \
                 cell, their mean reward (as logged, or as the design pays it), their mean \
                 commanded speed (m/s), or where episodes went off track",
            );
        if layer != view.heatmap {
            commands.push(Command::SetHeatmap(layer));
        }
    });
    let tab_id = ui.scope_id().with("run_tab");
    let mut tab: Tab = ui.data_mut(|d| d.get_temp(tab_id).unwrap_or_default());
    ui.horizontal(|ui| {
        for (t, label) in [
            (Tab::Curves, "Learning curves"),
            (Tab::Starts, "By start"),
            (Tab::Episodes, "Episodes"),
            (Tab::Evaluation, "Evaluation"),
            (Tab::Files, "Files"),
        ] {
            ui.selectable_value(&mut tab, t, label);
        }
    });
    ui.data_mut(|d| d.insert_temp(tab_id, tab));
    ui.separator();
    let Some(analysis) = view.analysis else {
        ui.label("Analysing…");
        return;
    };
    match tab {
        Tab::Curves => {
            curves(ui, analysis, view.rescored_by, commands);
            ui.separator();
            against_the_preview(ui, &view.preview, commands);
        }
        Tab::Starts => starts(ui, analysis),
        Tab::Episodes => episodes(ui, view, analysis, commands),
        Tab::Evaluation => evaluation(ui, analysis),
        Tab::Files => files(ui, view),
    }
}

fn facts(ui: &mut egui::Ui, view: &RunView<'_>, commands: &mut Vec<Command>) {
    let run = &view.log.run;
    let dash = |v: &Option<String>| v.clone().unwrap_or_else(|| "–".to_owned());
    egui::Grid::new("run_facts")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            ui.label("Track").on_hover_text(
                "Found by the logged track_len at the precision the log prints it; else among \
                 the tracks the world name names by how well the logged positions fit",
            );
            match &view.log.found {
                Some(found) => {
                    let how = match found.by {
                        MatchedBy::Length => "by its track_len".to_owned(),
                        MatchedBy::Positions => format!(
                            "by the logged positions, {:.0} % on the road",
                            100.0 * found.on_road_share
                        ),
                    };
                    let replayed = if found.entry.file_stem == view.track_id {
                        String::new()
                    } else {
                        format!("; replayed on {} (your pick)", view.track_name)
                    };
                    ui.label(format!("{} ({how}){replayed}", found.entry.display_name()));
                }
                None => {
                    ui.label(format!("none found; replayed on {}", view.track_name));
                }
            }
            ui.end_row();
            if let Some(note) = view.log.found.as_ref().and_then(|f| f.note()) {
                ui.label("Note");
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(format!("It was {note}."))
                            .color(ui.visuals().warn_fg_color),
                    )
                    .wrap(),
                );
                ui.end_row();
            }
            let facts = &run.facts;
            ui.label("World")
                .on_hover_text("WORLD_NAME, as the logs state it");
            ui.label(dash(&facts.world_name));
            ui.end_row();
            ui.label("Race type");
            ui.label(dash(&facts.race_type));
            ui.end_row();
            ui.label("On the track").on_hover_text(
                "The boxes and bots the simulator placed, read from its keys in the logs \
                 (NUMBER_OF_OBSTACLES, OBJECT_POSITIONS, NUMBER_OF_BOT_CARS, BOT_CAR_SPEED, \
                 IS_LANE_CHANGE…)",
            );
            ui.add(
                egui::Label::new(match facts.scenario() {
                    Ok(scenario) => scenario.summary(),
                    Err(e) => format!("unreadable: {e}"),
                })
                .wrap(),
            );
            if let Some(note) = view.analysis.and_then(|a| a.objects_note.as_deref()) {
                ui.end_row();
                ui.label("Replayed");
                ui.add(egui::Label::new(egui::RichText::new(note).small()).wrap());
            }
            ui.end_row();
            ui.label("Workers")
                .on_hover_text("Simulation workers whose steps the run holds");
            ui.label(run.workers.to_string());
            ui.end_row();
            ui.label("Started")
                .on_hover_text("The earliest date a file's name carries (UTC)");
            ui.label(dash(&facts.started));
            ui.end_row();
            ui.label("Algorithm");
            ui.label(dash(&facts.algorithm));
            ui.end_row();
            ui.label("Action space")
                .on_hover_text("Read from the logs or model_metadata.json; the app uses it");
            ui.label(
                facts
                    .action_space
                    .as_ref()
                    .map_or_else(|| "–".to_owned(), ActionSpace::summary),
            );
            ui.end_row();
            if !facts.hyperparameters.is_empty() {
                ui.label("Hyperparameters");
                let text: Vec<String> = facts
                    .hyperparameters
                    .iter()
                    .map(|(k, v)| format!("{k} {v}"))
                    .collect();
                ui.add(egui::Label::new(egui::RichText::new(text.join(", ")).small()).wrap());
                ui.end_row();
            }
            if let Some((path, code)) = &run.reward_function {
                ui.label("Reward")
                    .on_hover_text("The reward_function.py the run holds");
                let name = path.rsplit('/').next().unwrap_or(path);
                if ui
                    .button(format!("Re-score with its {name}…"))
                    .on_hover_text(
                        "Pay the car (and re-score the run) by the file the run was trained \
                         with: it is shown first, and runs only if you say yes",
                    )
                    .clicked()
                {
                    commands.push(Command::OfferPython(crate::reward::PythonSource::foreign(
                        name,
                        code.clone(),
                        &view.log.file,
                    )));
                }
                ui.end_row();
            }
            let count = |phase| run.episodes_of(phase).count();
            ui.label("Holds");
            ui.label(format!(
                "{} training episodes, {} evaluation trials; {} rows; {} malformed line(s) skipped",
                count(Phase::Training),
                count(Phase::Evaluation),
                run.rows.len(),
                run.skipped.len()
            ))
            .on_hover_text(skipped_text(view));
            ui.end_row();
        });
}

fn skipped_text(view: &RunView<'_>) -> String {
    let skipped = &view.log.run.skipped;
    if skipped.is_empty() {
        return "Every line was read".to_owned();
    }
    let mut text: Vec<String> = skipped
        .iter()
        .take(12)
        .map(|(file, line)| format!("{file}: {line}"))
        .collect();
    if skipped.len() > 12 {
        text.push(format!("… and {} more", skipped.len() - 12));
    }
    text.join("\n")
}

fn curves(
    ui: &mut egui::Ui,
    analysis: &RunAnalysis,
    rescored_by: Option<&str>,
    commands: &mut Vec<Command>,
) {
    if analysis.iterations.is_empty() {
        ui.label("No training iterations: the run holds evaluations only.");
        return;
    }
    let points = |f: &dyn Fn(&crate::analysis::run::IterationRow) -> Option<f64>| {
        PlotPoints::from_iter(
            analysis
                .iterations
                .iter()
                .filter_map(|r| Some([r.iteration as f64, f(r).filter(|v| v.is_finite())?])),
        )
    };
    ui.label("Progress and completion per iteration (%)")
        .on_hover_text(
            "Mean over the iteration's episodes of each episode's largest progress; the share \
             of its episodes that ended lap_complete",
        );
    Plot::new("run_progress")
        .height(150.0)
        .legend(Legend::default())
        .x_axis_label("iteration")
        .allow_scroll(false)
        .show(ui, |plot| {
            plot.line(Line::new(
                "Mean progress",
                points(&|r| Some(r.mean_progress)),
            ));
            plot.line(Line::new(
                "Completion",
                points(&|r| Some(100.0 * r.completion_rate)),
            ));
        });
    ui.label("Reward per episode, mean per iteration")
        .on_hover_text(
            "Logged: the sum of the reward column over the episode's rows. Re-scored: the sum of \
         what the reward in use (the design, or your Python file) pays on the same rows (their params rebuilt from the track and the \
         logged state), prepare rows left out",
        );
    Plot::new("run_reward")
        .height(150.0)
        .legend(Legend::default())
        .x_axis_label("iteration")
        .allow_scroll(false)
        .show(ui, |plot| {
            plot.line(Line::new("Logged", points(&|r| Some(r.mean_reward_logged))));
            if let Some(name) = rescored_by {
                let name = if name.trim().is_empty() {
                    "the design"
                } else {
                    name
                };
                plot.line(Line::new(
                    format!("Re-scored by {name}"),
                    points(&|r| r.mean_reward_rescored),
                ));
            }
        });
    if let Some(failure) = &analysis.reward_failure {
        ui.colored_label(
            ui.visuals().error_fg_color,
            format!("The reward failed, later episodes are not re-scored: {failure}"),
        );
    }
    let best: Vec<f64> = analysis
        .iterations
        .iter()
        .filter_map(|r| r.best_lap_secs)
        .collect();
    if !best.is_empty() {
        ui.label("Best lap per iteration (s)");
        Plot::new("run_laps")
            .height(120.0)
            .x_axis_label("iteration")
            .allow_scroll(false)
            .show(ui, |plot| {
                plot.line(Line::new("Best lap", points(&|r| r.best_lap_secs)));
                plot.line(Line::new("Mean lap", points(&|r| r.mean_lap_secs)));
            });
    }
    egui::CollapsingHeader::new("Table")
        .id_salt("run_iterations")
        .show(ui, |ui| iteration_table(ui, analysis));
    if ui
        .button("Download the table (CSV)")
        .on_hover_text("iterations.csv: the columns reward-studio analyze --csv writes")
        .clicked()
    {
        commands.push(Command::Download {
            file: "iterations.csv".to_owned(),
            text: iterations_csv(analysis),
        });
    }
}

fn iteration_table(ui: &mut egui::Ui, analysis: &RunAnalysis) {
    egui::Grid::new("run_iteration_table")
        .striped(true)
        .show(ui, |ui| {
            for h in [
                "Iteration",
                "Episodes",
                "Laps",
                "Crashes",
                "Progress",
                "Reward",
                "Re-scored",
                "Best lap",
                "Steps",
            ] {
                ui.strong(h);
            }
            ui.end_row();
            for r in &analysis.iterations {
                ui.label(r.iteration.to_string());
                ui.label(r.episodes.to_string());
                ui.label(r.laps_complete.to_string());
                ui.label(r.crashes.to_string());
                ui.label(format!("{:.1} %", r.mean_progress));
                ui.label(format!("{:.2}", r.mean_reward_logged));
                ui.label(cell(r.mean_reward_rescored, 2));
                ui.label(cell(r.best_lap_secs, 2));
                ui.label(r.steps.to_string());
                ui.end_row();
            }
        });
}

fn starts(ui: &mut egui::Ui, analysis: &RunAnalysis) {
    ui.label(
        egui::RichText::new(
            "Training episodes by where they started (% of the lap from the track file's \
             start line): where the policy struggles.",
        )
        .small(),
    );
    egui::Grid::new("run_starts").striped(true).show(ui, |ui| {
        for h in [
            "Start",
            "Episodes",
            "Laps",
            "Completion",
            "Progress",
            "Best lap",
        ] {
            ui.strong(h);
        }
        ui.end_row();
        for r in &analysis.starts {
            ui.label(format!("{:.0} %", r.start_pct));
            ui.label(r.episodes.to_string());
            ui.label(r.laps_complete.to_string());
            ui.label(format!("{:.0} %", 100.0 * r.completion_rate));
            ui.label(format!("{:.1} %", r.mean_progress));
            ui.label(cell(r.best_lap_secs, 2));
            ui.end_row();
        }
    });
}

fn episodes(
    ui: &mut egui::Ui,
    view: &RunView<'_>,
    analysis: &RunAnalysis,
    commands: &mut Vec<Command>,
) {
    ui.label(
        egui::RichText::new("Click an episode to replay it (re-scored by the design).").small(),
    );
    let row_height = ui.text_style_height(&egui::TextStyle::Monospace) + 4.0;
    let selected = view.driver.replay_episode;
    egui::ScrollArea::vertical()
        .id_salt("run_episodes")
        .max_height(320.0)
        .show_rows(ui, row_height, analysis.episodes.len(), |ui, range| {
            for e in &analysis.episodes[range] {
                let text = format!(
                    "{:>5} {:<4} it {:>3} ep {:>5} start {:>3.0} % {:>4} steps {:>5.1} % {:<12} lap {:>6} reward {:>7.2} / {:>7}",
                    e.index,
                    match e.phase {
                        Phase::Training => "",
                        Phase::Evaluation => "eval",
                    },
                    e.iteration.map_or("–".to_owned(), |i| i.to_string()),
                    e.episode,
                    e.start_pct,
                    e.steps,
                    e.progress,
                    e.status,
                    cell(e.lap_secs, 2),
                    e.reward_logged,
                    cell(e.reward_rescored, 2),
                );
                let label = egui::RichText::new(text).monospace();
                if ui
                    .selectable_label(e.index == selected, label)
                    .on_hover_text("Replay this episode (logged reward / re-scored)")
                    .clicked()
                {
                    commands.push(Command::SetDriver(DriverSettings {
                        kind: crate::app::state::DriverKind::Replay,
                        replay_episode: e.index,
                        ..view.driver.clone()
                    }));
                }
            }
        });
}

fn evaluation(ui: &mut egui::Ui, analysis: &RunAnalysis) {
    if analysis.evaluation.is_empty() {
        ui.label("The run holds no evaluation.");
        return;
    }
    ui.add(
        egui::Label::new(
            egui::RichText::new(
                "Lap times two ways: from the step timestamps (the trial's last row less its \
                 first: the rows do not hold both ends of the lap) and from the metrics file \
                 (the job's own clock). They differ by a step or so; deepracer-utils issue 49 \
                 discusses why.",
            )
            .small(),
        )
        .wrap(),
    );
    egui::Grid::new("run_evaluation")
        .striped(true)
        .show(ui, |ui| {
            for h in [
                "Trial",
                "Lap (steps)",
                "Lap (metrics)",
                "Status",
                "Progress",
                "Off track",
                "Resets",
            ] {
                ui.strong(h);
            }
            ui.end_row();
            let count = |v: Option<u64>| v.map_or_else(|| "–".to_owned(), |n| n.to_string());
            for r in &analysis.evaluation {
                ui.label(r.trial.to_string());
                ui.label(cell(r.lap_secs, 3));
                ui.label(cell(r.metrics_lap_secs, 3));
                ui.label(&r.status);
                ui.label(format!("{:.1} %", r.progress));
                ui.label(count(r.off_track_count));
                ui.label(count(r.reset_count));
                ui.end_row();
            }
        });
}

fn files(ui: &mut egui::Ui, view: &RunView<'_>) {
    egui::Grid::new("run_files").striped(true).show(ui, |ui| {
        for file in &view.log.run.files {
            ui.label(egui::RichText::new(&file.path).small());
            ui.label(egui::RichText::new(file.kind.to_string()).small());
            ui.end_row();
        }
    });
}

/// The run against the preview trained as it was: the mean progress of both per iteration, and
/// where they agree and part.
fn against_the_preview(ui: &mut egui::Ui, preview: &PreviewView<'_>, commands: &mut Vec<Command>) {
    ui.label(egui::RichText::new("Against the preview").strong());
    if let Some((seed, done, per_seed)) = preview.progress {
        ui.horizontal(|ui| {
            if ui.button("Stop").clicked() {
                commands.push(Command::CancelPreview);
            }
            let seeds = crate::app::live::preview::PREVIEW_SEEDS;
            let share = (seed as f32 * per_seed as f32 + done as f32)
                / (seeds as f32 * per_seed as f32).max(1.0);
            ui.add(egui::ProgressBar::new(share).text(format!(
                "Training the preview: seed {} of {seeds}, iteration {done} of {per_seed}",
                seed + 1
            )));
        });
        return;
    }
    if let Some(why) = preview.failure {
        ui.colored_label(ui.visuals().error_fg_color, why);
    }
    if ui
        .button("Train the preview as this run was trained")
        .on_hover_text(
            "PPO in the simulator with the run's action space, race and hyperparameters, paid \
             by the reward in use, for as many iterations as the run has (3 seeds); then its \
             exploring episodes beside the run's, iteration for iteration, and its lap beside \
             the evaluation's",
        )
        .clicked()
    {
        commands.push(Command::ComparePreview);
    }
    let Some(comparison) = preview.comparison else {
        return;
    };
    let real: PlotPoints = comparison
        .iterations
        .iter()
        .map(|i| [i.iteration as f64, i.real_progress_pct])
        .collect();
    let ours: PlotPoints = comparison
        .iterations
        .iter()
        .filter_map(|i| i.preview_progress_pct.map(|p| [i.iteration as f64, p]))
        .collect();
    Plot::new("run_against_preview")
        .height(150.0)
        .legend(Legend::default())
        .x_axis_label("iteration")
        .y_axis_label("mean progress %")
        .show(ui, |plot| {
            plot.line(Line::new("real", real));
            plot.line(Line::new("preview", ours));
        });
    for finding in &comparison.findings {
        ui.label(format!("- {finding}"));
    }
}
