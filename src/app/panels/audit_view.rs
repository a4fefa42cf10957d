//! The reward audit's window: the verdict in words, a bar chart of each behaviour's discounted
//! return, the sortable table (each behaviour played with a click), and the landscape's
//! settings with the steering × speed grid at the spot last hovered on the track.

use egui::{Color32, Rect, Sense, Stroke, pos2, vec2};

use crate::analysis::audit::BehaviourScore;
use crate::app::canvas::track_view::reward_colour;
use crate::app::command::Command;
use crate::app::live::audit::{LiveAudit, PaidActions};
use crate::app::state::{LandscapeView, State};
use crate::deepracer::action_space::ActionSpace;

/// The table's columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Column {
    Name,
    Return,
    PerSecond,
    PerMetre,
    #[default]
    Discounted,
    Steps,
    Lap,
}

impl Column {
    const ALL: [Column; 7] = [
        Column::Name,
        Column::Return,
        Column::PerSecond,
        Column::PerMetre,
        Column::Discounted,
        Column::Steps,
        Column::Lap,
    ];

    fn label(self) -> &'static str {
        match self {
            Column::Name => "behaviour",
            Column::Return => "return",
            Column::PerSecond => "per s",
            Column::PerMetre => "per m",
            Column::Discounted => "discounted",
            Column::Steps => "steps",
            Column::Lap => "lap s",
        }
    }

    fn tooltip(self) -> &'static str {
        match self {
            Column::Name => "The behaviour, driven by the simulator from the start line",
            Column::Return => "Σ r: the episode's return (the reward of every called step)",
            Column::PerSecond => "Σ r / (calls × 1/15 s): the return per second driven",
            Column::PerMetre => "Σ r / metres driven (0 when the car did not move)",
            Column::Discounted => {
                "G₀ = Σ γᵏ·r_k with γ = 0.999 (the console's discount factor): what PPO \
                 maximises, and what the behaviours are ranked by"
            }
            Column::Steps => "Steps of the episode, PREPARE included",
            Column::Lap => "Lap time (s), or how the episode ended",
        }
    }
}

/// How the table is sorted (by the discounted return, highest first, to begin with).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sort {
    pub column: Column,
    pub descending: bool,
}

impl Default for Sort {
    fn default() -> Self {
        Self {
            column: Column::Discounted,
            descending: true,
        }
    }
}

/// The rows in the order `sort` asks for.
pub fn sorted(behaviours: &[BehaviourScore], sort: Sort) -> Vec<(usize, &BehaviourScore)> {
    let mut rows: Vec<(usize, &BehaviourScore)> = behaviours.iter().enumerate().collect();
    let lap = |b: &BehaviourScore| b.lap_time_s.unwrap_or(f64::INFINITY);
    rows.sort_by(|(_, a), (_, b)| {
        let order = match sort.column {
            Column::Name => a.name.cmp(&b.name),
            Column::Return => a.total.total_cmp(&b.total),
            Column::PerSecond => a.return_per_s.total_cmp(&b.return_per_s),
            Column::PerMetre => a.return_per_m.total_cmp(&b.return_per_m),
            Column::Discounted => a.discounted_return.total_cmp(&b.discounted_return),
            Column::Steps => a.steps.cmp(&b.steps),
            Column::Lap => lap(a).total_cmp(&lap(b)),
        };
        if sort.descending {
            order.reverse()
        } else {
            order
        }
    });
    rows
}

