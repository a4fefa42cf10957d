//! Who drives the live episode (pure pursuit, greedy, a replayed log) and the action space it
//! drives with, with `model_metadata.json` save (load by dropping the file).

use crate::app::command::Command;
use crate::app::io::log_job::LoadedLog;
use crate::app::panels::PanelContext;
use crate::app::state::{ActionFitSettings, DriverKind, DriverSettings, SpeedPlanKind};
use crate::deepracer::action_fit::{COVER_SPEED_MPS, COVER_STEERING_DEG};
use crate::deepracer::action_space::{
    Action, ActionSpace, Interval, MAX_DISCRETE_ACTIONS, MIN_DISCRETE_ACTIONS, ModelMetadata,
};
use crate::deepracer::{MAX_SPEED_MPS, MAX_STEERING_DEG, MIN_SPEED_MPS};
use crate::drivers::racing_line::LineActions;
use crate::sim::{EpisodeSummary, Status};
/// The driver section: who drives, the trainer when it is the trained policy, and the action
/// space.
pub fn show(ui: &mut egui::Ui, cx: &PanelContext<'_>, commands: &mut Vec<Command>) {
    let state = cx.state;
    let mut driver = state.driver.clone();
    driver_controls(ui, &mut driver, cx.log, cx.loaded_policy);
    if driver != state.driver {
        commands.push(Command::SetDriver(driver));
    }
    if state.driver.kind == DriverKind::Trained {
        super::training::show(ui, cx.live.training.as_ref(), commands);
    }
    ui.add_space(4.0);
    egui::CollapsingHeader::new("Action space")
        .id_salt("action_space")
        .default_open(false)
        .show(ui, |ui| {
            let mut space = state.action_space.clone();
            let usage = cx.fitted().map(|fit| fit.usage.as_slice());
            action_space_editor(ui, &mut space, usage);
            if space != state.action_space {
                match space.validate() {
                    Ok(()) => commands.push(Command::SetActionSpace(space)),
                    Err(problem) => {
                        ui.colored_label(ui.visuals().error_fg_color, problem.to_string());
                    }
                }
            }
            metadata_button(ui, &state.action_space, commands);
            ui.separator();
            fit_controls(ui, &state.action_fit, commands);
            if let Some(fitted) = cx.fitted() {
                fit_report(ui, fitted);
            }
        });
}

/// Fit the action space to the racing line: how many actions (or continuous), the top speed.
fn fit_controls(ui: &mut egui::Ui, settings: &ActionFitSettings, commands: &mut Vec<Command>) {
    ui.label(egui::RichText::new("From the racing line").strong())
        .on_hover_text(
            "Drive the track's racing line once (pure pursuit at its speed profile, the \
             driver panel's corner grip share), then cluster the (steering, speed) commands \
             it sent: k-means into N actions, every step weighing the same, the top speed \
             straight ahead and the tightest turn each way always kept. The same as \
             `reward-studio action-space --from-raceline`.",
        );
    let mut next = settings.clone();
    ui.horizontal(|ui| {
        ui.selectable_value(&mut next.continuous, false, "Discrete fit")
            .on_hover_text("N actions, cluster centres rounded to 0.1° and 0.01 m/s");
        ui.selectable_value(&mut next.continuous, true, "Continuous fit")
            .on_hover_text(
                "The ranges holding every command: steering out to whole degrees, speed out \
                 to 0.1 m/s within the console's 0.5–4 m/s",
            );
    });
    if !next.continuous {
        ui.add(
            egui::Slider::new(
                &mut next.actions,
                MIN_DISCRETE_ACTIONS..=MAX_DISCRETE_ACTIONS,
            )
            .text("actions"),
        )
        .on_hover_text(
            "N, the number of discrete actions (the console allows 2–30). More actions follow \
             the line closer; each one more is one more output the policy must learn.",
        );
    }
    ui.add(
        egui::Slider::new(&mut next.top_speed_mps, 1.0..=MAX_SPEED_MPS)
            .text("top speed")
            .suffix(" m/s"),
    )
    .on_hover_text(
        "The fastest command the line may use, m/s (params speed); its slowest is \
         DeepRacer's 0.1 m/s. The line's speed profile: v ≤ √(a_max/|κ|) at half the grip, \
         under this top speed.",
    );
    if ui
        .button("Fit to the racing line")
        .on_hover_text("Replace the action space with the fitted one (undo: set it back by hand)")
        .clicked()
    {
        commands.push(Command::FitActionSpace(next));
    } else if next != *settings {
        commands.push(Command::SetActionFit(next));
    }
}

