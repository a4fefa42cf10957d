//! The Python panel: the user's own `reward_function.py` in a code editor (line numbers, the
//! export's colouring, the failing line marked), Apply, download, and what went wrong — the
//! exception, its line, the traceback, the step and that call's params — when the reward
//! stopped the run.

use crate::app::command::Command;
use crate::app::live::LivePython;
use crate::app::panels::export_panel::highlight_marked;
use crate::reward::{PythonSource, RewardFailure};
use crate::sim::Episode;

/// A starting point: the AWS sample that follows the centre line, as DeepRacer ships it.
pub const STARTER: &str = "def reward_function(params):
    '''
    Example of rewarding the agent to follow center line
    '''

    # Read input parameters
    track_width = params['track_width']
    distance_from_center = params['distance_from_center']

    # Calculate 3 markers that are at varying distances away from the center line
    marker_1 = 0.1 * track_width
    marker_2 = 0.25 * track_width
    marker_3 = 0.5 * track_width

    # Give higher reward if the car is closer to center line and vice versa
    if distance_from_center <= marker_1:
        reward = 1.0
    elif distance_from_center <= marker_2:
        reward = 0.5
    elif distance_from_center <= marker_3:
        reward = 0.1
    else:
        reward = 1e-3  # likely crashed/ close to off track

    return float(reward)
";

/// The editor's text between applies (not persisted: the applied file is, in the state), and
/// the validator's verdict and fix while they are asked for and shown.
#[derive(Clone, Debug, Default)]
pub struct CodeEditor {
    pub file_name: String,
    pub text: String,
    /// The applied source the text was last loaded from (a new one replaces the text).
    pub loaded_from: Option<PythonSource>,
    /// The validator's verdict on a text.
    pub verdict: Option<Verdict>,
    /// A check asked for: its flake8 and runtime-test jobs, and the text it checks.
    pub pending_check: Option<PendingCheck>,
    /// A fix asked for.
    pub pending_fix: Option<u64>,
    /// A fix to show as a diff until it is applied or dismissed.
    pub proposed_fix: Option<String>,
}

/// A check under way: the worker's jobs, and the text.
#[derive(Clone, Debug)]
pub struct PendingCheck {
    pub lint: u64,
    pub validate: u64,
    pub objects: u64,
    pub code: String,
    pub flake8: Option<Result<Vec<crate::python::LintProblem>, String>>,
    pub runtime: Option<Result<Vec<String>, String>>,
    pub object_keys: Option<Result<Vec<crate::python::ObjectFinding>, String>>,
}

/// The DeepRacer-on-AWS validator's verdict on a text: its static rules (here), flake8 with its
/// flags and its runtime tests on the track in use (in the Python worker).
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    pub code: String,
    pub rules: Vec<crate::export::rules::Violation>,
    /// flake8's problems, or why flake8 did not run.
    pub flake8: Result<Vec<crate::python::LintProblem>, String>,
    /// A line per runtime test (`pass: …`, `FAIL …`), or why they did not run.
    pub runtime: Result<Vec<String>, String>,
    /// The object-key checker's findings (warnings: the validator accepts such files), or why
    /// it did not run.
    pub object_keys: Result<Vec<crate::python::ObjectFinding>, String>,
}

impl Verdict {
    pub fn passes(&self) -> bool {
        self.rules.is_empty()
            && self.flake8.as_ref().is_ok_and(Vec::is_empty)
            && self
                .runtime
                .as_ref()
                .is_ok_and(|lines| !lines.iter().any(|l| l.starts_with("FAIL")))
    }

    /// The lines the verdict points at, for marking in the editor.
    fn lines(&self) -> Vec<u32> {
        let mut lines: Vec<u32> = self.rules.iter().map(|v| v.line as u32).collect();
        if let Ok(problems) = &self.flake8 {
            lines.extend(problems.iter().map(|p| p.line));
        }
        if let Ok(findings) = &self.object_keys {
            lines.extend(findings.iter().map(|f| f.line).filter(|line| *line > 0));
        }
        lines
    }
}

impl CodeEditor {
    /// Take the applied source's text when it changed (opened, dropped, from a link).
    pub fn follow(&mut self, applied: Option<&PythonSource>) {
        if let Some(source) = applied
            && self.loaded_from.as_ref() != Some(source)
        {
            self.file_name = source.file_name.clone();
            self.text = source.code.clone();
            self.loaded_from = Some(source.clone());
            // A verdict or a fix of another text no longer applies.
            self.verdict = None;
            self.proposed_fix = None;
        }
    }

    fn edited(&self) -> bool {
        self.loaded_from.as_ref().map(|s| s.code.as_str()) != Some(self.text.as_str())
    }

    pub fn source(&self) -> PythonSource {
        let name = if self.file_name.trim().is_empty() {
            "reward_function.py"
        } else {
            self.file_name.trim()
        };
        // A file from elsewhere stays so when edited: in the browser it keeps its own worker.
        let origin = self
            .loaded_from
            .as_ref()
            .map(|s| s.origin.clone())
            .unwrap_or_default();
        PythonSource {
            origin,
            ..PythonSource::new(name, self.text.clone())
        }
    }
}