/// The audit window.
pub fn window(
    ctx: &egui::Context,
    audit: &LiveAudit,
    state: &State,
    sort: &mut Sort,
    commands: &mut Vec<Command>,
) {
    let mut open = true;
    egui::Window::new("Audit: what does the reward pay for?")
        .open(&mut open)
        .default_size([620.0, 700.0])
        .vscroll(true)
        .show(ctx, |ui| {
            let reward = state.reward();
            ui.label(
                egui::RichText::new(format!(
                    "Paid by {}. Each behaviour is driven on this track from the start line \
                     and paid by a fresh run of the reward; PPO prefers what pays the most \
                     discounted return.",
                    reward.name()
                ))
                .small()
                .weak(),
            );
            match audit.battery() {
                None => {
                    ui.horizontal(|ui| {
                        ui.spinner();
                        ui.label("Paying the behaviours…");
                    });
                }
                Some(Err(failure)) => failed(ui, failure),
                Some(Ok(paid)) => {
                    verdict(ui, &paid.audit);
                    ui.separator();
                    bar_chart(ui, &paid.audit.behaviours, &paid.audit.ranking);
                    ui.separator();
                    table(ui, &paid.audit.behaviours, sort, commands);
                    if let Some(ms) = audit.battery_ms() {
                        ui.label(
                            egui::RichText::new(format!("Paid in {ms:.0} ms."))
                                .small()
                                .weak(),
                        );
                    }
                }
            }
            ui.separator();
            landscape_settings(ui, &state.view.landscape, &state.action_space, commands);
            if state.view.landscape.shown {
                action_panel(ui, audit, &state.action_space);
            }
        });
    if !open {
        commands.push(Command::SetShowAudit(false));
    }
}

/// Why the reward could not pay, as the rest of the app says it (its line and call).
fn failed(ui: &mut egui::Ui, failure: &crate::reward::RewardFailure) {
    ui.colored_label(ui.visuals().error_fg_color, failure.to_string());
}

fn verdict(ui: &mut egui::Ui, audit: &crate::analysis::audit::Audit) {
    if audit.warnings.is_empty() {
        ui.label(
            "No trap found: it does not pay the crawl, standing still, weaving or running off \
             more than the laps.",
        );
    }
    for warning in &audit.warnings {
        ui.colored_label(ui.visuals().warn_fg_color, format!("Warning: {warning}."));
    }
    match audit.fast_lap_tau {
        Some(tau) => {
            let words = if tau < -0.3 {
                "faster laps pay more"
            } else if tau > 0.3 {
                "slower laps pay more"
            } else {
                "lap time hardly matters to it"
            };
            ui.label(format!(
                "Does it prefer fast laps? Kendall's τ between lap time and discounted \
                 return over the laps is {tau:+.2}: {words}."
            ))
            .on_hover_text(
                "τ-b over the behaviours that lapped: −1 when every faster lap pays more, +1 \
                 when every slower one does",
            );
        }
        None => {
            ui.label("Fewer than two behaviours lapped: no τ.");
        }
    }
}

/// A bar per behaviour, in ranking order, its length the discounted return.
fn bar_chart(ui: &mut egui::Ui, behaviours: &[BehaviourScore], ranking: &[String]) {
    let rows: Vec<&BehaviourScore> = ranking
        .iter()
        .filter_map(|name| behaviours.iter().find(|b| &b.name == name))
        .collect();
    let low = rows
        .iter()
        .map(|b| b.discounted_return)
        .fold(0.0_f64, f64::min);
    let high = rows
        .iter()
        .map(|b| b.discounted_return)
        .fold(0.0_f64, f64::max);
    let span = (high - low).max(1e-12);
    let text = ui.visuals().text_color();
    let row_height = 16.0;
    let width = ui.available_width().max(200.0);
    let (rect, _) =
        ui.allocate_exact_size(vec2(width, row_height * rows.len() as f32), Sense::hover());
    let painter = ui.painter_at(rect);
    let label_width = (width * 0.42).min(260.0);
    let bars = Rect::from_min_max(pos2(rect.left() + label_width, rect.top()), rect.max);
    let x_of = |v: f64| bars.left() + ((v - low) / span) as f32 * (bars.width() - 60.0);
    for (k, b) in rows.iter().enumerate() {
        let y = rect.top() + k as f32 * row_height;
        painter.text(
            pos2(rect.left(), y + row_height / 2.0),
            egui::Align2::LEFT_CENTER,
            &b.name,
            egui::FontId::proportional(11.0),
            text,
        );
        let (a, z) = (x_of(0.0), x_of(b.discounted_return));
        let colour = reward_colour((b.discounted_return - low) / span);
        painter.rect_filled(
            Rect::from_min_max(
                pos2(a.min(z), y + 2.0),
                pos2(a.max(z).max(a.min(z) + 1.0), y + row_height - 2.0),
            ),
            1.0,
            colour,
        );
        painter.text(
            pos2(a.max(z) + 4.0, y + row_height / 2.0),
            egui::Align2::LEFT_CENTER,
            format!("{:.1}", b.discounted_return),
            egui::FontId::proportional(11.0),
            text,
        );
    }
}

