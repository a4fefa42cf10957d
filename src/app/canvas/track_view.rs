//! The track drawn to scale: road, borders, centre line, start line, waypoints; zoom, pan, fit.

use egui::{Color32, Mesh, Pos2, Rect, Sense, Shape, Stroke, Vec2, pos2, vec2};
use glam::DVec2;

use crate::app::live::racing_line::LiveRacingLine;
pub use crate::app::state::{CentreColour, TrackViewState};
use crate::track::Track;

/// What the view draws besides the track and the episode.
pub struct Extras<'a> {
    /// κ per waypoint as the design's engine sees it (its curvature window).
    pub curvature_per_m: &'a [f64],
    /// The segment threshold: |κ| at or above it is a curve.
    pub curve_threshold_per_m: f64,
    /// The pure-pursuit look-ahead distance, when pure pursuit drives.
    pub lookahead_m: Option<f64>,
    /// Pure pursuit's line (front points), drawn under the trail while a trained policy
    /// drives, for comparison.
    pub reference_line_m: Option<&'a [DVec2]>,
    /// The racing line, when the overlay is on.
    pub racing_line: Option<&'a LiveRacingLine>,
    /// A loaded run's heatmap, when one is shown.
    pub heatmap: Option<Heat<'a>>,
    /// Clicks and drags place, remove and move boxes.
    pub placing_boxes: bool,
    /// The reward landscape, when its layer is on and it has been paid.
    pub landscape: Option<&'a crate::app::live::audit::PaidLandscape>,
}

/// How near a box's centre a drag must start to carry it (m: the box is 0.4 × 0.3 m).
pub const BOX_GRAB_M: f64 = 0.3;

/// A run's heatmap layer, drawn over the road.
#[derive(Clone, Copy)]
pub struct Heat<'a> {
    pub maps: &'a crate::analysis::run::Heatmaps,
    pub layer: crate::analysis::run::HeatLayer,
}

/// Maps world metres (y up) to screen points (y down) for one frame.
#[derive(Clone, Copy, Debug)]
pub struct ScreenFromWorld {
    /// The world point at the centre of `rect`.
    centre_m: DVec2,
    points_per_m: f64,
    rect: Rect,
}

impl ScreenFromWorld {
    /// The transform that shows `bounds_m` (min, max corners) in `rect` with a margin, then
    /// applies the view's zoom and pan.
    pub fn new(rect: Rect, bounds_m: (DVec2, DVec2), view: &TrackViewState) -> Self {
        let (lo, hi) = bounds_m;
        let size_m = (hi - lo).max(DVec2::splat(1e-3));
        let margin = 0.92;
        let fit = (rect.width() as f64 / size_m.x).min(rect.height() as f64 / size_m.y) * margin;
        Self {
            centre_m: (lo + hi) / 2.0 + view.pan_m,
            points_per_m: fit * view.zoom,
            rect,
        }
    }

    pub fn points_per_m(&self) -> f64 {
        self.points_per_m
    }

    pub fn apply(&self, p_m: DVec2) -> Pos2 {
        let d = (p_m - self.centre_m) * self.points_per_m;
        let c = self.rect.center();
        pos2(c.x + d.x as f32, c.y - d.y as f32)
    }

    /// The world point under a screen point (the inverse of [`Self::apply`]).
    pub fn invert(&self, p: Pos2) -> DVec2 {
        let c = self.rect.center();
        let d = DVec2::new((p.x - c.x) as f64, (c.y - p.y) as f64);
        self.centre_m + d / self.points_per_m
    }
}

/// Colours of the track drawing, chosen to read well on both themes.
pub(super) struct Palette {
    pub ground: Color32,
    pub road: Color32,
    pub border: Color32,
    pub centre: Color32,
    pub waypoint: Color32,
    pub highlight: Color32,
    /// Pure pursuit's line beside a trained policy's.
    reference: Color32,
}

impl Palette {
    pub fn new(dark: bool) -> Self {
        if dark {
            Self {
                ground: Color32::from_rgb(28, 46, 32),
                road: Color32::from_rgb(62, 64, 70),
                border: Color32::from_rgb(235, 235, 235),
                centre: Color32::from_rgb(240, 200, 60),
                waypoint: Color32::from_rgba_unmultiplied(240, 200, 60, 150),
                highlight: Color32::from_rgb(90, 200, 255),
                reference: Color32::from_rgba_unmultiplied(255, 120, 220, 200),
            }
        } else {
            Self {
                ground: Color32::from_rgb(196, 222, 190),
                road: Color32::from_rgb(92, 94, 100),
                border: Color32::WHITE,
                centre: Color32::from_rgb(250, 210, 50),
                waypoint: Color32::from_rgba_unmultiplied(250, 210, 50, 170),
                highlight: Color32::from_rgb(0, 110, 220),
                reference: Color32::from_rgba_unmultiplied(150, 0, 120, 210),
            }
        }
    }
}