/// The panel (shown while a Python file is the reward).
pub fn show(
    ui: &mut egui::Ui,
    python: Option<&LivePython>,
    episode: &Episode,
    editor: &mut CodeEditor,
    replaced: Option<&crate::app::code_offer::Replaced>,
    commands: &mut Vec<Command>,
) {
    ui.heading("Python reward");
    let whose = match editor.loaded_from.as_ref().map(|s| &s.origin) {
        Some(crate::reward::CodeOrigin::Foreign { from }) => format!("A file from {from}"),
        _ => "Your own reward_function.py".to_owned(),
    };
    ui.label(format!(
        "{whose}, run by CPython as a DeepRacer worker runs it: one module per run, \
         reward_function(params) once per step, its globals kept between calls."
    ));
    if let Some(replaced) = replaced {
        ui.horizontal(|ui| {
            ui.label(format!("You said yes to {}.", replaced.accepted));
            if ui
                .button(format!("Undo: back to {}", replaced.restores()))
                .on_hover_text("Stop running it and bring back what it replaced")
                .clicked()
            {
                commands.push(Command::UndoCodeOffer);
            }
        });
    }
    let failure = python
        .and_then(LivePython::load_failure)
        .or(episode.failure.as_ref());
    ui.horizontal(|ui| {
        let label = ui.label("File:");
        ui.add(egui::TextEdit::singleline(&mut editor.file_name).desired_width(180.0))
            .labelled_by(label.id);
        let apply = ui
            .add_enabled(editor.edited(), egui::Button::new("Apply"))
            .on_hover_text("Run the edited file: the live episode, training and plots follow it");
        if apply.clicked() {
            commands.push(Command::SetPython(editor.source()));
        }
        if ui
            .button("Download")
            .on_hover_text(crate::app::io::files::DOWNLOAD_HINT)
            .clicked()
        {
            let source = editor.source();
            commands.push(Command::Download {
                file: source.short_name().to_owned(),
                text: source.code,
            });
        }
        if ui
            .button("Use the design")
            .on_hover_text("Pay the car by the design's sliders again (the file is kept)")
            .clicked()
        {
            commands.push(Command::UsePython(false));
        }
    });
    status(ui, python, episode, failure);
    if let Some(failure) = failure {
        failure_box(ui, failure);
    }
    validator(ui, editor, commands);
    ui.separator();
    let mut marked: Vec<u32> = failure.and_then(|f| f.line).into_iter().collect();
    if let Some(verdict) = editor.verdict.as_ref().filter(|v| v.code == editor.text) {
        marked.extend(verdict.lines());
    }
    let label = ui.label("reward_function.py (edit, then Apply):");
    code_editor(ui, editor, &marked, label.id);
}

fn status(
    ui: &mut egui::Ui,
    python: Option<&LivePython>,
    episode: &Episode,
    failure: Option<&RewardFailure>,
) {
    if python.is_some_and(LivePython::is_scoring) {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("Scoring the episode…");
        });
    } else if failure.is_none() {
        let calls = episode.steps.iter().filter(|s| s.reward.is_some()).count();
        ui.label(format!(
            "{calls} calls, total reward {:.3}.",
            episode.total_reward()
        ));
    }
}

/// The validator's verdict and the fixer.
fn validator(ui: &mut egui::Ui, editor: &CodeEditor, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let busy = editor.pending_check.is_some() || editor.pending_fix.is_some();
        if ui
            .add_enabled(!busy, egui::Button::new("Check for the validator"))
            .on_hover_text(
                "What DeepRacer-on-AWS's validator says of this text: its static rules (size, \
                 forbidden words, the import allow-list, builtins), flake8 7.3.0 with its \
                 flags (--select=E,F --ignore=E5,E226,E261) and its five test inputs. Then the \
                 object-key checker: the uses of objects_distance, objects_heading, \
                 closest_objects and object_in_camera that the simulator's definitions make \
                 wrong (OBJECTS.md), and the file run at 2,061 positions of DeepRacer-on-AWS's \
                 default three boxes to find object terms that never fire",
            )
            .clicked()
        {
            commands.push(Command::CheckPython);
        }
        if ui
            .add_enabled(!busy, egui::Button::new("Fix for the validator"))
            .on_hover_text(
                "Rewrite what a tool can fix: unused imports and variables (autoflake), blank \
                 lines and whitespace (autopep8); the diff is shown before anything changes",
            )
            .clicked()
        {
            commands.push(Command::FixPython);
        }
        if busy {
            ui.spinner();
        }
    });
    let Some(verdict) = &editor.verdict else {
        return;
    };
    let error = ui.visuals().error_fg_color;
    if verdict.code != editor.text {
        ui.label(egui::RichText::new("The text changed since the check: check again.").weak());
    }
    if verdict.passes() {
        ui.label("The validator's static rules, flake8 and its runtime tests pass.");
    }
    let warn = ui.visuals().warn_fg_color;
    match &verdict.object_keys {
        Ok(findings) => {
            for finding in findings {
                ui.colored_label(warn, format!("object keys: {finding}"));
            }
        }
        Err(why) => {
            ui.colored_label(warn, format!("the object-key checker did not run: {why}"));
        }
    }
    for rule in &verdict.rules {
        ui.colored_label(error, format!("validator: {rule}"));
    }
    match &verdict.flake8 {
        Ok(problems) => {
            for problem in problems {
                ui.colored_label(error, format!("flake8: {problem}"));
            }
        }
        Err(why) => {
            ui.colored_label(error, format!("flake8 did not run: {why}"));
        }
    }
    match &verdict.runtime {
        Ok(lines) => {
            for line in lines.iter().filter(|l| l.starts_with("FAIL")) {
                ui.colored_label(error, format!("runtime test: {line}"));
            }
        }
        Err(why) => {
            ui.colored_label(error, format!("the runtime tests did not run: {why}"));
        }
    }
}

