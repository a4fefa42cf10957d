//! The plot area at the bottom: the live episode's reward — the total and each enabled term's
//! contribution — beside a stack of traces (curvature, speed, steering, progress, distance from
//! centre; any of them), all against distance along the track (linked x axes), with the
//! hovered point shared with the track view.

use egui_plot::{Legend, Line, Plot, VLine};

use crate::app::command::Command;
use crate::app::live::LoadedTrack;
use crate::app::live::racing_line::{LinePoint, LiveRacingLine};
use crate::reward::Term;
use crate::sim::{Episode, TraceStep};

pub use crate::app::state::TraceKind;

impl TraceKind {
    pub const ALL: [TraceKind; 7] = [
        TraceKind::Curvature,
        TraceKind::Speed,
        TraceKind::Steering,
        TraceKind::Progress,
        TraceKind::DistanceFromCentre,
        TraceKind::Return,
        TraceKind::NextObject,
    ];

    pub fn label(self) -> &'static str {
        match self {
            TraceKind::Curvature => "Centre-line curvature",
            TraceKind::Speed => "Speed",
            TraceKind::Steering => "Steering",
            TraceKind::Progress => "Progress",
            TraceKind::DistanceFromCentre => "Distance from centre",
            TraceKind::Return => "Discounted return G_t",
            TraceKind::NextObject => "Next object",
        }
    }

    fn plot_id(self) -> &'static str {
        match self {
            TraceKind::Curvature => "curvature_plot",
            TraceKind::Speed => "speed_plot",
            TraceKind::Steering => "steering_plot",
            TraceKind::Progress => "progress_plot",
            TraceKind::DistanceFromCentre => "distance_plot",
            TraceKind::Return => "return_plot",
            TraceKind::NextObject => "next_object_plot",
        }
    }

    fn y_label(self) -> &'static str {
        match self {
            TraceKind::Curvature => "κ (1/m, + = left)",
            TraceKind::Speed => "m/s",
            TraceKind::Steering => "degrees (+ = left)",
            TraceKind::Progress => "%",
            TraceKind::DistanceFromCentre => "m",
            TraceKind::Return => "G_t = Σ γ^k r_(t+k)",
            TraceKind::NextObject => "m (offset + = left)",
        }
    }

    /// The names of this trace's series of car values (none for the track's curvature).
    fn series(self) -> &'static [&'static str] {
        match self {
            TraceKind::Curvature => &[],
            TraceKind::Speed => &["commanded speed", "actual speed"],
            TraceKind::Steering => &["commanded steering", "wheel angle"],
            TraceKind::Progress => &["progress"],
            TraceKind::DistanceFromCentre => &["distance from centre", "half the track width"],
            TraceKind::Return => &["discounted return G_t"],
            TraceKind::NextObject => &[
                "gap to the next object along the centre line",
                "its offset from the centre line",
            ],
        }
    }

    /// Series `i` of [`Self::series`] at one step.
    fn value(self, i: usize, step: &TraceStep) -> f64 {
        let p = &step.params;
        match (self, i) {
            (TraceKind::Speed, 0) => p.speed,
            (TraceKind::Speed, _) => step.car.speed_mps,
            (TraceKind::Steering, 0) => p.steering_angle,
            (TraceKind::Steering, _) => step.car.steering_rad.to_degrees(),
            (TraceKind::Progress, _) => p.progress.value(),
            (TraceKind::DistanceFromCentre, 0) => p.distance_from_center,
            (TraceKind::DistanceFromCentre, _) => 0.5 * p.track_width,
            // The next object along the centre line (wrapping), its gap from the car's own
            // projection. No objects: nothing to plot (NaN is filtered out).
            (TraceKind::NextObject, i) => {
                p.next_object().map_or(
                    f64::NAN,
                    |next| {
                        if i == 0 { next.gap_m } else { next.offset_m }
                    },
                )
            }
            // Not a value of one step: see `trace_points`.
            (TraceKind::Curvature | TraceKind::Return, _) => 0.0,
        }
    }
}