/// What the fit found: coverage, the lap within the fitted space against the free one, and
/// the share of the steps each action serves.
fn fit_report(ui: &mut egui::Ui, fitted: &LineActions) {
    let c = &fitted.coverage;
    ui.label(format!(
        "{:.0} % of the line's {} steps within {COVER_STEERING_DEG}° and {COVER_SPEED_MPS} m/s \
         of an action (mean error {:.1}°, {:.2} m/s).",
        100.0 * c.share(),
        c.commands,
        c.mean_steering_error_deg,
        c.mean_speed_error_mps
    ))
    .on_hover_text(
        "Coverage: each command of the lap against the action nearest it (steering over \
         60°, speed over 3.9 m/s, as the drivers choose)",
    );
    let lap = |summary: &EpisodeSummary| match summary.lap_time_secs() {
        Some(secs) => format!("{secs:.2} s"),
        None => format!(
            "{} at {:.0} %",
            summary.status.label(),
            summary.completion_pct
        ),
    };
    let text = format!(
        "Racing line within it: {} (free: {}).",
        lap(&fitted.fitted_lap),
        lap(&fitted.free_lap)
    );
    if fitted.fitted_lap.status == Status::LapComplete {
        ui.label(text);
    } else {
        ui.colored_label(ui.visuals().error_fg_color, text);
    }
}

/// Download the action space as `model_metadata.json`.
pub fn metadata_button(ui: &mut egui::Ui, space: &ActionSpace, commands: &mut Vec<Command>) {
    if ui
        .button("Download model_metadata.json")
        .on_hover_text(
            "The action space as DeepRacer's model_metadata.json (camera, shallow CNN, clipped \
             PPO). Drop a model_metadata.json on the window to load one.",
        )
        .clicked()
    {
        commands.push(Command::Download {
            file: "model_metadata.json".to_owned(),
            text: ModelMetadata::new(space.clone()).to_json(),
        });
    }
}

fn driver_controls(
    ui: &mut egui::Ui,
    driver: &mut DriverSettings,
    log: Option<&LoadedLog>,
    loaded_policy: Option<&str>,
) {
    driver_picker(ui, driver);
    match driver.kind {
        DriverKind::PurePursuit => pure_pursuit_controls(ui, driver),
        DriverKind::RacingLine => racing_line_controls(ui, driver),
        DriverKind::Greedy => greedy_controls(ui, driver),
        DriverKind::Trained => super::training::trainer_controls(ui, driver),
        DriverKind::LoadedPolicy => loaded_policy_note(ui, loaded_policy),
        DriverKind::Replay => replay_controls(ui, driver, log),
    }
}

/// Who drives: one button per driver, each with what it does.
fn driver_picker(ui: &mut egui::Ui, driver: &mut DriverSettings) {
    ui.horizontal_wrapped(|ui| {
        for (kind, label, hint) in [
            (
                DriverKind::PurePursuit,
                "Pure pursuit",
                "Follows the centre line: steers at a point ahead, speed from a plan",
            ),
            (
                DriverKind::RacingLine,
                "Racing line",
                "Pure pursuit on the racing line (the track view's overlay) at its speed \
                 profile: the reference lap a trained policy can be measured against",
            ),
            (
                DriverKind::Greedy,
                "Greedy",
                "Each step, the action with the highest reward over the next few steps: what \
                 the reward literally pays for",
            ),
            (
                DriverKind::Replay,
                "Replay log",
                "Drive exactly along a loaded simtrace CSV or log, re-scored with this design",
            ),
            (
                DriverKind::LoadedPolicy,
                "Policy file",
                "A reward-studio-policy JSON (from `reward-studio train` or the Trained \
                 driver's download), dropped on the window",
            ),
            (
                DriverKind::Trained,
                "Trained",
                "A policy learned from this design's reward alone (the cross-entropy method or \
                 PPO, a few milliseconds per frame), retrained on every change: what the reward \
                 teaches",
            ),
        ] {
            ui.selectable_value(&mut driver.kind, kind, label)
                .on_hover_text(hint);
        }
    });
}

