//! Compare two rewards: A (pinned) against B (the live one) — designs or Python files in any
//! pairing — over the same trajectory or over each one's own, as a table of episode statistics
//! with differences and, between two designs, a list of the parameters that differ.

use crate::analysis::comparison::{changed_parameters, rows};
use crate::app::command::Command;
use crate::app::panels::PanelContext;
use crate::app::state::CompareMode;

/// The comparison section of the left panel.
pub fn section(ui: &mut egui::Ui, cx: &PanelContext<'_>, commands: &mut Vec<Command>) {
    let state = cx.state;
    let (pinned, live) = (state.reward_a(), &state.reward());
    let (mode, trail_by_difference) = (state.compare_mode, state.trail_by_difference);
    let episodes = cx
        .live
        .comparison
        .as_ref()
        .map(|c| (c.a(mode), &cx.live.episode));
    let pinned = pinned.as_ref();
    ui.horizontal(|ui| {
        if ui
            .button(if pinned.is_some() {
                "Re-pin as A"
            } else {
                "Pin as A"
            })
            .on_hover_text(
                "Keep the reward as it is now (the design, or the Python file in use) as A; \
                 every change from here on is B, compared with A step by step",
            )
            .clicked()
        {
            commands.push(Command::Pin(true));
        }
        if pinned.is_some() && ui.button("Unpin").on_hover_text("Stop comparing").clicked() {
            commands.push(Command::Pin(false));
        }
    });
    let (Some(reward_a), Some((a, b))) = (pinned, episodes) else {
        ui.label(
            egui::RichText::new("Pin the reward as A, then change it: the table shows B − A.")
                .weak(),
        );
        return;
    };
    ui.label(format!("A: {}, B: {}", reward_a.name(), live.name()));
    ui.horizontal(|ui| {
        let mut chosen = mode;
        ui.selectable_value(&mut chosen, CompareMode::SameTrajectory, "Same trajectory")
            .on_hover_text("A scores the trajectory B's driver drove: only the rewards differ");
        ui.selectable_value(
            &mut chosen,
            CompareMode::OwnTrajectories,
            "Own trajectories",
        )
        .on_hover_text(
            "A's driver drives under A's reward (the trained policy as it was when A was \
                 pinned; greedy looks ahead with A's reward)",
        );
        if chosen != mode {
            commands.push(Command::SetCompareMode(chosen));
        }
    });
    let mut by_difference = trail_by_difference;
    if ui
        .checkbox(&mut by_difference, "Colour the trail by B − A")
        .on_hover_text(
            "On the track: red where B pays more than A, blue where A pays more (B's trajectory, \
             both designs scoring it)",
        )
        .changed()
    {
        commands.push(Command::SetTrailByDifference(by_difference));
    }
    let format = |v: Option<f64>, decimals: usize, signed: bool| match v {
        Some(v) if signed => format!("{v:+.decimals$}"),
        Some(v) => format!("{v:.decimals$}"),
        None => "–".to_owned(),
    };
    egui::Grid::new("compare_table")
        .striped(true)
        .num_columns(4)
        .show(ui, |ui| {
            for header in ["", "A", "B", "B − A"] {
                ui.strong(header);
            }
            ui.end_row();
            for row in rows(&a.metrics(), &b.metrics()) {
                let label = if row.unit.is_empty() {
                    row.label.to_owned()
                } else {
                    format!("{} ({})", row.label, row.unit)
                };
                ui.label(label);
                ui.label(format(row.a, row.decimals, false));
                ui.label(format(row.b, row.decimals, false));
                ui.label(format(row.difference(), row.decimals, true));
                ui.end_row();
            }
        });
    let (Some(design_a), Some(design_b)) = (reward_a.design(), live.design()) else {
        // A Python file on either side: no parameters to list.
        if reward_a == live {
            ui.label(egui::RichText::new("B is the same as A: edit it.").weak());
        }
        return;
    };
    let changed = changed_parameters(design_a, design_b);
    if changed.is_empty() {
        ui.label(egui::RichText::new("B is the same as A: change a slider.").weak());
    } else {
        ui.label(format!("B changes {}:", changed.len()))
            .on_hover_text(egui::RichText::new(changed.join("\n")).monospace());
        for line in changed.iter().take(6) {
            ui.label(egui::RichText::new(line).small().monospace());
        }
        if changed.len() > 6 {
            ui.label(egui::RichText::new(format!("… and {} more", changed.len() - 6)).small());
        }
    }
}