/// The colour of pure pursuit's line on the track, for the plots that show it beside it.
pub fn reference_colour(dark_mode: bool) -> Color32 {
    Palette::new(dark_mode).reference
}

/// What is drawn over the track: the car's trail coloured by reward and the car itself.
#[derive(Default)]
pub struct Overlay {
    /// Front points with the total reward there (None: no reward call).
    pub trail: Vec<(DVec2, Option<f64>)>,
    /// The car's base_link pose and heading at each trail point (for the car marker).
    pub poses: Vec<crate::deepracer::params::BasePose>,
    /// The playback position: the trail is drawn up to it and the car stands there (unless a
    /// waypoint is hovered).
    pub step: usize,
    /// The trail's values are a difference (B − A): a diverging scale centred on zero.
    pub difference: bool,
    /// The boxes and bots at each trail point, as that step's `params` saw them.
    pub scenes: Vec<Option<std::sync::Arc<crate::deepracer::objects::Scene>>>,
    /// The step the episode crashed on, if it did.
    pub crash: Option<usize>,
}

impl Overlay {
    pub fn of_episode(episode: &crate::sim::Episode) -> Self {
        Self {
            trail: episode
                .steps
                .iter()
                .map(|s| {
                    (
                        DVec2::new(s.params.x, s.params.y),
                        s.reward.as_ref().map(|b| b.total),
                    )
                })
                .collect(),
            poses: episode.steps.iter().map(|s| s.car.pose).collect(),
            step: episode.steps.len().saturating_sub(1),
            difference: false,
            scenes: episode.steps.iter().map(|s| s.scene.clone()).collect(),
            crash: (episode.status == crate::sim::Status::Crashed)
                .then(|| episode.steps.len().saturating_sub(1)),
        }
    }

    /// The trail of `b` coloured by the reward of `b` minus that of `a` step by step (`a` is
    /// the same trajectory scored by another design).
    pub fn of_difference(b: &crate::sim::Episode, a: &crate::sim::Episode) -> Self {
        let mut overlay = Self::of_episode(b);
        for ((_, value), step_a) in overlay.trail.iter_mut().zip(&a.steps) {
            *value = value
                .zip(step_a.reward.as_ref())
                .map(|(vb, ra)| vb - ra.total);
        }
        overlay.difference = true;
        overlay
    }

    pub fn at_step(mut self, step: usize) -> Self {
        self.step = step.min(self.trail.len().saturating_sub(1));
        self
    }
}

