//! The live episode's statistics, at the foot of the left panel, and the object keys of the
//! step played.

use glam::DVec2;

use crate::sim::Episode;
use crate::track::Track;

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

/// The object keys of the playback step, as the reward function sees them: which objects
/// bracket the car, the gap to the next along the centre line, and `object_in_camera` as the
/// simulator computes it beside what it was meant to say (OBJECTS.md §8.2).
pub fn objects(ui: &mut egui::Ui, track: &Track, episode: &Episode, step: usize) {
    let Some(at) = episode
        .steps
        .get(step.min(episode.steps.len().saturating_sub(1)))
    else {
        return;
    };
    let Some(scene) = at.scene.as_deref().filter(|s| !s.objects().is_empty()) else {
        return;
    };
    let p = &at.params;
    let [prev, next] = p.closest_objects;
    // The keys came from the same scene; a step without them shows nothing rather than panic.
    let Some(ahead) = p.next_object() else {
        return;
    };
    let side = |left: bool| if left { "left" } else { "right" };
    let intended = scene.next_in_camera(track, DVec2::new(p.x, p.y), at.car.pose.yaw_rad);
    ui.add_space(4.0);
    ui.label(egui::RichText::new(format!("Objects at step {}", p.steps)).strong());
    egui::Grid::new("step_objects")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            ui.label("closest_objects").on_hover_text(
                "[prev, next]: the objects that bracket the car along the centre line, \
                 wrapping at the line; not the nearest",
            );
            ui.label(format!("[{prev}, {next}]"));
            ui.end_row();
            ui.label("Gap to next").on_hover_text(
                "(objects_distance[next] − projection_distance) mod track_length: \
                 objects_distance is where the object is along the track, not how far away",
            );
            ui.label(format!(
                "{:.2} m, on the {}",
                ahead.gap_m,
                side(ahead.left_of_center)
            ));
            ui.end_row();
            ui.label("object_in_camera").on_hover_text(
                "As the simulator computes it: whether the object before `next` in the list is \
                 in the camera's view (its index shift), so it is almost never what it seems",
            );
            ui.label(format!(
                "{} (the next object in view: {})",
                p.object_in_camera, intended
            ));
            ui.end_row();
            ui.label("is_crashed");
            ui.label(p.is_crashed.to_string());
            ui.end_row();
        });
}