/// The fix as a diff, to apply or dismiss.
pub fn fix_window(ctx: &egui::Context, editor: &CodeEditor, commands: &mut Vec<Command>) {
    let Some(fixed) = &editor.proposed_fix else {
        return;
    };
    let changes: Vec<_> = crate::util::diff::diff_lines(&editor.text, fixed)
        .into_iter()
        .filter(|c| c.is_change())
        .collect();
    egui::Window::new("Fix for the validator")
        .collapsible(false)
        .default_width(520.0)
        .show(ctx, |ui| {
            ui.label(format!("{} line(s) change:", changes.len()));
            egui::ScrollArea::vertical()
                .max_height(360.0)
                .show(ui, |ui| {
                    for change in &changes {
                        let colour = if matches!(change, crate::util::diff::Change::Removed(..)) {
                            ui.visuals().error_fg_color
                        } else {
                            ui.visuals().hyperlink_color
                        };
                        ui.colored_label(colour, egui::RichText::new(change.unified()).monospace());
                    }
                });
            ui.horizontal(|ui| {
                if ui.button("Apply the fix").clicked() {
                    commands.push(Command::AcceptFix(true));
                }
                if ui.button("Cancel").clicked() {
                    commands.push(Command::AcceptFix(false));
                }
            });
        });
}

/// What stopped the run, as DeepRacer's job log would say it.
fn failure_box(ui: &mut egui::Ui, failure: &RewardFailure) {
    let error = ui.visuals().error_fg_color;
    egui::Frame::group(ui.style()).show(ui, |ui| {
        ui.colored_label(error, failure.to_string());
        ui.label(
            "DeepRacer fails the training job on this (nothing is clipped or turned into 0), \
             so the run stops here.",
        );
        if !failure.traceback.is_empty() {
            ui.label(egui::RichText::new(failure.traceback.trim_end()).monospace());
        }
        if !failure.output.is_empty() {
            egui::CollapsingHeader::new("What it printed").show(ui, |ui| {
                ui.label(egui::RichText::new(failure.output.trim_end()).monospace());
            });
        }
        if let Some(params) = &failure.params {
            egui::CollapsingHeader::new(format!("params of the call (steps = {})", params.steps))
                .show(ui, |ui| {
                    let text = serde_json::to_string_pretty(params).unwrap_or_default();
                    egui::ScrollArea::vertical()
                        .id_salt("failure_params")
                        .max_height(220.0)
                        .show(ui, |ui| ui.label(egui::RichText::new(text).monospace()));
                });
        }
    });
}

/// The editor: line numbers beside the coloured text, `marked` lines on red.
fn code_editor(ui: &mut egui::Ui, editor: &mut CodeEditor, marked: &[u32], label: egui::Id) {
    let dark = ui.visuals().dark_mode;
    // No wrapping: a line of code stays one row, beside its number (the area scrolls).
    let mut layouter = |ui: &egui::Ui, text: &dyn egui::TextBuffer, _wrap_width: f32| {
        let mut job = highlight_marked(text.as_str(), dark, marked);
        job.wrap.max_width = f32::INFINITY;
        ui.fonts_mut(|f| f.layout_job(job))
    };
    egui::ScrollArea::both()
        .id_salt("python_code")
        .auto_shrink([false, false])
        .show(ui, |ui| {
            ui.horizontal_top(|ui| {
                let lines = editor.text.lines().count().max(1);
                let numbers: String = (1..=lines).map(|n| format!("{n:>3}\n")).collect();
                ui.label(
                    egui::RichText::new(numbers.trim_end())
                        .font(egui::FontId::monospace(12.0))
                        .weak(),
                );
                ui.add(
                    egui::TextEdit::multiline(&mut editor.text)
                        .code_editor()
                        .desired_width(f32::INFINITY)
                        .desired_rows(30)
                        .lock_focus(true)
                        .layouter(&mut layouter),
                )
                .labelled_by(label);
            });
        });
}
