//! The live episode's statistics, at the foot of the left panel.

use crate::sim::Episode;

/// The live episode's statistics.
pub fn stats(ui: &mut egui::Ui, episode: &Episode) {
    let m = episode.metrics();
    ui.heading("Episode");
    egui::Grid::new("episode_stats")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            let mut row = |name: &str, value: String| {
                ui.label(name);
                ui.label(value);
                ui.end_row();
            };
            row("Status", m.status.label().to_owned());
            row(
                "Lap time",
                m.lap_time_secs
                    .map_or_else(|| "no lap".to_owned(), |t| format!("{t:.2} s")),
            );
            row("Completion", format!("{:.1} %", m.completion_pct));
            row("Steps", m.steps.to_string());
            row("Off-track excursions", m.off_track_count.to_string());
            row(
                "Mean |Δsteering|",
                format!("{:.2}°", m.mean_abs_steering_change_deg),
            );
            row("Cross-track RMS", format!("{:.3} m", m.cross_track_rms_m));
            row("Mean speed", format!("{:.2} m/s", m.mean_speed_mps));
            row("Total reward", format!("{:.3}", m.total_reward));
            row("Mean reward", format!("{:.4}", m.mean_reward));
        });
}