/// A colour for t in [0, 1]: dark blue → teal → light green (readable on grey road and
/// on both themes' ground).
pub(crate) fn reward_colour(t: f64) -> Color32 {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let stops = [
        (40.0, 60.0, 180.0),
        (20.0, 170.0, 170.0),
        (170.0, 230.0, 90.0),
    ];
    let (a, b, f) = if t < 0.5 {
        (stops[0], stops[1], t * 2.0)
    } else {
        (stops[1], stops[2], (t - 0.5) * 2.0)
    };
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    Color32::from_rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A diverging colour for t in [−1, 1]: blue (A pays more) → white → red (B pays more).
fn difference_colour(t: f64) -> Color32 {
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (end, f) = if t < 0.0 {
        ((40.0, 90.0, 220.0), -t)
    } else {
        ((220.0, 50.0, 40.0), t)
    };
    let mix = |e: f64| (245.0 + (e - 245.0) * f).round() as u8;
    Color32::from_rgb(mix(end.0), mix(end.1), mix(end.2))
}

/// The racing line coloured by speed ([`racing_line_colour`]).
pub fn draw_racing_line(
    painter: &egui::Painter,
    transform: &ScreenFromWorld,
    shown: &LiveRacingLine,
    border_width: f32,
) {
    let Ok(plan) = &shown.plan else {
        return;
    };
    let line = &plan.line;
    let speeds = &line.profile.speed_mps;
    let (slow, fast) = (line.profile.min_speed_mps(), line.profile.max_speed_mps());
    let n = line.points_m.len();
    for (i, speed) in speeds.iter().enumerate().take(n) {
        // A line at one speed throughout (the car's top speed) is drawn in the fast colour.
        let f = if fast - slow > 0.01 {
            ((speed - slow) / (fast - slow)) as f32
        } else {
            1.0
        };
        let colour = racing_line_colour(f);
        let a = transform.apply(line.points_m[i]);
        let b = transform.apply(line.points_m[(i + 1) % n]);
        painter.line_segment([a, b], Stroke::new(border_width * 1.5, colour));
    }
}

/// The racing line's colour at `f` of its speed range: blue (40, 90, 255) at its slowest to
/// orange-red (255, 90, 0) at its fastest.
pub fn racing_line_colour(f: f32) -> Color32 {
    let f = f.clamp(0.0, 1.0);
    Color32::from_rgb((40.0 + 215.0 * f) as u8, 90, (255.0 * (1.0 - f)) as u8)
}

/// The racing line's lap beside the centre line's, or why no line fits.
pub fn racing_line_summary(shown: &LiveRacingLine) -> String {
    match &shown.plan {
        Ok(plan) => {
            let profile = &plan.line.profile;
            let (slow, fast) = (profile.min_speed_mps(), profile.max_speed_mps());
            let speeds = if fast - slow < 0.005 {
                format!("{fast:.2} m/s throughout")
            } else {
                format!("{slow:.2}–{fast:.2} m/s")
            };
            format!(
                "Racing line: {:.2} s estimated from rest at {speeds}; centre line {:.2} s",
                profile.lap_from_rest_secs, plan.centre.lap_from_rest_secs
            )
        }
        Err(why) => format!("Racing line: {why}"),
    }
}

/// What the user did in the view this frame.
#[derive(Default)]
pub struct TrackViewResponse {
    /// The waypoint under the pointer, if any.
    pub hovered_waypoint: Option<usize>,
    /// The user asked to fit the track (double-click).
    pub fit_requested: bool,
    /// Where a single click landed (world metres), and whether it was the secondary button.
    pub clicked_m: Option<(DVec2, bool)>,
    /// A box carried by a drag: where the drag started and where it was released (world m).
    pub moved_box_m: Option<(DVec2, DVec2)>,
    /// How this frame mapped metres to the screen.
    pub transform: Option<ScreenFromWorld>,
    /// The world point under the pointer (m), if any.
    pub hovered_m: Option<DVec2>,
}

/// Draw `track` filling the available space; pan by dragging, zoom with the wheel or a pinch,
/// double-click to fit. `highlight` marks one waypoint (e.g. the one hovered in a plot).
pub fn show(
    ui: &mut egui::Ui,
    track: &Track,
    view: &mut TrackViewState,
    highlight: Option<usize>,
    overlay: &Overlay,
    extras: &Extras<'_>,
) -> TrackViewResponse {
    overlay_controls(ui, view, extras.lookahead_m.is_some(), extras.racing_line);
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let response = response.on_hover_cursor(egui::CursorIcon::Grab);
    let mut out = TrackViewResponse::default();
    if response.double_clicked() {
        out.fit_requested = true;
    }
    let clicked = if response.clicked() {
        Some(false)
    } else if response.secondary_clicked() {
        Some(true)
    } else {
        None
    };
    let shown_step = overlay.step.min(overlay.scenes.len().saturating_sub(1));
    let shown_scene = overlay.scenes.get(shown_step).and_then(Option::as_deref);
    // Placing boxes: a drag that starts on a box carries it instead of panning the view.
    if response.drag_started() {
        view.box_drag_m = None;
        if extras.placing_boxes
            && let (Some(scene), Some(origin)) =
                (shown_scene, ui.input(|i| i.pointer.press_origin()))
        {
            let at_m = ScreenFromWorld::new(rect, track.bounds_m(), view).invert(origin);
            if scene
                .objects()
                .iter()
                .any(|o| o.pose.position_m.distance(at_m) < BOX_GRAB_M)
            {
                view.box_drag_m = Some(at_m);
            }
        }
    }
    let transform = navigate(
        ui,
        &response,
        rect,
        track.bounds_m(),
        view,
        response.dragged() && view.box_drag_m.is_none(),
    );
    let palette = Palette::new(ui.visuals().dark_mode);
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, palette.ground);

    let to_screen = |pts: &[DVec2]| pts.iter().map(|p| transform.apply(*p)).collect::<Vec<_>>();
    let inner = to_screen(track.inner_border_m());
    let outer = to_screen(track.outer_border_m());
    let centre = to_screen(track.waypoints_m());
    let border_width = border_width_of(&transform);
    draw_road(&painter, &palette, &inner, &outer, border_width);
    draw_centre_colour(
        &painter,
        &centre,
        view.centre_colour,
        extras,
        border_width * 2.5,
    );
    if let Some(heat) = extras.heatmap {
        draw_heatmap(&painter, &transform, heat, rect, ui.visuals().text_color());
    }
    if let Some(landscape) = extras.landscape {
        draw_landscape(
            &painter,
            &transform,
            landscape,
            rect,
            ui.visuals().text_color(),
        );
    }
    draw_centre_line(&painter, &palette, &centre);

    draw_start_line(&painter, &inner, &outer, &centre);

    if view.show_waypoints && transform.points_per_m() > 12.0 {
        for p in &centre {
            painter.circle_filled(*p, 2.0, palette.waypoint);
        }
    }

    if let Some(shown) = extras.racing_line {
        draw_racing_line(&painter, &transform, shown, border_width);
    }

    if let Some(line) = extras.reference_line_m {
        painter.extend(Shape::dashed_line(
            &to_screen(line),
            Stroke::new(2.0, palette.reference),
            6.0,
            4.0,
        ));
    }

    // Labels in the theme's text colour (the white border colour vanishes on the light ground).
    let text_colour = ui.visuals().text_color();
    if let Some(scene) = shown_scene {
        draw_objects(&painter, &transform, scene);
    }
    if let Some(from_m) = view.box_drag_m {
        let pointer = ui.input(|i| i.pointer.latest_pos());
        if let Some(pointer) = pointer {
            // Where the box would go.
            painter.circle_stroke(
                pointer,
                (BOX_GRAB_M * transform.points_per_m()).clamp(4.0, 40.0) as f32,
                Stroke::new(2.0, palette.highlight),
            );
        }
        if response.drag_stopped() {
            out.moved_box_m = pointer.map(|p| (from_m, transform.invert(p)));
            view.box_drag_m = None;
        } else if !response.dragged() {
            view.box_drag_m = None;
        }
    }
    out.transform = Some(transform);
    out.hovered_m = response.hover_pos().map(|p| transform.invert(p));
    if let (Some(secondary), Some(pointer)) = (clicked, response.interact_pointer_pos()) {
        out.clicked_m = Some((transform.invert(pointer), secondary));
    }
    let car_index = draw_overlay(&painter, &transform, overlay, highlight, track, text_colour);
    // Over the car: where the episode crashed.
    if let Some(pose) = overlay.crash.and_then(|k| overlay.poses.get(k)) {
        draw_crash(&painter, &transform, pose.front_point_m(), text_colour);
    }
    if view.show_lookahead
        && let Some(lookahead_m) = extras.lookahead_m
        && let Some(pose) = car_index.and_then(|k| overlay.poses.get(k))
    {
        let car = crate::sim::car::CarState::at_rest(*pose);
        let mut pursuit = crate::drivers::PurePursuit::new(
            lookahead_m,
            crate::drivers::SpeedPlan::Constant { speed_mps: 1.0 },
        );
        let target = transform.apply(pursuit.target_point_m(track, &car));
        let rear = transform
            .apply(pose.world_from_car(DVec2::new(crate::sim::car::REAR_AXLE_IN_CAR_M, 0.0)));
        painter.line_segment([rear, target], Stroke::new(1.0, palette.highlight));
        painter.circle_stroke(target, 5.0, Stroke::new(2.0, palette.highlight));
    }
    draw_scale_bar(&painter, rect, transform.points_per_m(), text_colour);

    // Hover: the nearest waypoint within a few points of the pointer.
    if let Some(pointer) = response.hover_pos() {
        let nearest = centre
            .iter()
            .enumerate()
            .map(|(i, p)| (i, p.distance(pointer)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        out.hovered_waypoint = nearest.filter(|(_, d)| *d < 12.0).map(|(i, _)| i);
    }
    if let Some(i) = out.hovered_waypoint.or(highlight)
        && let Some(p) = centre.get(i)
    {
        painter.circle_stroke(*p, 6.0, Stroke::new(2.0, palette.highlight));
    }
    if let Some(i) = out.hovered_waypoint {
        let s_m = track.arc_length_table_m()[i];
        let w = track.waypoints_m()[i];
        response.on_hover_text_at_pointer(format!(
            "waypoint {i}\nx = {:.3} m, y = {:.3} m\n{s_m:.2} m along the centre line",
            w.x, w.y
        ));
    }
    out
}

/// Pan by dragging (when `pan`), zoom with the wheel or a pinch around the pointer; the
/// transform of this frame after both.
pub(super) fn navigate(
    ui: &egui::Ui,
    response: &egui::Response,
    rect: Rect,
    bounds_m: (DVec2, DVec2),
    view: &mut TrackViewState,
    pan: bool,
) -> ScreenFromWorld {
    let transform = ScreenFromWorld::new(rect, bounds_m, view);
    if pan {
        let d = response.drag_delta();
        view.pan_m -= DVec2::new(d.x as f64, -d.y as f64) / transform.points_per_m();
    }
    if let Some(pointer) = response.hover_pos() {
        let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta(), i.zoom_delta()));
        let factor = pinch as f64 * (scroll.y as f64 / 200.0).exp();
        if factor != 1.0 {
            let anchor_m = transform.invert(pointer);
            let new_zoom =
                (view.zoom * factor).clamp(TrackViewState::MIN_ZOOM, TrackViewState::MAX_ZOOM);
            let applied = new_zoom / view.zoom;
            // Keep the world point under the pointer where it is.
            let centre_m = transform.invert(rect.center());
            view.pan_m += (anchor_m - centre_m) * (1.0 - 1.0 / applied);
            view.zoom = new_zoom;
        }
    }
    ScreenFromWorld::new(rect, bounds_m, view)
}