/// The hover cursor and the playback position, then the pointer's plot coordinate.
fn cursor_lines(
    plot_ui: &mut egui_plot::PlotUi<'_>,
    cursor: Option<f64>,
    playback_x: Option<f64>,
) -> Option<egui_plot::PlotPoint> {
    if let Some(s) = cursor {
        plot_ui.vline(VLine::new("cursor", s));
    }
    if let Some(x) = playback_x {
        plot_ui.vline(VLine::new("playback", x).width(2.0));
    }
    plot_ui.pointer_coordinate()
}

/// Draw the plots (the traces chosen, γ of the discounted return); returns the waypoint under
/// the pointer, if the pointer is over a plot.
pub fn show(
    ui: &mut egui::Ui,
    track: &LoadedTrack,
    (episode, episode_a): (&Episode, Option<&Episode>),
    highlight: Option<usize>,
    playback_step: usize,
    (traces, gamma, racing_line): (&[TraceKind], f64, Option<&LiveRacingLine>),
    commands: &mut Vec<Command>,
) -> Option<usize> {
    let s_m = track.track.arc_length_table_m();
    let axis = Axis {
        link: egui::Id::unique("track_distance_axis"),
        // x: the distance driven from the start line (progress × L), which equals the arc
        // length of the curvature plot for a start at waypoint 0 and, unlike the projection,
        // does not wrap when the car crosses the line at the end of the lap.
        start_m: episode.start_fraction * track.track.length_m(),
        cursor: highlight.map(|i| s_m[i]),
        playback_x: None,
    };
    let axis = Axis {
        playback_x: episode.steps.get(playback_step).map(|s| axis.x(s)),
        ..axis
    };
    let mut hovered = None;
    ui.columns(2, |columns| {
        hovered = reward_plot(&mut columns[0], &axis, episode, episode_a);
        let ui = &mut columns[1];
        trace_picker(ui, traces, gamma, commands);
        let along = racing_line.map(|line| line.along_centre.as_slice());
        if let Some(x) = trace_plots(
            ui,
            &axis,
            track,
            (episode, episode_a),
            traces,
            (gamma, along),
        ) {
            hovered = Some(x);
        }
    });
    Some(nearest_waypoint(s_m, hovered?))
}

/// The shared x axis of the plots: distance driven from the start line, linked, with the
/// hovered waypoint's and the playback step's cursors.
struct Axis {
    link: egui::Id,
    start_m: f64,
    cursor: Option<f64>,
    playback_x: Option<f64>,
}

impl Axis {
    fn x(&self, s: &TraceStep) -> f64 {
        self.start_m + s.params.progress.value() / 100.0 * s.params.track_length
    }
}

