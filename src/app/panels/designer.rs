//! The reward designer: the preset picker, every component with its switch, modes and
//! parameters (sliders with typed entry, each tooltip giving the formula, the units and the
//! range), the driver, and the live episode's statistics.

use crate::app::command::Command;
use crate::app::panels::PanelContext;
use crate::app::state::State;
use crate::raceline::LineMethod;
use crate::reward::design::{
    CurveWeightingMode, EpsilonMode, GammaMode, HeadingShape, Knob, LineDistanceShape,
    OffTrackCondition, ProgressUnits, SegmentMode, SpeedScale, VelocityShape, knobs,
};
use crate::reward::presets;
use crate::reward::{Design, Term};

/// The reward section: Undo and Redo, what pays the car, and the design's controls.
pub fn show(ui: &mut egui::Ui, cx: &PanelContext<'_>, commands: &mut Vec<Command>) {
    let (state, undo) = (cx.state, cx.undo);
    ui.horizontal(|ui| {
        ui.heading("Reward");
        if ui
            .add_enabled(undo.can_undo, egui::Button::new("Undo").small())
            .on_hover_text("Undo the last design change (Ctrl+Z)")
            .clicked()
        {
            commands.push(Command::Undo);
        }
        if ui
            .add_enabled(undo.can_redo, egui::Button::new("Redo").small())
            .on_hover_text("Redo (Ctrl+Shift+Z or Ctrl+Y)")
            .clicked()
        {
            commands.push(Command::Redo);
        }
    });
    reward_source(ui, state, commands);
    if state.use_python {
        ui.label(format!(
            "The car is paid by {} (the Python panel). The design is kept for when you switch \
             back.",
            state
                .python
                .as_ref()
                .map_or("the Python file", |p| p.short_name())
        ));
    } else {
        preset_picker(ui, state, commands);
        let mut d = state.design.clone();
        design_controls(ui, &mut d);
        if d != state.design {
            commands.push(Command::SetDesign {
                design: Box::new(d),
                gesture: ui.input(|i| i.pointer.any_down()),
            });
        }
    }
}

/// Which reward pays the car: the design, or the user's own Python file.
fn reward_source(ui: &mut egui::Ui, state: &State, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        ui.label("Paid by:");
        if ui
            .radio(!state.use_python, "the design")
            .on_hover_text("The components below, with their sliders")
            .clicked()
        {
            commands.push(Command::UsePython(false));
        }
        let python = state
            .python
            .as_ref()
            .map_or("a Python file", |p| p.short_name());
        if ui
            .radio(state.use_python, python)
            .on_hover_text(
                "Your own reward_function.py, run by CPython: open or drop a .py file, or \
                 start from the AWS centre-line sample and edit it",
            )
            .clicked()
        {
            commands.push(Command::UsePython(true));
        }
        if crate::app::io::files::FileInbox::HAS_OPEN_DIALOG
            && ui
                .small_button("Open .py…")
                .on_hover_text("Pick a reward_function.py (or drop one on the window)")
                .clicked()
        {
            commands.push(Command::OpenFile);
        }
    });
}

/// Ctrl+Z, Ctrl+Shift+Z and Ctrl+Y, unless a text field has the keyboard (it has its own undo).
pub fn undo_shortcuts(ctx: &egui::Context, editing_track: bool, commands: &mut Vec<Command>) {
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    let redo_y = egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Y);
    let redo_z = egui::KeyboardShortcut::new(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    let undo = egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Z);
    ctx.input_mut(|i| {
        // The longer shortcut first: Ctrl+Shift+Z also matches Ctrl+Z's keys.
        if i.consume_shortcut(&redo_z) || i.consume_shortcut(&redo_y) {
            commands.push(if editing_track {
                Command::RedoDrawing
            } else {
                Command::Redo
            });
        } else if i.consume_shortcut(&undo) {
            commands.push(if editing_track {
                Command::UndoDrawing
            } else {
                Command::Undo
            });
        }
    });
}