/// The border line width at this zoom (points).
pub(super) fn border_width_of(transform: &ScreenFromWorld) -> f32 {
    (0.05 * transform.points_per_m()).clamp(1.0, 4.0) as f32
}

/// The road surface (a strip of quads between matching inner and outer rows) and its borders.
pub(super) fn draw_road(
    painter: &egui::Painter,
    palette: &Palette,
    inner: &[Pos2],
    outer: &[Pos2],
    border_width: f32,
) {
    let mut road = Mesh::default();
    for (i, o) in inner.iter().zip(outer) {
        road.colored_vertex(*i, palette.road);
        road.colored_vertex(*o, palette.road);
    }
    for k in 0..inner.len().min(outer.len()).saturating_sub(1) as u32 {
        let (a, b, c, d) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
        road.add_triangle(a, b, c);
        road.add_triangle(b, d, c);
    }
    painter.add(Shape::mesh(road));
    for border in [inner, outer] {
        painter.add(Shape::line(
            border.to_vec(),
            Stroke::new(border_width, palette.border),
        ));
    }
}

/// The dashed centre line.
pub(super) fn draw_centre_line(painter: &egui::Painter, palette: &Palette, centre: &[Pos2]) {
    painter.extend(Shape::dashed_line(
        centre,
        Stroke::new(1.5, palette.centre),
        8.0,
        6.0,
    ));
}

