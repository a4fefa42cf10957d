//! The paper's five figures, drawn live from the design being edited and the live lap (the
//! same series `reward-studio figures` writes as PNG and CSV).

use egui_plot::{Legend, Line, Plot, Points};

use crate::analysis::figures::{self, Figure, FigureKind, FigureSettings};
use crate::app::command::Command;
use crate::app::live::LoadedTrack;
use crate::reward::Design;
use crate::sim::Episode;

/// The five figures for this design, track and lap.
pub fn figures_of(design: &Design, track: &LoadedTrack, lap: &Episode) -> Vec<Figure> {
    let settings = FigureSettings::of_design(design);
    vec![
        figures::velocity_alpha(&settings),
        figures::velocity_scatter(&settings),
        figures::progress_regularisation(&settings, &track.name, lap),
        figures::steering_smooth_abrupt(&settings),
        figures::steering_curvature_weighting(&settings, &track.name, lap),
    ]
}

/// The paper view, a window over the app.
pub fn window(
    ctx: &egui::Context,
    design: &Design,
    track: &LoadedTrack,
    lap: &Episode,
    python: Option<&str>,
    commands: &mut Vec<Command>,
) {
    let mut open = true;
    egui::Window::new("The paper's figures")
        .open(&mut open)
        .default_size([560.0, 640.0])
        .vscroll(true)
        .show(ctx, |ui| {
            ui.label(
                egui::RichText::new(
                    "Drawn from the design's α, v_target, ε, k, γ and curvature window, on the \
                     live lap of this track. Change a slider and they follow.",
                )
                .small()
                .weak(),
            );
            if let Some(file) = python {
                ui.label(format!(
                    "The car is paid by {file} now: a Python reward has none of the paper's \
                     parameters, so these figures show the design (kept for when you switch \
                     back), on the lap the Python reward's driver drove."
                ));
            }
            for (k, figure) in figures_of(design, track, lap).iter().enumerate() {
                ui.separator();
                ui.strong(format!("Figure {}: {}", k + 1, figure.title));
                ui.label(egui::RichText::new(&figure.formula).monospace());
                Plot::new(figure.id)
                    .height(180.0)
                    .legend(Legend::default())
                    .x_axis_label(&figure.x_label)
                    .y_axis_label(&figure.y_label)
                    .allow_scroll(false)
                    .show(ui, |plot_ui| {
                        for series in &figure.series {
                            let points = series
                                .points
                                .iter()
                                .copied()
                                .filter(|p| p[0].is_finite() && p[1].is_finite())
                                .collect::<Vec<_>>();
                            match figure.kind {
                                FigureKind::Lines | FigureKind::Intervals => {
                                    plot_ui.line(Line::new(series.name.clone(), points))
                                }
                                FigureKind::Scatter => plot_ui
                                    .points(Points::new(series.name.clone(), points).radius(2.0)),
                            }
                        }
                    });
            }
        });
    if !open {
        commands.push(Command::SetShowPaper(false));
    }
}
