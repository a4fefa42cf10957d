//! Compare two designs: A (pinned) against B (the live design), over the same trajectory or
//! over each one's own, as a table of episode statistics with differences and a list of the
//! parameters that differ.

use serde::{Deserialize, Serialize};

use crate::app::Command;
use crate::reward::Design;
use crate::sim::{Episode, EpisodeMetrics};

/// Which trajectory A is scored on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompareMode {
    /// B's trajectory, scored by A as well: only the reward differs.
    #[default]
    SameTrajectory,
    /// Each design's own driver run (a greedy or trained driver drives differently for a
    /// different reward; pure pursuit and replays do not).
    OwnTrajectories,
}

/// A's episodes.
pub struct Comparison {
    /// B's trajectory scored by A (the trail's B − A colours use it in either mode).
    pub same: Episode,
    /// A's own run: driven only while that mode is chosen (a greedy run is costly).
    pub own: Option<Episode>,
}

impl Comparison {
    pub fn a(&self, mode: CompareMode) -> &Episode {
        match (mode, &self.own) {
            (CompareMode::OwnTrajectories, Some(own)) => own,
            _ => &self.same,
        }
    }
}

/// One row of the table: a label, and the value of A and of B (None: not defined, e.g. no
/// lap time without a lap).
pub struct Row {
    pub label: &'static str,
    pub unit: &'static str,
    pub a: Option<f64>,
    pub b: Option<f64>,
    pub decimals: usize,
}

/// The statistics rows for A and B.
pub fn rows(a: &EpisodeMetrics, b: &EpisodeMetrics) -> Vec<Row> {
    let row = |label, unit, decimals, f: &dyn Fn(&EpisodeMetrics) -> Option<f64>| Row {
        label,
        unit,
        a: f(a),
        b: f(b),
        decimals,
    };
    vec![
        row("Lap time", "s", 2, &|m| m.lap_time_secs),
        row("Completion", "%", 1, &|m| Some(m.completion_pct)),
        row("Steps", "", 0, &|m| Some(m.steps as f64)),
        row("Off-track excursions", "", 0, &|m| {
            Some(m.off_track_count as f64)
        }),
        row("Mean |Δsteering|", "°", 2, &|m| {
            Some(m.mean_abs_steering_change_deg)
        }),
        row("Cross-track RMS", "m", 3, &|m| Some(m.cross_track_rms_m)),
        row("Mean speed", "m/s", 2, &|m| Some(m.mean_speed_mps)),
        row("Total reward", "", 3, &|m| Some(m.total_reward)),
        row("Mean reward", "", 4, &|m| Some(m.mean_reward)),
    ]
}

impl Row {
    /// B − A, when both are defined.
    pub fn difference(&self) -> Option<f64> {
        Some(self.b? - self.a?)
    }
}

/// Every setting that differs, as "path: a → b" (the JSON path of the design document:
/// values, modes and switches alike; the name and notes left out).
pub fn changed_parameters(a: &Design, b: &Design) -> Vec<String> {
    let mut out = Vec::new();
    let json = |d: &Design| serde_json::to_value(d).unwrap_or_default();
    diff_leaves("", &json(a), &json(b), &mut out);
    out.retain(|line| {
        !["name:", "notes:"]
            .iter()
            .any(|skip| line.starts_with(skip))
    });
    out
}

fn diff_leaves(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(ma), Value::Object(mb)) => {
            for (key, va) in ma {
                let child = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                diff_leaves(&child, va, mb.get(key).unwrap_or(&Value::Null), out);
            }
        }
        _ if a != b => {
            let show = |v: &Value| match v {
                Value::String(s) => s.clone(),
                Value::Bool(true) => "on".to_owned(),
                Value::Bool(false) => "off".to_owned(),
                other => other.to_string(),
            };
            out.push(format!("{path}: {} → {}", show(a), show(b)));
        }
        _ => {}
    }
}

/// The comparison section of the designer panel.
pub fn section(
    ui: &mut egui::Ui,
    pinned: Option<&Design>,
    live: &Design,
    mode: CompareMode,
    trail_by_difference: bool,
    episodes: Option<(&Episode, &Episode)>,
    commands: &mut Vec<Command>,
) {
    ui.horizontal(|ui| {
        if ui
            .button(if pinned.is_some() {
                "Re-pin as A"
            } else {
                "Pin as A"
            })
            .on_hover_text(
                "Keep the design as it is now as A; every change from here on is B, compared \
                 with A step by step",
            )
            .clicked()
        {
            commands.push(Command::Pin(true));
        }
        if pinned.is_some() && ui.button("Unpin").on_hover_text("Stop comparing").clicked() {
            commands.push(Command::Pin(false));
        }
    });
    let (Some(design_a), Some((a, b))) = (pinned, episodes) else {
        ui.label(
            egui::RichText::new("Pin the design as A, then change it: the table shows B − A.")
                .weak(),
        );
        return;
    };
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
    let changed = changed_parameters(design_a, live);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::presets;

    #[test]
    fn the_changed_parameters_name_the_path_and_both_values() {
        let a = presets::preset("paper").unwrap();
        let mut b = a.clone();
        b.velocity.alpha = 5.0;
        b.centerline.enabled = !a.centerline.enabled;
        b.progress.epsilon.mode = crate::reward::design::EpsilonMode::Adaptive;
        b.name = "renamed".to_owned();
        let changed = changed_parameters(&a, &b);
        assert_eq!(
            changed,
            vec![
                format!(
                    "centerline.enabled: {} → {}",
                    if a.centerline.enabled { "on" } else { "off" },
                    if b.centerline.enabled { "on" } else { "off" }
                ),
                format!(
                    "progress.epsilon.mode: {:?} → adaptive",
                    serde_json::to_value(a.progress.epsilon.mode)
                        .unwrap()
                        .as_str()
                        .unwrap()
                )
                .replace('"', ""),
                "velocity.alpha: 3.0 → 5.0".to_owned(),
            ]
        );
        assert!(changed_parameters(&a, &a).is_empty());
    }

    #[test]
    fn a_row_differs_only_when_both_are_defined() {
        let mut a = EpisodeMetrics::default();
        let mut b = EpisodeMetrics::default();
        a.total_reward = 10.0;
        b.total_reward = 12.5;
        b.lap_time_secs = Some(20.0);
        let rows = rows(&a, &b);
        assert_eq!(rows[0].difference(), None);
        let total = rows.iter().find(|r| r.label == "Total reward").unwrap();
        assert_eq!(total.difference(), Some(2.5));
    }
}