/// The trail coloured by reward (with a legend) and the car at the highlighted place (or at
/// the end of the episode).
fn draw_overlay(
    painter: &egui::Painter,
    transform: &ScreenFromWorld,
    overlay: &Overlay,
    highlight: Option<usize>,
    track: &Track,
    text_colour: Color32,
) -> Option<usize> {
    if overlay.trail.is_empty() {
        return None;
    }
    let values: Vec<f64> = overlay.trail.iter().filter_map(|(_, r)| *r).collect();
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    let span = if hi > lo { hi - lo } else { 1.0 };
    // A difference: symmetric about zero, so white is "no difference".
    let reach = lo.abs().max(hi.abs()).max(1e-12);
    let colour_of = |r: f64| {
        if overlay.difference {
            difference_colour(r / reach)
        } else {
            reward_colour((r - lo) / span)
        }
    };
    let width = (0.03 * transform.points_per_m()).clamp(2.0, 6.0) as f32;
    let shown = &overlay.trail[..(overlay.step + 1).min(overlay.trail.len())];
    for w in shown.windows(2) {
        let colour = w[1].1.map_or(Color32::GRAY, colour_of);
        painter.line_segment(
            [transform.apply(w[0].0), transform.apply(w[1].0)],
            Stroke::new(width, colour),
        );
    }
    // The car: at the step nearest the highlighted waypoint, else at the playback step.
    let index = highlight
        .and_then(|i| {
            let target = track.waypoints_m().get(i)?;
            overlay
                .trail
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.0.distance(*target).total_cmp(&b.1.0.distance(*target)))
                .map(|(k, _)| k)
        })
        .unwrap_or(overlay.step);
    if let Some(pose) = overlay.poses.get(index) {
        let corners = [(0.16, 0.10), (0.16, -0.10), (-0.16, -0.10), (-0.16, 0.10)]
            .map(|(x, y)| transform.apply(pose.world_from_car(DVec2::new(x, y))));
        painter.add(Shape::convex_polygon(
            corners.to_vec(),
            Color32::from_rgb(230, 80, 40),
            Stroke::new(1.0, Color32::BLACK),
        ));
        let front = transform.apply(pose.front_point_m());
        let ahead = transform.apply(pose.world_from_car(DVec2::new(0.30, 0.0)));
        painter.line_segment([front, ahead], Stroke::new(2.0, Color32::BLACK));
        painter.circle_filled(front, 3.0, Color32::WHITE);
    }
    // Legend: the colour scale with the episode's reward range.
    let rect = painter.clip_rect();
    let origin = egui::pos2(rect.right() - 170.0, rect.top() + 12.0);
    for k in 0..40 {
        let x = origin.x + k as f32 * 3.0;
        painter.rect_filled(
            Rect::from_min_size(egui::pos2(x, origin.y), egui::vec2(3.0, 10.0)),
            0.0,
            if overlay.difference {
                difference_colour(f64::from(k) / 19.5 - 1.0)
            } else {
                reward_colour(f64::from(k) / 39.0)
            },
        );
    }
    let font = egui::FontId::proportional(11.0);
    painter.text(
        egui::pos2(origin.x, origin.y + 13.0),
        egui::Align2::LEFT_TOP,
        if values.is_empty() {
            // Nothing paid (yet): a Python reward being scored, or one that failed at once.
            "no reward".to_owned()
        } else if overlay.difference {
            format!("B − A  {:.3} … +{:.3}", -reach, reach)
        } else {
            format!("reward {lo:.3} … {hi:.3}")
        },
        font,
        text_colour,
    );
    Some(index)
}