fn preset_picker(ui: &mut egui::Ui, state: &State, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        egui::ComboBox::from_label("Preset")
            .selected_text(state.design_origin.label())
            .show_ui(ui, |ui| {
                for preset in presets::PRESETS {
                    if ui
                        .selectable_label(
                            state.design_origin.preset() == Some(preset.name),
                            preset.name,
                        )
                        .on_hover_text(preset.summary)
                        .clicked()
                    {
                        commands.push(Command::SelectPreset(preset.name.to_owned()));
                    }
                }
            });
        if let Some(name) = state.design_origin.preset()
            && ui
                .button("Reset to preset")
                .on_hover_text("Discard the changes made since the preset was picked")
                .clicked()
        {
            commands.push(Command::SelectPreset(name.to_owned()));
        }
    });
    if ui
        .button("Save design")
        .on_hover_text(
            "The design as JSON (version 1): drop it on the window to load it again, or use it \
             with `reward-studio score/simulate/export --design FILE`",
        )
        .clicked()
    {
        let stem: String = state
            .design
            .name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let stem = if stem.is_empty() {
            "design".to_owned()
        } else {
            stem
        };
        commands.push(Command::Download {
            file: format!("{stem}.design.json"),
            text: state.design.to_json(),
        });
    }
}

/// A slider for knob `k`, with the formula, units and range in its tooltip.
fn knob(ui: &mut egui::Ui, d: &mut Design, k: &Knob) {
    let mut value = (k.get)(d);
    let unit = if k.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", k.unit)
    };
    let mut slider = egui::Slider::new(&mut value, k.min..=k.max)
        .text(k.label)
        .suffix(unit.clone())
        .clamping(egui::SliderClamping::Always);
    if k.integer {
        slider = slider.integer();
    }
    if k.logarithmic {
        slider = slider.logarithmic(true);
    }
    let tooltip = format!(
        "{}\n\nunits: {}\nrange: {} to {}\nfield: {}",
        k.formula,
        if k.unit.is_empty() { "none" } else { k.unit },
        k.min,
        k.max,
        k.path
    );
    if ui.add(slider).on_hover_text(tooltip).changed() && value.is_finite() {
        (k.set)(d, value.clamp(k.min, k.max));
    }
}

/// A combo box over a mode.
fn choice<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut T,
    options: &[(T, &str)],
) {
    let selected = options
        .iter()
        .find(|(v, _)| v == value)
        .map_or("?", |(_, name)| *name);
    egui::ComboBox::from_label(label)
        .selected_text(selected)
        .show_ui(ui, |ui| {
            for (option, name) in options {
                ui.selectable_value(value, *option, *name);
            }
        });
}

/// A collapsible component with its on/off switch in the header row: `switch` finds the
/// on/off field, `body` draws the settings.
fn component(
    ui: &mut egui::Ui,
    d: &mut Design,
    title: &str,
    switch: impl Fn(&mut Design) -> &mut bool,
    formula: &str,
    body: impl FnOnce(&mut egui::Ui, &mut Design),
) {
    let mut enabled = *switch(d);
    ui.horizontal(|ui| {
        ui.checkbox(&mut enabled, format!("{title} on"))
            .on_hover_text(formula);
    });
    egui::CollapsingHeader::new(format!("{title} settings"))
        .id_salt(title)
        .default_open(enabled)
        .show(ui, |ui| {
            ui.label(egui::RichText::new(formula).small().weak());
            body(ui, d);
        });
    *switch(d) = enabled;
}

/// A term's [`component`]: its one label and its formula (`Term::label`, `Term::formula`).
fn term_component(
    ui: &mut egui::Ui,
    d: &mut Design,
    term: Term,
    body: impl FnOnce(&mut egui::Ui, &mut Design),
) {
    component(
        ui,
        d,
        term.label(),
        move |d| d.enabled_mut(term),
        term.formula(),
        body,
    );
}