/// Pure pursuit on the centre line: its look-ahead and its speed plan.
fn pure_pursuit_controls(ui: &mut egui::Ui, driver: &mut DriverSettings) {
    ui.add(
        egui::Slider::new(&mut driver.lookahead_m, 0.1..=2.0)
            .text("Look-ahead")
            .suffix(" m"),
    )
    .on_hover_text(
        "Pure pursuit steers at the centre-line point this far ahead of the rear axle: \
             δ = atan(2·L·sin α / look-ahead) (m)",
    );
    egui::ComboBox::from_label("Speed plan")
        .selected_text(match driver.speed_plan {
            SpeedPlanKind::Curvature => "From curvature",
            SpeedPlanKind::Constant => "Constant",
        })
        .show_ui(ui, |ui| {
            ui.selectable_value(
                &mut driver.speed_plan,
                SpeedPlanKind::Curvature,
                "From curvature",
            );
            ui.selectable_value(&mut driver.speed_plan, SpeedPlanKind::Constant, "Constant");
        });
    match driver.speed_plan {
        SpeedPlanKind::Curvature => {
            ui.add(
                egui::Slider::new(&mut driver.max_lateral_accel_mps2, 0.2..=6.0)
                    .text("Corner grip plan")
                    .suffix(" m/s²"),
            )
            .on_hover_text(
                "v = min(v_max, √(a_lat / κ_max)), κ_max the sharpest curvature of the \
                     next metre; v_max the action space's top speed (m/s²)",
            );
        }
        SpeedPlanKind::Constant => {
            ui.add(
                egui::Slider::new(
                    &mut driver.constant_speed_mps,
                    MIN_SPEED_MPS..=MAX_SPEED_MPS,
                )
                .text("Speed")
                .suffix(" m/s"),
            )
            .on_hover_text(
                "The commanded speed at every step, mapped onto the action space \
                     (nearest discrete action, or clipped to the range) (m/s)",
            );
        }
    }
}

/// The racing-line driver: its look-ahead and the share of the grip it corners at.
fn racing_line_controls(ui: &mut egui::Ui, driver: &mut DriverSettings) {
    ui.add(
        egui::Slider::new(&mut driver.racing_line_lookahead_m, 0.1..=1.5)
            .text("Look-ahead")
            .suffix(" m"),
    )
    .on_hover_text(
        "Steers at the racing-line point this far ahead of the rear axle: \
             δ = atan(2·L·sin α / look-ahead) (m)",
    );
    ui.add(
        egui::Slider::new(&mut driver.racing_line_grip_share, 0.2..=1.0)
            .text("Corner grip share")
            .fixed_decimals(2),
    )
    .on_hover_text(
        "Corners at this share of the car's grip: v ≤ √(share · a_max / |κ|), a_max = \
             2.3 m/s² fitted. The line's estimate uses all of it; with the car's 0.55 s \
             steering lag pure pursuit needs about half to stay on the road (share, 0–1)",
    );
}

/// The greedy driver's horizon.
fn greedy_controls(ui: &mut egui::Ui, driver: &mut DriverSettings) {
    ui.add(
        egui::Slider::new(&mut driver.greedy_horizon_steps, 1..=10)
            .text("Horizon")
            .suffix(" steps"),
    )
    .on_hover_text(
        "Each candidate action is held for this many steps and scored by the summed \
             reward; the best one is taken (11 × 3 grid on a continuous space)",
    );
}

/// Which policy file drives, or how to give one.
fn loaded_policy_note(ui: &mut egui::Ui, loaded_policy: Option<&str>) {
    match loaded_policy {
        Some(file) => {
            ui.label(format!("{file} drives (its own action head)."));
        }
        None => {
            ui.label(
                egui::RichText::new(
                    "Drop a policy .json on the window (pure pursuit drives until then).",
                )
                .small(),
            );
        }
    }
}