fn table(
    ui: &mut egui::Ui,
    behaviours: &[BehaviourScore],
    sort: &mut Sort,
    commands: &mut Vec<Command>,
) {
    egui::Grid::new("audit_table")
        .striped(true)
        .num_columns(Column::ALL.len() + 1)
        .show(ui, |ui| {
            for column in Column::ALL {
                let order = match (sort.column == column, sort.descending) {
                    (true, true) => {
                        "\nSorted by this column, highest first: click for lowest first."
                    }
                    (true, false) => {
                        "\nSorted by this column, lowest first: click for highest first."
                    }
                    (false, _) => "",
                };
                if ui
                    .selectable_label(sort.column == column, column.label())
                    .on_hover_text(format!("{}{order}", column.tooltip()))
                    .clicked()
                {
                    *sort = Sort {
                        column,
                        descending: sort.column != column || !sort.descending,
                    };
                }
            }
            ui.label("");
            ui.end_row();
            for (k, b) in sorted(behaviours, *sort) {
                ui.label(&b.name);
                for value in [b.total, b.return_per_s, b.return_per_m, b.discounted_return] {
                    ui.monospace(format!("{value:.3}"));
                }
                ui.monospace(b.steps.to_string());
                ui.monospace(
                    b.lap_time_s
                        .map_or_else(|| b.status.label().to_owned(), |t| format!("{t:.2}")),
                );
                if ui
                    .small_button("Watch")
                    .on_hover_text(
                        "Play this behaviour on the track, paid by the reward: the plots show \
                         its reward step by step",
                    )
                    .clicked()
                {
                    commands.push(Command::PlayBehaviour(k));
                }
                ui.end_row();
            }
        });
}

/// The speeds the landscape offers: a discrete space's own, or a continuous range's ends and
/// middle.
pub fn landscape_speeds(space: &ActionSpace) -> Vec<f64> {
    let mut speeds: Vec<f64> = match space {
        ActionSpace::Discrete { actions } => actions.iter().map(|a| a.speed_mps).collect(),
        ActionSpace::Continuous { .. } => {
            let (low, high) = (space.min_speed_mps(), space.max_speed_mps());
            vec![low, 0.5 * (low + high), high]
        }
    };
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    speeds
}

fn landscape_settings(
    ui: &mut egui::Ui,
    view: &LandscapeView,
    space: &ActionSpace,
    commands: &mut Vec<Command>,
) {
    let settings = view.settings(space);
    let mut changed = view.clone();
    ui.horizontal(|ui| {
        ui.checkbox(&mut changed.shown, "Landscape on the track")
            .on_hover_text(
                "What one step pays at each spot of the road: r(params) for the car's front \
                 point there, heading along the centre line plus the offset, at the speed \
                 chosen, steering straight, after one step at the same heading and speed (a \
                 fresh run per spot for a design; one run for a Python file, in one batch). \
                 Hover the track to see the steering × speed grid at a spot.",
            );
        egui::ComboBox::from_id_salt("landscape_speed")
            .selected_text(format!("{:.2} m/s", settings.speed_mps))
            .show_ui(ui, |ui| {
                for v in landscape_speeds(space) {
                    if ui
                        .selectable_label(settings.speed_mps == v, format!("{v:.2} m/s"))
                        .clicked()
                    {
                        changed.speed_mps = Some(v);
                    }
                }
            })
            .response
            .on_hover_text("The commanded speed of every spot (m/s), from the action space");
    });
    let mut heading = settings.heading_offset_deg;
    ui.add(
        egui::Slider::new(&mut heading, -45.0..=45.0)
            .text("heading offset")
            .suffix("°")
            .step_by(5.0),
    )
    .on_hover_text(
        "ψ − ψ_centre (degrees, + = to the left): the car's heading against the centre \
         line's direction at each spot",
    );
    changed.heading_offset_deg = heading;
    if changed != *view {
        commands.push(Command::SetLandscape(changed));
    }
}