fn design_controls(ui: &mut egui::Ui, d: &mut Design) {
    knob(ui, d, &knobs::CURVATURE_WINDOW);
    knob(ui, d, &knobs::BASE_REWARD);
    term_component(ui, d, Term::Progress, progress_controls);
    term_component(ui, d, Term::Velocity, velocity_controls);
    term_component(ui, d, Term::Steering, steering_controls);
    segment_controls(ui, d);
    term_component(ui, d, Term::Centerline, |ui, d| {
        knob(ui, d, &knobs::CENTERLINE_WEIGHT)
    });
    term_component(ui, d, Term::Borders, |ui, d| {
        knob(ui, d, &knobs::BORDERS_WEIGHT);
        knob(ui, d, &knobs::BORDERS_MARGIN_M);
    });
    term_component(ui, d, Term::Heading, heading_controls);
    term_component(ui, d, Term::StepCost, |ui, d| {
        knob(ui, d, &knobs::STEP_COST_COST)
    });
    racing_line_controls(ui, d);
    term_component(ui, d, Term::ObjectClearance, |ui, d| {
        ui.label(
            egui::RichText::new(
                "Object avoidance and head-to-bot: 0 with no box or bot car in the car's path, \
                 toward −1 as it closes on one in line with it. The keys are read as the \
                 simulator defines them (objects_distance is a position along the track).",
            )
            .small()
            .weak(),
        );
        knob(ui, d, &knobs::OBJECT_CLEARANCE_WEIGHT);
        knob(ui, d, &knobs::OBJECT_CLEARANCE_AHEAD_M);
        knob(ui, d, &knobs::OBJECT_CLEARANCE_BEHIND_M);
        knob(ui, d, &knobs::OBJECT_CLEARANCE_CLEAR_M);
    });
    term_component(ui, d, Term::SampleAvoid, |ui, d| {
        ui.label(
            egui::RichText::new(
                "The AWS object-avoidance sample's term, kept as it is written so that its \
                 reward can be previewed as DeepRacer pays it: it takes objects_distance for the \
                 gap to the next object, but that is the object's place along the track, so \
                 it only fires near the start line. Object clearance measures the gap.",
            )
            .small()
            .weak(),
        );
        knob(ui, d, &knobs::SAMPLE_AVOID_WEIGHT);
    });
    component(
        ui,
        d,
        "Zig-zag rule",
        |d| &mut d.zigzag.enabled,
        "above the threshold: R ← R − (1 − f)·|R|",
        |ui, d| {
            knob(ui, d, &knobs::ZIGZAG_THRESHOLD_DEG);
            knob(ui, d, &knobs::ZIGZAG_FACTOR);
        },
    );
    component(
        ui,
        d,
        "Off-track rule",
        |d| &mut d.offtrack.enabled,
        "off track, R is replaced by a floor",
        |ui, d| {
            choice(
                ui,
                "Off track when",
                &mut d.offtrack.condition,
                &[
                    (OffTrackCondition::Offtrack, "all four wheels are off"),
                    (OffTrackCondition::AnyWheelOff, "any wheel is off"),
                ],
            );
            knob(ui, d, &knobs::OFFTRACK_REWARD);
        },
    );
}

fn progress_controls(ui: &mut egui::Ui, d: &mut Design) {
    knob(ui, d, &knobs::PROGRESS_WEIGHT);
    choice(
        ui,
        "Progress units",
        &mut d.progress.units,
        &[
            (ProgressUnits::Metres, "metres along the centre line"),
            (ProgressUnits::Percent, "per cent (the paper)"),
        ],
    );
    choice(
        ui,
        "ε mode",
        &mut d.progress.epsilon.mode,
        &[
            (EpsilonMode::Zero, "zero (unregularised)"),
            (EpsilonMode::Fixed, "fixed"),
            (EpsilonMode::Adaptive, "adaptive: α·mean(ΔL)"),
            (EpsilonMode::Decaying, "time-decaying: ε0·e^(−βt)"),
            (EpsilonMode::Curvature, "curvature-aware: ε0·(1 + gκ)"),
        ],
    );
    match d.progress.epsilon.mode {
        EpsilonMode::Zero => {
            ui.label("ε = 0; a step with ΔL = 0 scores 0.");
        }
        EpsilonMode::Fixed => knob(ui, d, &knobs::PROGRESS_EPSILON_FIXED_M),
        EpsilonMode::Adaptive => {
            knob(ui, d, &knobs::PROGRESS_EPSILON_ALPHA);
            knob(ui, d, &knobs::PROGRESS_EPSILON_WINDOW);
        }
        EpsilonMode::Decaying => {
            knob(ui, d, &knobs::PROGRESS_EPSILON_EPSILON0_M);
            knob(ui, d, &knobs::PROGRESS_EPSILON_BETA);
        }
        EpsilonMode::Curvature => {
            knob(ui, d, &knobs::PROGRESS_EPSILON_EPSILON0_M);
            knob(ui, d, &knobs::PROGRESS_EPSILON_GAIN_M);
        }
    }
}