/// The replayed log and its episode, or how to give one.
fn replay_controls(ui: &mut egui::Ui, driver: &mut DriverSettings, log: Option<&LoadedLog>) {
    match log {
        None => {
            ui.label(
                egui::RichText::new(
                    "Drop a simtrace CSV or a robomaker log with SIM_TRACE_LOG lines on the \
                     window: its episodes are replayed exactly and re-scored with this design.",
                )
                .small(),
            );
        }
        Some(log) => {
            ui.label(format!(
                "{}: {} episodes, {} rows",
                log.file,
                log.episode_count(),
                log.rows().len()
            ));
            let selected = driver
                .replay_episode
                .min(log.episode_count().saturating_sub(1));
            egui::ComboBox::from_label("Log episode")
                .selected_text(log.episode_label(selected))
                .height(300.0)
                .show_ui(ui, |ui| {
                    for k in 0..log.episode_count() {
                        ui.selectable_value(&mut driver.replay_episode, k, log.episode_label(k));
                    }
                });
        }
    }
}

/// The space's kind and its values; `usage`: how many of the fitted lap's steps each discrete
/// action serves, when the space was fitted to the racing line.
fn action_space_editor(ui: &mut egui::Ui, space: &mut ActionSpace, usage: Option<&[usize]>) {
    let is_continuous = matches!(space, ActionSpace::Continuous { .. });
    ui.horizontal(|ui| {
        if ui
            .selectable_label(is_continuous, "Continuous")
            .on_hover_text("Speed and steering ranges; the policy picks any value inside")
            .clicked()
            && !is_continuous
        {
            *space = continuous_around(space);
        }
        if ui
            .selectable_label(!is_continuous, "Discrete")
            .on_hover_text("A list of 2–30 (steering, speed) actions")
            .clicked()
            && is_continuous
        {
            *space = ActionSpace::discrete_grid(
                max_abs_steering_deg(space),
                5,
                space.max_speed_mps(),
                2,
            );
        }
    });
    match space {
        ActionSpace::Continuous {
            speed_mps,
            steering_angle_deg,
        } => {
            egui::Grid::new("continuous_space")
                .num_columns(3)
                .show(ui, |ui| {
                    ui.label("Speed");
                    range_edit(
                        ui,
                        speed_mps,
                        "m/s",
                        (0.5, MAX_SPEED_MPS),
                        (0.1, MAX_SPEED_MPS),
                    );
                    ui.end_row();
                    ui.label("Steering");
                    range_edit(
                        ui,
                        steering_angle_deg,
                        "°",
                        (-MAX_STEERING_DEG, 0.0),
                        (0.0, MAX_STEERING_DEG),
                    );
                    ui.end_row();
                });
        }
        ActionSpace::Discrete { actions } => discrete_editor(ui, actions, usage),
    }
}

/// Low and high of a range, each within the console's limits for it.
fn range_edit(
    ui: &mut egui::Ui,
    range: &mut Interval,
    unit: &str,
    low_limits: (f64, f64),
    high_limits: (f64, f64),
) {
    bound_edit(
        ui,
        &mut range.low,
        unit,
        low_limits,
        "low",
        "the console's limits",
    );
    bound_edit(ui, &mut range.high, unit, high_limits, "high", "above low");
}

fn bound_edit(
    ui: &mut egui::Ui,
    value: &mut f64,
    unit: &str,
    (min, max): (f64, f64),
    name: &str,
    note: &str,
) {
    ui.add(
        egui::DragValue::new(value)
            .range(min..=max)
            .speed(0.05)
            .suffix(format!(" {unit}")),
    )
    .on_hover_text(format!("{name}: {min} to {max} {unit} ({note})"));
}