/// The boxes and bot cars to scale: a box as its 0.4 × 0.3 m model inside the 0.5 × 0.4 m
/// rectangle the crash test uses (OBJECTS.md §3), a bot as its 0.32 × 0.20 m rectangle with its
/// nose marked.
fn draw_objects(
    painter: &egui::Painter,
    transform: &ScreenFromWorld,
    scene: &crate::deepracer::objects::Scene,
) {
    use crate::deepracer::objects::{ObjectKind, rect::Rect as ObjectRect};
    let outline = |r: &ObjectRect| -> Vec<Pos2> {
        r.corners_m().iter().map(|c| transform.apply(*c)).collect()
    };
    for object in scene.objects() {
        let pose = object.pose;
        match object.kind {
            ObjectKind::Box => {
                let model = ObjectRect::new(pose.position_m, pose.yaw_rad, 0.4, 0.3);
                painter.add(Shape::convex_polygon(
                    outline(&model),
                    Color32::from_rgb(196, 148, 84),
                    Stroke::new(1.0, Color32::from_rgb(90, 60, 20)),
                ));
                painter.add(Shape::closed_line(
                    outline(&object.rect()),
                    Stroke::new(1.0, Color32::from_rgb(196, 148, 84)),
                ));
            }
            ObjectKind::BotCar => {
                painter.add(Shape::convex_polygon(
                    outline(&object.rect()),
                    Color32::from_rgb(70, 110, 220),
                    Stroke::new(1.0, Color32::BLACK),
                ));
                let (sin, cos) = pose.yaw_rad.sin_cos();
                let nose = pose.position_m + DVec2::new(cos, sin) * 0.16;
                painter.circle_filled(transform.apply(nose), 2.5, Color32::WHITE);
            }
        }
    }
}

/// Where the episode crashed: a red cross at the car's front point.
fn draw_crash(painter: &egui::Painter, transform: &ScreenFromWorld, at_m: DVec2, text: Color32) {
    let c = transform.apply(at_m);
    let red = Color32::from_rgb(220, 40, 40);
    for d in [vec2(7.0, 7.0), vec2(7.0, -7.0)] {
        painter.line_segment([c - d, c + d], Stroke::new(3.0, red));
    }
    painter.text(
        c + vec2(9.0, -9.0),
        egui::Align2::LEFT_BOTTOM,
        "crashed",
        egui::FontId::proportional(12.0),
        text,
    );
}

/// The overlay switches, in a row above the view.
fn overlay_controls(
    ui: &mut egui::Ui,
    view: &mut TrackViewState,
    pure_pursuit: bool,
    racing_line: Option<&LiveRacingLine>,
) {
    // On the panel colour: the central panel has no frame, and the bare window background
    // is dark in both themes.
    egui::Frame::new()
        .fill(ui.visuals().panel_fill)
        .inner_margin(egui::Margin::symmetric(6, 2))
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            overlay_row(ui, view, pure_pursuit);
            if let Some(shown) = racing_line.filter(|_| view.show_racing_line) {
                ui.label(racing_line_summary(shown)).on_hover_text(format!(
                    "Computed in {:.0} ms. The estimate assumes a driver that holds the line; \
                     the simulated driver on it corners at half the grip \
                     (`simulate --driver racing-line`)",
                    shown.compute_ms
                ));
            }
        });
}

fn overlay_row(ui: &mut egui::Ui, view: &mut TrackViewState, pure_pursuit: bool) {
    ui.horizontal(|ui| {
        ui.label("Centre line:");
        for (value, label, hint) in [
            (CentreColour::Plain, "plain", "The dashed centre line only"),
            (
                CentreColour::Curvature,
                "curvature",
                "Coloured by |κ| of the design's curvature estimator: white on straights, red \
                 at the sharpest turn (1/m)",
            ),
            (
                CentreColour::Segments,
                "straight / curve",
                "Blue where |κ| is below the design's segment threshold (a straight), orange \
                 where it is at or above it (a curve)",
            ),
        ] {
            ui.selectable_value(&mut view.centre_colour, value, label)
                .on_hover_text(hint);
        }
        ui.checkbox(&mut view.show_racing_line, "Show racing line")
            .on_hover_text(
                "The fastest line the calibrated car holds 0.1155 m inside both borders (all \
                 four wheels on the road), coloured by its speed: blue slow, red fast. Its \
                 estimated lap from a standing start is shown beside the centre line's under \
                 the same car and the action space's speeds (`reward-studio raceline`)",
            );
        ui.add_enabled(
            pure_pursuit,
            egui::Checkbox::new(&mut view.show_lookahead, "Look-ahead point"),
        )
        .on_hover_text(
            "The centre-line point pure pursuit steers at, from the rear axle of the car shown",
        );
    });
}