fn velocity_controls(ui: &mut egui::Ui, d: &mut Design) {
    knob(ui, d, &knobs::VELOCITY_WEIGHT);
    choice(
        ui,
        "Velocity shape",
        &mut d.velocity.shape,
        &[
            (VelocityShape::Exponential, "exponential"),
            (VelocityShape::Quadratic, "quadratic: max(0, 1 − α·e²)"),
        ],
    );
    knob(ui, d, &knobs::VELOCITY_ALPHA);
    knob(ui, d, &knobs::VELOCITY_TARGET_MPS);
}

fn steering_controls(ui: &mut egui::Ui, d: &mut Design) {
    knob(ui, d, &knobs::STEERING_WEIGHT);
    knob(ui, d, &knobs::STEERING_K_PER_DEG);
    choice(
        ui,
        "w_curve",
        &mut d.steering.curve_weighting,
        &[
            (CurveWeightingMode::None, "none (unweighted)"),
            (CurveWeightingMode::Linear, "min(γ·κ, 1)"),
            (CurveWeightingMode::Ratio, "κ / (κ + γ)"),
        ],
    );
    if d.steering.curve_weighting != CurveWeightingMode::None {
        choice(
            ui,
            "γ mode",
            &mut d.steering.gamma.mode,
            &[
                (GammaMode::Fixed, "fixed"),
                (GammaMode::AdaptiveTrack, "α·mean(κ) over the track"),
                (GammaMode::AdaptiveWindow, "α·mean(κ) around the car"),
            ],
        );
        match d.steering.gamma.mode {
            GammaMode::Fixed => knob(ui, d, &knobs::STEERING_GAMMA_VALUE),
            GammaMode::AdaptiveTrack => knob(ui, d, &knobs::STEERING_GAMMA_ALPHA),
            GammaMode::AdaptiveWindow => {
                knob(ui, d, &knobs::STEERING_GAMMA_ALPHA);
                knob(ui, d, &knobs::STEERING_GAMMA_HALF_WINDOW);
            }
        }
    }
    choice(
        ui,
        "v_scale",
        &mut d.steering.speed_scale,
        &[
            (SpeedScale::One, "1"),
            (SpeedScale::Proportional, "v / v_ref"),
        ],
    );
    if d.steering.speed_scale == SpeedScale::Proportional {
        knob(ui, d, &knobs::STEERING_REFERENCE_SPEED_MPS);
    }
    ui.checkbox(&mut d.steering.relax_near_objects, "Relax near objects")
        .on_hover_text(
            "The paper's path-aware adjustment: w_curve ← max(w_curve, near), near = 1 alongside \
         a box or bot car and 1 − g/ahead at g metres ahead along the centre line (the object \
         clearance's look-ahead), so swerving round an object costs what steering into a \
         curve costs.",
        );
}

fn segment_controls(ui: &mut egui::Ui, d: &mut Design) {
    egui::CollapsingHeader::new("Segment weights")
        .default_open(d.segments.mode != SegmentMode::Off)
        .show(ui, |ui| {
            ui.label(
                egui::RichText::new("The paper's weights differ on straights and in curves")
                    .small()
                    .weak(),
            );
            choice(
                ui,
                "Segments",
                &mut d.segments.mode,
                &[
                    (SegmentMode::Off, "off"),
                    (SegmentMode::Threshold, "curve where κ ≥ κ_c"),
                    (SegmentMode::Blend, "blend by w_curve"),
                ],
            );
            if d.segments.mode == SegmentMode::Off {
                return;
            }
            if d.segments.mode == SegmentMode::Threshold {
                knob(ui, d, &knobs::SEGMENTS_THRESHOLD_PER_M);
            }
            for k in [
                &knobs::SEGMENTS_STRAIGHT_PROGRESS,
                &knobs::SEGMENTS_STRAIGHT_STEERING,
                &knobs::SEGMENTS_STRAIGHT_VELOCITY,
                &knobs::SEGMENTS_CURVE_PROGRESS,
                &knobs::SEGMENTS_CURVE_STEERING,
                &knobs::SEGMENTS_CURVE_VELOCITY,
            ] {
                knob(ui, d, k);
            }
        });
}