fn discrete_editor(ui: &mut egui::Ui, actions: &mut Vec<Action>, usage: Option<&[usize]>) {
    let mut remove = None;
    let can_remove = actions.len() > MIN_DISCRETE_ACTIONS;
    let usage = usage.filter(|u| u.len() == actions.len());
    let total_steps = usage.map_or(1, |u| u.iter().sum::<usize>().max(1)) as f64;
    egui::Grid::new("discrete_space")
        .num_columns(5)
        .striped(true)
        .show(ui, |ui| {
            ui.label("#");
            ui.label("Steering");
            ui.label("Speed");
            if usage.is_some() {
                ui.label("Steps").on_hover_text(
                    "The share of the racing line's lap each action is the nearest command to",
                );
            }
            ui.label("");
            ui.end_row();
            for (i, action) in actions.iter_mut().enumerate() {
                ui.label(i.to_string());
                ui.add(
                    egui::DragValue::new(&mut action.steering_angle_deg)
                        .range(-MAX_STEERING_DEG..=MAX_STEERING_DEG)
                        .speed(0.5)
                        .suffix("°"),
                )
                .on_hover_text("steering_angle, −30 to 30 degrees (+ = left)");
                ui.add(
                    egui::DragValue::new(&mut action.speed_mps)
                        .range(MIN_SPEED_MPS..=MAX_SPEED_MPS)
                        .speed(0.05)
                        .suffix(" m/s"),
                )
                .on_hover_text("speed, 0.1 to 4 m/s");
                if let Some(usage) = usage {
                    ui.label(format!("{:.0} %", 100.0 * usage[i] as f64 / total_steps));
                }
                if ui
                    .add_enabled(can_remove, egui::Button::new("Remove").small())
                    .on_hover_text(format!("Remove action {i}"))
                    .clicked()
                {
                    remove = Some(i);
                }
                ui.end_row();
            }
        });
    if let Some(i) = remove {
        actions.remove(i);
    }
    ui.horizontal(|ui| {
        if ui
            .add_enabled(
                actions.len() < MAX_DISCRETE_ACTIONS,
                egui::Button::new("Add action"),
            )
            .on_hover_text("Append a copy of the last action (at most 30)")
            .clicked()
            && let Some(last) = actions.last().copied()
        {
            actions.push(last);
        }
        for (label, n_steer, n_speed) in [("5 × 2 grid", 5, 2), ("7 × 3 grid", 7, 3)] {
            if ui
                .button(label)
                .on_hover_text(format!(
                    "The console's generator: {n_steer} angles evenly on ±max × speeds max·i/{n_speed}"
                ))
                .clicked()
            {
                let space = ActionSpace::Discrete {
                    actions: actions.clone(),
                };
                if let ActionSpace::Discrete { actions: grid } = ActionSpace::discrete_grid(
                    max_abs_steering_deg(&space).max(1.0),
                    n_steer,
                    space.max_speed_mps().max(MIN_SPEED_MPS),
                    n_speed,
                ) {
                    *actions = grid;
                }
            }
        }
    });
}

fn max_abs_steering_deg(space: &ActionSpace) -> f64 {
    match space {
        ActionSpace::Continuous {
            steering_angle_deg, ..
        } => steering_angle_deg
            .low
            .abs()
            .max(steering_angle_deg.high.abs()),
        ActionSpace::Discrete { actions } => actions
            .iter()
            .map(|a| a.steering_angle_deg.abs())
            .fold(0.0, f64::max),
    }
}

/// The continuous space spanning a discrete one's actions (within the console's limits).
fn continuous_around(space: &ActionSpace) -> ActionSpace {
    let ActionSpace::Discrete { actions } = space else {
        return space.clone();
    };
    let (lo_speed, hi_speed) = actions.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), a| {
        (lo.min(a.speed_mps), hi.max(a.speed_mps))
    });
    let low = lo_speed.clamp(0.5, MAX_SPEED_MPS - 0.1);
    let steer = max_abs_steering_deg(space).clamp(1.0, MAX_STEERING_DEG);
    ActionSpace::Continuous {
        speed_mps: Interval {
            low,
            high: hi_speed.clamp(low + 0.1, MAX_SPEED_MPS),
        },
        steering_angle_deg: Interval {
            low: -steer,
            high: steer,
        },
    }
}