/// The centre line coloured by curvature or by segment, under the dashed line.
fn draw_centre_colour(
    painter: &egui::Painter,
    centre: &[Pos2],
    mode: CentreColour,
    extras: &Extras<'_>,
    width: f32,
) {
    let kappa = extras.curvature_per_m;
    if mode == CentreColour::Plain || kappa.len() != centre.len() {
        return;
    }
    let k_max = kappa.iter().fold(0.0f64, |m, k| m.max(k.abs())).max(1e-9);
    for (i, w) in centre.windows(2).enumerate() {
        // A segment takes the larger |κ| of its two waypoints.
        let k = kappa[i].abs().max(kappa[i + 1].abs());
        let colour = match mode {
            CentreColour::Curvature => {
                let t = (k / k_max).clamp(0.0, 1.0) as f32;
                let fade = |c: f32| (255.0 - t * (255.0 - c)) as u8;
                Color32::from_rgb(fade(220.0), fade(40.0), fade(40.0))
            }
            _ if k >= extras.curve_threshold_per_m => Color32::from_rgb(240, 150, 40),
            _ => Color32::from_rgb(70, 140, 230),
        };
        painter.line_segment([w[0], w[1]], Stroke::new(width, colour));
    }
}

/// A chequered bar across the road at waypoint 0, and an arrow showing the driving direction.
pub(super) fn draw_start_line(
    painter: &egui::Painter,
    inner: &[Pos2],
    outer: &[Pos2],
    centre: &[Pos2],
) {
    let (Some(a), Some(b)) = (inner.first(), outer.first()) else {
        return;
    };
    let across = *b - *a;
    let len = across.length();
    if len < 1.0 {
        return;
    }
    let along = vec2(-across.y, across.x) / len * (len / 12.0).max(2.0);
    let squares = 8;
    for k in 0..squares {
        let t0 = k as f32 / squares as f32;
        let t1 = (k + 1) as f32 / squares as f32;
        for (row, offset) in [(0, Vec2::ZERO), (1, along)] {
            let colour = if (k + row) % 2 == 0 {
                Color32::WHITE
            } else {
                Color32::BLACK
            };
            let p0 = *a + across * t0 + offset - along / 2.0;
            let p1 = *a + across * t1 + offset - along / 2.0;
            let quad = vec![p0, p1, p1 + along, p0 + along];
            painter.add(Shape::convex_polygon(quad, colour, Stroke::NONE));
        }
    }
    // Direction arrow from waypoint 0 towards the next distinct waypoint.
    if let Some(next) = centre.iter().skip(1).find(|p| p.distance(centre[0]) > 0.5) {
        let dir = (*next - centre[0]).normalized() * (len * 0.6).clamp(12.0, 60.0);
        painter.arrow(
            centre[0] + dir * 0.3,
            dir,
            Stroke::new(2.5, Color32::from_rgb(255, 80, 80)),
        );
    }
}

/// The range a heatmap's colours span: its values' 2nd to 98th percentile (one outlier cell
/// does not wash out the rest); `None` without values. Counts start at 0.
pub fn heat_range(values: &[(usize, f64)], counts: bool) -> Option<(f64, f64)> {
    let mut sorted: Vec<f64> = values
        .iter()
        .map(|(_, v)| *v)
        .filter(|v| v.is_finite())
        .collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let low = if counts { 0.0 } else { at(0.02) };
    let high = at(0.98).max(low + 1e-9);
    Some((low, high))
}