/// The reward per step, total and each enabled term (A's total dashed while one is pinned);
/// the x the pointer hovers.
fn reward_plot(
    ui: &mut egui::Ui,
    axis: &Axis,
    episode: &Episode,
    episode_a: Option<&Episode>,
) -> Option<f64> {
    ui.label("Reward per step (total and each term) against distance along the track");
    let called: Vec<_> = episode
        .steps
        .iter()
        .filter_map(|s| s.reward.as_ref().map(|b| (axis.x(s), b)))
        .collect();
    let response = Plot::new("reward_plot")
        .x_axis_label("s (m)")
        .y_axis_label("reward")
        .legend(Legend::default())
        .link_axis(axis.link, [true, false])
        .allow_scroll(false)
        .show(ui, |plot_ui| {
            let total: Vec<[f64; 2]> = called.iter().map(|(s, b)| [*s, b.total]).collect();
            plot_ui.line(
                Line::new(
                    if episode_a.is_some() {
                        "B: total"
                    } else {
                        "total"
                    },
                    total,
                )
                .width(2.0),
            );
            if let Some(a) = episode_a {
                let total_a: Vec<[f64; 2]> = a
                    .steps
                    .iter()
                    .filter_map(|s| s.reward.as_ref().map(|b| [axis.x(s), b.total]))
                    .collect();
                plot_ui.line(
                    Line::new("A: total", total_a)
                        .width(2.0)
                        .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
            for term in Term::ALL {
                if called.first().is_some_and(|(_, b)| b.term(term).enabled) {
                    let points: Vec<[f64; 2]> = called
                        .iter()
                        .map(|(s, b)| [*s, b.term(term).contribution])
                        .collect();
                    plot_ui.line(Line::new(term.label(), points));
                }
            }
            cursor_lines(plot_ui, axis.cursor, axis.playback_x)
        });
    if response.response.hovered() {
        response.inner.map(|p| p.x)
    } else {
        None
    }
}

/// "Second plot": which traces stack beside the reward plot.
fn trace_picker(ui: &mut egui::Ui, traces: &[TraceKind], gamma: f64, commands: &mut Vec<Command>) {
    let mut chosen: Vec<TraceKind> = traces.to_vec();
    let summary = if traces.is_empty() {
        "none".to_owned()
    } else {
        traces
            .iter()
            .map(|t| t.label())
            .collect::<Vec<_>>()
            .join(", ")
    };
    egui::ComboBox::from_label("Second plot")
        .selected_text(summary)
        // Several can be ticked: the menu stays open until a click outside it.
        .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside)
        .show_ui(ui, |ui| {
            for kind in TraceKind::ALL {
                let mut on = chosen.contains(&kind);
                if ui.checkbox(&mut on, kind.label()).changed() {
                    if on {
                        chosen.push(kind);
                    } else {
                        chosen.retain(|k| *k != kind);
                    }
                }
            }
        })
        .response
        .on_hover_text("Tick several: they stack, all against the same distance axis");
    // Keep the list in the menu's order, whatever order they were ticked in.
    chosen.sort_by_key(|k| TraceKind::ALL.iter().position(|a| a == k));
    if chosen != traces {
        commands.push(Command::SetTraces(chosen));
    }
    if traces.is_empty() {
        ui.label("No trace chosen: tick one under Second plot.");
    }
    if traces.contains(&TraceKind::Return) {
        let mut g = gamma;
        ui.horizontal(|ui| {
            ui.label("γ");
            ui.add(
                egui::DragValue::new(&mut g)
                    .range(0.9..=1.0)
                    .speed(0.0005)
                    .max_decimals(4),
            )
            .on_hover_text(
                "The discount factor γ of G_t = Σ_k γ^k · r_(t+k), the return from step t that \
                     PPO maximises: PPO's discount_factor (console default 0.999), in [0.9, 1]",
            );
        });
        if g != gamma {
            commands.push(Command::SetDiscountFactor(g));
        }
    }
}

/// The chosen traces, stacked on the shared axis (A's own run dashed when it drove
/// differently); the x the pointer hovers.
fn trace_plots(
    ui: &mut egui::Ui,
    axis: &Axis,
    track: &LoadedTrack,
    (episode, episode_a): (&Episode, Option<&Episode>),
    traces: &[TraceKind],
    (gamma, racing_line): (f64, Option<&[LinePoint]>),
) -> Option<f64> {
    let s_m = track.track.arc_length_table_m();
    // The racing line's speed command or curvature against the centre line's s.
    let line_series = |pick: fn(&LinePoint) -> f64| -> Option<Vec<[f64; 2]>> {
        racing_line.map(|rows| rows.iter().map(|r| [r.along_centre_m, pick(r)]).collect())
    };
    let spacing = ui.spacing().item_spacing.y;
    let height = ((ui.available_height() - spacing * traces.len() as f32)
        / traces.len().max(1) as f32)
        .max(60.0);
    let called: Vec<&TraceStep> = episode
        .steps
        .iter()
        .filter(|s| s.reward.is_some())
        .collect();
    // A's own run, when it drove differently.
    let own_a = episode_a.filter(|a| {
        a.steps.len() != episode.steps.len()
            || a.steps
                .iter()
                .zip(&episode.steps)
                .any(|(x, y)| x.car != y.car)
    });
    let mut hovered = None;
    for (k, trace) in traces.iter().enumerate() {
        let last = k + 1 == traces.len();
        let response = Plot::new(trace.plot_id())
            .height(height)
            .x_axis_label(if last {
                "distance along the track s (m)"
            } else {
                ""
            })
            .y_axis_label(trace.y_label())
            .legend(Legend::default())
            .link_axis(axis.link, [true, false])
            .link_cursor(axis.link, [true, false])
            .allow_scroll(false)
            .show(ui, |plot_ui| {
                if *trace == TraceKind::Curvature {
                    let points: Vec<[f64; 2]> = s_m
                        .iter()
                        .zip(&track.curvature_per_m)
                        .map(|(s, k)| [*s, *k])
                        .collect();
                    plot_ui.line(Line::new("curvature κ", points));
                    if let Some(points) = line_series(|r| r.curvature_per_m) {
                        plot_ui.line(Line::new("racing line κ", points));
                    }
                } else if *trace == TraceKind::Return {
                    plot_ui.line(Line::new(
                        format!("G_t, γ = {gamma}"),
                        return_points(axis, episode, gamma),
                    ));
                    if let Some(a) = episode_a {
                        plot_ui.line(
                            Line::new("A: G_t", return_points(axis, a, gamma))
                                .style(egui_plot::LineStyle::dashed_loose()),
                        );
                    }
                } else {
                    for (i, name) in trace.series().iter().enumerate() {
                        let points: Vec<[f64; 2]> = called
                            .iter()
                            .map(|s| [axis.x(s), trace.value(i, s)])
                            .filter(|p| p[1].is_finite())
                            .collect();
                        plot_ui.line(Line::new(*name, points));
                    }
                    if *trace == TraceKind::Speed
                        && let Some(points) = line_series(|r| r.command_mps)
                    {
                        plot_ui.line(
                            Line::new("racing line speed command", points)
                                .style(egui_plot::LineStyle::dashed_loose()),
                        );
                    }
                    if let Some(a) = own_a {
                        let last_series = trace.series().len() - 1;
                        let points: Vec<[f64; 2]> = a
                            .steps
                            .iter()
                            .filter(|s| s.reward.is_some())
                            .map(|s| [axis.x(s), trace.value(last_series, s)])
                            .filter(|p| p[1].is_finite())
                            .collect();
                        plot_ui.line(
                            Line::new(format!("A: {}", trace.series()[last_series]), points)
                                .style(egui_plot::LineStyle::dashed_loose()),
                        );
                    }
                }
                cursor_lines(plot_ui, axis.cursor, axis.playback_x)
            });
        if response.response.hovered() {
            hovered = response.inner.map(|p| p.x);
        }
    }
    hovered
}

/// G_t at each called step of `episode`, against the distance axis.
fn return_points(axis: &Axis, episode: &Episode, gamma: f64) -> Vec<[f64; 2]> {
    episode
        .steps
        .iter()
        .filter(|s| s.reward.is_some())
        .zip(episode.discounted_returns(gamma))
        .map(|(s, g)| [axis.x(s), g])
        .collect()
}

/// The waypoint whose arc length is nearest to `s`.
fn nearest_waypoint(s_m: &[f64], s: f64) -> usize {
    let i = s_m.partition_point(|x| *x < s).min(s_m.len() - 1);
    if i > 0 && (s - s_m[i - 1]).abs() < (s_m[i] - s).abs() {
        i - 1
    } else {
        i
    }
}