/// The steering × speed grid at the hovered spot, the action space's actions marked.
fn action_panel(ui: &mut egui::Ui, audit: &LiveAudit, space: &ActionSpace) {
    match audit.actions() {
        None => {
            ui.label("Hover the track to see what the reward pays for each action there.");
        }
        Some(Err(failure)) => failed(ui, failure),
        Some(Ok(paid)) => action_grid(ui, paid, space),
    }
}

fn action_grid(ui: &mut egui::Ui, paid: &PaidActions, space: &ActionSpace) {
    let grid = &paid.grid;
    let (s_m, share) = paid.spot;
    ui.label(format!(
        "At {s_m:.2} m along the centre line, {:.0} % of the half width to the {}: the reward \
         against steering (across) and speed (up); circles are the action space's actions.",
        share.abs() * 100.0,
        if share >= 0.0 { "left" } else { "right" }
    ));
    let Some((low, high)) = crate::analysis::landscape::finite_range(&paid.values) else {
        return;
    };
    let span = (high - low).max(1e-12);
    let (nx, ny) = (grid.steerings_deg.len(), grid.speeds_mps.len());
    let size = vec2(ui.available_width().min(420.0), 180.0);
    let (rect, response) = ui.allocate_exact_size(size, Sense::hover());
    let painter = ui.painter_at(rect);
    let cell = vec2(rect.width() / nx as f32, rect.height() / ny as f32);
    for i in 0..ny {
        for j in 0..nx {
            let Some(v) = paid.values.get(i * nx + j) else {
                continue;
            };
            let min = pos2(
                rect.left() + j as f32 * cell.x,
                rect.bottom() - (i + 1) as f32 * cell.y,
            );
            painter.rect_filled(
                Rect::from_min_size(min, cell),
                0.0,
                reward_colour((v - low) / span),
            );
        }
    }
    let (steer_low, steer_high) = (
        grid.steerings_deg[0],
        grid.steerings_deg[nx - 1].max(grid.steerings_deg[0] + 1e-9),
    );
    let (speed_low, speed_high) = (space.min_speed_mps(), space.max_speed_mps());
    let to_screen = |steering: f64, speed: f64| {
        let x = (steering - steer_low) / (steer_high - steer_low);
        let y = if speed_high > speed_low {
            (speed - speed_low) / (speed_high - speed_low)
        } else {
            0.5
        };
        pos2(
            rect.left() + cell.x / 2.0 + x as f32 * (rect.width() - cell.x),
            rect.bottom() - cell.y / 2.0 - y as f32 * (rect.height() - cell.y),
        )
    };
    for action in &grid.actions {
        painter.circle_stroke(
            to_screen(action.steering_angle_deg, action.speed_mps),
            4.0,
            Stroke::new(1.5, Color32::WHITE),
        );
    }
    if let Some(pointer) = response.hover_pos() {
        let j = (((pointer.x - rect.left()) / cell.x) as usize).min(nx - 1);
        let i = (((rect.bottom() - pointer.y) / cell.y) as usize).min(ny - 1);
        if let Some(v) = paid.values.get(i * nx + j) {
            response.on_hover_text(format!(
                "steering {:+.0}°, {:.2} m/s: {v:.4}",
                grid.steerings_deg[j], grid.speeds_mps[i]
            ));
        }
    }
    ui.label(
        egui::RichText::new(format!(
            "steering {steer_low:+.0}° … {steer_high:+.0}°, speed {:.2} … {:.2} m/s; reward \
             {low:.3} (blue) … {high:.3} (green)",
            grid.speeds_mps[0],
            grid.speeds_mps[ny - 1]
        ))
        .small(),
    );
}