fn heading_controls(ui: &mut egui::Ui, d: &mut Design) {
    knob(ui, d, &knobs::HEADING_WEIGHT);
    choice(
        ui,
        "Heading shape",
        &mut d.heading.shape,
        &[
            (HeadingShape::Threshold, "threshold"),
            (HeadingShape::Cosine, "max(0, cos error)"),
        ],
    );
    if d.heading.shape == HeadingShape::Threshold {
        knob(ui, d, &knobs::HEADING_THRESHOLD_DEG);
        knob(ui, d, &knobs::HEADING_OUTSIDE_VALUE);
    }
}

/// The racing-line terms and the line they measure against (the track's, found as the
/// settings here say, shown by the track view's "Show racing line").
fn racing_line_controls(ui: &mut egui::Ui, d: &mut Design) {
    ui.separator();
    ui.label(egui::RichText::new("Racing-line terms").strong())
        .on_hover_text(
            "These terms measure the car against the track's racing line: the fastest line \
             the calibrated car can drive, kept a margin from both borders, with a speed for \
             each point. The exported file embeds the line of the track in use.",
        );
    egui::CollapsingHeader::new("Line settings")
        .id_salt("line settings")
        .show(ui, |ui| {
            knob(ui, d, &knobs::LINE_MARGIN_M);
            choice(
                ui,
                "Line method",
                &mut d.line.method,
                &[
                    (LineMethod::MinTime, "minimum time"),
                    (LineMethod::MinCurvature, "minimum curvature"),
                    (LineMethod::K1999, "K1999"),
                ],
            );
            knob(ui, d, &knobs::LINE_GRIP_SHARE);
        });
    term_component(ui, d, Term::LineDistance, |ui, d| {
        knob(ui, d, &knobs::LINE_DISTANCE_WEIGHT);
        choice(
            ui,
            "Distance shape",
            &mut d.line_distance.shape,
            &[
                (LineDistanceShape::Gaussian, "gaussian: e^(−d²/(2w²))"),
                (LineDistanceShape::Linear, "linear: max(0, 1 − d/w)"),
                (LineDistanceShape::Band, "band: 1 within w"),
            ],
        );
        knob(ui, d, &knobs::LINE_DISTANCE_WIDTH_M);
        if d.line_distance.shape == LineDistanceShape::Band {
            knob(ui, d, &knobs::LINE_DISTANCE_OUTSIDE_VALUE);
        }
    });
    term_component(ui, d, Term::LineSpeed, |ui, d| {
        knob(ui, d, &knobs::LINE_SPEED_WEIGHT);
        choice(
            ui,
            "Line speed shape",
            &mut d.line_speed.shape,
            &[
                (VelocityShape::Exponential, "exponential"),
                (VelocityShape::Quadratic, "quadratic: max(0, 1 − α·e²)"),
            ],
        );
        knob(ui, d, &knobs::LINE_SPEED_ALPHA);
    });
    term_component(ui, d, Term::LineHeading, |ui, d| {
        knob(ui, d, &knobs::LINE_HEADING_WEIGHT);
        knob(ui, d, &knobs::LINE_HEADING_LOOKAHEAD_M);
        choice(
            ui,
            "Line heading shape",
            &mut d.line_heading.shape,
            &[
                (HeadingShape::Cosine, "max(0, cos error)"),
                (HeadingShape::Threshold, "threshold"),
            ],
        );
        if d.line_heading.shape == HeadingShape::Threshold {
            knob(ui, d, &knobs::LINE_HEADING_THRESHOLD_DEG);
            knob(ui, d, &knobs::LINE_HEADING_OUTSIDE_VALUE);
        }
    });
    term_component(ui, d, Term::Pace, |ui, d| {
        knob(ui, d, &knobs::PACE_WEIGHT);
        knob(ui, d, &knobs::PACE_FAST_SHARE);
        knob(ui, d, &knobs::PACE_SLOW_SHARE);
        knob(ui, d, &knobs::PACE_MIN_PROGRESS_PCT);
        knob(ui, d, &knobs::PACE_FINISH_BONUS_PER_STEP);
    });
    ui.separator();
}
