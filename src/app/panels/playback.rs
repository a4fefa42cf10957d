//! Playing the live episode back: play/pause, single steps, scrubbing, speed, keyboard
//! shortcuts and their help overlay.

use crate::app::command::Command;
use crate::deepracer::STEP_SECS;

/// Where playback is (not persisted: a reload starts at the end of the lap).
#[derive(Clone, Debug, PartialEq)]
pub struct Playback {
    pub step: usize,
    pub playing: bool,
    /// Simulated seconds per real second.
    pub speed: f64,
    /// Real time not yet turned into whole steps.
    carry_secs: f64,
    pub show_help: bool,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            step: usize::MAX,
            playing: false,
            speed: 1.0,
            carry_secs: 0.0,
            show_help: false,
        }
    }
}

pub const SPEEDS: [f64; 6] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0];

impl Playback {
    /// Keep the step inside an episode of `steps` steps (past the end means the end).
    pub fn clamp(&mut self, steps: usize) {
        self.step = self.step.min(steps.saturating_sub(1));
    }

    /// Advance by `dt_secs` of real time; stops at the last step.
    pub fn tick(&mut self, dt_secs: f64, steps: usize) {
        if !self.playing || steps == 0 {
            return;
        }
        self.carry_secs += dt_secs * self.speed;
        let whole = (self.carry_secs / STEP_SECS).floor();
        self.carry_secs -= whole * STEP_SECS;
        self.step = (self.step + whole as usize).min(steps - 1);
        if self.step + 1 >= steps {
            self.playing = false;
        }
    }

    pub fn apply(&mut self, command: &Command, steps: usize) {
        let last = steps.saturating_sub(1);
        match command {
            Command::Play(play) => {
                if *play && self.step >= last {
                    self.step = 0; // play from the start when at the end
                }
                self.playing = *play;
                self.carry_secs = 0.0;
            }
            Command::SeekStep(step) => {
                self.step = (*step).min(last);
                self.playing = false;
            }
            Command::StepBy(delta) => {
                self.playing = false;
                self.step = self
                    .step
                    .min(last)
                    .saturating_add_signed(*delta as isize)
                    .min(last);
            }
            Command::Restart => {
                self.step = 0;
                self.playing = true;
                self.carry_secs = 0.0;
            }
            Command::SetPlaybackSpeed(speed) => self.speed = *speed,
            Command::ToggleHelp => self.show_help = !self.show_help,
            _ => {}
        }
    }
}

/// The playback bar above the plots.
pub fn controls(ui: &mut egui::Ui, playback: &Playback, steps: usize, commands: &mut Vec<Command>) {
    let last = steps.saturating_sub(1);
    ui.horizontal(|ui| {
        let (label, play) = if playback.playing {
            ("Pause", false)
        } else {
            ("Play", true)
        };
        if ui.button(label).on_hover_text("Space").clicked() {
            commands.push(Command::Play(play));
        }
        if ui.button("Step back").on_hover_text("Left arrow").clicked() {
            commands.push(Command::StepBy(-1));
        }
        if ui.button("Step").on_hover_text("Right arrow").clicked() {
            commands.push(Command::StepBy(1));
        }
        if ui
            .button("Restart")
            .on_hover_text("R: play from the start")
            .clicked()
        {
            commands.push(Command::Restart);
        }
        let mut step = playback.step.min(last);
        let slider = egui::Slider::new(&mut step, 0..=last.max(1))
            .text("Playback step")
            .clamping(egui::SliderClamping::Always);
        if ui
            .add(slider)
            .on_hover_text("Scrub through the episode (steps of 1/15 s)")
            .changed()
        {
            commands.push(Command::SeekStep(step));
        }
        let mut speed = playback.speed;
        egui::ComboBox::from_label("Playback speed")
            .selected_text(format!("{speed}×"))
            .show_ui(ui, |ui| {
                for s in SPEEDS {
                    ui.selectable_value(&mut speed, s, format!("{s}×"));
                }
            });
        if speed != playback.speed {
            commands.push(Command::SetPlaybackSpeed(speed));
        }
        if ui
            .selectable_label(playback.show_help, "Keys")
            .on_hover_text("Keyboard shortcuts (F1)")
            .clicked()
        {
            commands.push(Command::ToggleHelp);
        }
    });
}

/// Keyboard shortcuts, unless a text field has the keyboard.
pub fn shortcuts(ctx: &egui::Context, playback: &Playback, commands: &mut Vec<Command>) {
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    ctx.input(|i| {
        if i.key_pressed(egui::Key::Space) {
            commands.push(Command::Play(!playback.playing));
        }
        if i.key_pressed(egui::Key::ArrowLeft) {
            commands.push(Command::StepBy(if i.modifiers.shift { -15 } else { -1 }));
        }
        if i.key_pressed(egui::Key::ArrowRight) {
            commands.push(Command::StepBy(if i.modifiers.shift { 15 } else { 1 }));
        }
        if i.key_pressed(egui::Key::R) {
            commands.push(Command::Restart);
        }
        if i.key_pressed(egui::Key::F1) {
            commands.push(Command::ToggleHelp);
        }
    });
}

/// The help overlay listing the shortcuts.
pub fn help_window(ctx: &egui::Context, playback: &Playback, commands: &mut Vec<Command>) {
    if !playback.show_help {
        return;
    }
    let mut open = true;
    egui::Window::new("Keyboard shortcuts")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts").num_columns(2).show(ui, |ui| {
                for (key, what) in [
                    ("Space", "play / pause"),
                    ("Left / Right", "one step back / forward"),
                    ("Shift + Left / Right", "one second back / forward"),
                    ("R", "restart from the first step"),
                    ("F1", "show / hide this help"),
                    ("Mouse wheel, drag", "zoom and pan the track"),
                    ("Double-click", "fit the track"),
                ] {
                    ui.label(egui::RichText::new(key).strong());
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
    if !open {
        commands.push(Command::ToggleHelp);
    }
}