/// A run's heatmap: one square per cell that has a value, coloured low (blue) to high (green),
/// with the range written in the lower right corner.
fn draw_heatmap(
    painter: &egui::Painter,
    transform: &ScreenFromWorld,
    heat: Heat<'_>,
    rect: Rect,
    text_colour: Color32,
) {
    use crate::analysis::run::HeatLayer;
    let values = heat.maps.values(heat.layer);
    let counts = matches!(
        heat.layer,
        HeatLayer::Density | HeatLayer::OffTrack | HeatLayer::Crashes
    );
    let Some((low, high)) = heat_range(&values, counts) else {
        return;
    };
    let half = heat.maps.cell_m / 2.0;
    let mut mesh = Mesh::default();
    for (k, v) in &values {
        let centre = heat.maps.centre_m(*k);
        let a = transform.apply(centre + DVec2::new(-half, half));
        let b = transform.apply(centre + DVec2::new(half, -half));
        let colour = reward_colour((v - low) / (high - low)).gamma_multiply(0.85);
        mesh.add_colored_rect(Rect::from_two_pos(a, b), colour);
    }
    painter.add(Shape::mesh(mesh));
    let unit = match heat.layer {
        HeatLayer::Density => " steps",
        HeatLayer::OffTrack => " exits",
        HeatLayer::Crashes => " crashes",
        HeatLayer::Speed => " m/s",
        HeatLayer::RewardLogged | HeatLayer::RewardRescored => "",
    };
    painter.text(
        rect.right_bottom() + vec2(-16.0, -16.0),
        egui::Align2::RIGHT_BOTTOM,
        format!(
            "{}: {low:.2}–{high:.2}{unit} (blue to green)",
            heat.layer.label()
        ),
        egui::FontId::proportional(12.0),
        text_colour,
    );
}

/// The reward landscape over the road: the probes' grid as a mesh, each vertex coloured by
/// what its probe pays, from the lowest (blue) to the highest (green), with the range written
/// in the lower left corner above the scale bar.
fn draw_landscape(
    painter: &egui::Painter,
    transform: &ScreenFromWorld,
    paid: &crate::app::live::audit::PaidLandscape,
    rect: Rect,
    text_colour: Color32,
) {
    let grid = &paid.grid;
    let (stations, shares) = (grid.stations_m.len(), grid.shares.len());
    if stations < 2 || shares < 2 || paid.values.len() != stations * shares {
        return;
    }
    let Some((low, high)) = crate::analysis::landscape::finite_range(&paid.values) else {
        return;
    };
    let span = (high - low).max(1e-12);
    let mut mesh = Mesh::default();
    for (probe, value) in grid.probes.iter().zip(&paid.values) {
        let colour = reward_colour((value - low) / span).gamma_multiply(0.85);
        mesh.colored_vertex(transform.apply(probe.point_m), colour);
    }
    let at = |i: usize, j: usize| (i % stations * shares + j) as u32;
    // Round the lap: the last station joins the first.
    for i in 0..stations {
        for j in 0..shares - 1 {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            mesh.add_triangle(a, b, c);
            mesh.add_triangle(a, c, d);
        }
    }
    painter.add(Shape::mesh(mesh));
    painter.text(
        rect.left_bottom() + vec2(16.0, -40.0),
        egui::Align2::LEFT_BOTTOM,
        format!(
            "One step's reward at {:.2} m/s, heading {:+.0}°: {low:.3} (blue) to {high:.3} (green)",
            paid.settings.speed_mps, paid.settings.heading_offset_deg
        ),
        egui::FontId::proportional(12.0),
        text_colour,
    );
}

/// A "1 m" (or 5 m, 10 m) scale bar in the bottom-left corner, so the drawing reads to scale.
pub(super) fn draw_scale_bar(
    painter: &egui::Painter,
    rect: Rect,
    points_per_m: f64,
    colour: Color32,
) {
    let metres = [0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0]
        .into_iter()
        .find(|m| m * points_per_m >= 60.0)
        .unwrap_or(50.0);
    let len = (metres * points_per_m) as f32;
    let start = rect.left_bottom() + vec2(16.0, -16.0);
    let end = start + vec2(len, 0.0);
    let stroke = Stroke::new(2.0, colour);
    painter.line_segment([start, end], stroke);
    painter.line_segment([start, start - vec2(0.0, 6.0)], stroke);
    painter.line_segment([end, end - vec2(0.0, 6.0)], stroke);
    painter.text(
        start + vec2(len / 2.0, -8.0),
        egui::Align2::CENTER_BOTTOM,
        if metres < 1.0 {
            format!("{:.0} cm", metres * 100.0)
        } else {
            format!("{metres:.0} m")
        },
        egui::FontId::proportional(12.0),
        colour,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screen_from_world_round_trips_and_flips_y() {
        let rect = Rect::from_min_size(pos2(10.0, 20.0), vec2(400.0, 300.0));
        let bounds = (DVec2::new(-2.0, -1.0), DVec2::new(2.0, 1.0));
        let t = ScreenFromWorld::new(rect, bounds, &TrackViewState::default());
        // Fit: 4 m wide into 400 pt, 2 m into 300 pt → 100 pt/m, times the margin.
        assert!((t.points_per_m() - 92.0).abs() < 1e-9);
        assert_eq!(t.apply(DVec2::ZERO), rect.center());
        let up = t.apply(DVec2::new(0.0, 1.0));
        assert!(up.y < rect.center().y, "world +y is screen up");
        let p = DVec2::new(1.25, -0.5);
        assert!((t.invert(t.apply(p)) - p).length() < 1e-5);
    }
}
