//! The plot area at the bottom. For now: centre-line curvature along the track; the reward
//! traces join it later, on the same linked x axis (metres along the track).

use egui_plot::{Line, Plot, VLine};

use super::LoadedTrack;

/// Draw the plots; returns the waypoint under the pointer, if the pointer is over a plot.
pub fn show(ui: &mut egui::Ui, track: &LoadedTrack, highlight: Option<usize>) -> Option<usize> {
    let s_m = track.track.arc_length_table_m();
    let points: Vec<[f64; 2]> = s_m
        .iter()
        .zip(&track.curvature_per_m)
        .map(|(s, k)| [*s, *k])
        .collect();
    ui.label("Centre-line curvature κ (1/m, + = left turn) against distance along the track");
    let response = Plot::new("curvature_plot")
        .x_axis_label("distance along the centre line s (m)")
        .y_axis_label("κ (1/m)")
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            plot_ui.line(Line::new("curvature κ", points));
            if let Some(i) = highlight {
                plot_ui.vline(VLine::new("cursor", s_m[i]));
            }
            plot_ui.pointer_coordinate()
        });
    let hovered_s = response.inner.filter(|_| response.response.hovered())?;
    // The waypoint whose arc length is nearest to the pointer's s.
    let i = s_m.partition_point(|s| *s < hovered_s.x).min(s_m.len() - 1);
    let nearest = if i > 0 && (hovered_s.x - s_m[i - 1]).abs() < (s_m[i] - hovered_s.x).abs() {
        i - 1
    } else {
        i
    };
    Some(nearest)
}
