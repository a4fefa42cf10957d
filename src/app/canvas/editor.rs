//! The track editor: click control points of a closed spline, drag them, insert and delete,
//! set the width (global or per point), see crossings and too-tight turns at once, and save
//! the result as our JSON track or a DeepRacer `.npy`. A valid drawing is the track in use
//! from the moment it is valid, so the car drives it and the plots follow every change.

use egui::{Color32, Rect, Sense, Stroke, pos2, vec2};
use glam::DVec2;

use super::track_view::{self, Palette, ScreenFromWorld, TrackViewState};
use crate::app::command::Command;
use crate::app::history::UndoState;
pub use crate::app::live::drawing::{DrawingStatus, file_name};
use crate::app::live::racing_line::LiveRacingLine;
use crate::track::Track;
use crate::track::drawn::{DrawnTrack, SPACING_RANGE_M, WIDTH_RANGE_M};

pub use crate::app::state::DEFAULT_FRAME_M;

/// Points within this many screen points of the pointer are hit.
const HIT_RADIUS: f32 = 10.0;

/// The area the editor shows at zoom 1 for a drawing: its points with 2 m around them, at
/// least the default frame's size.
pub fn frame_for(drawn: &DrawnTrack) -> [f64; 4] {
    if drawn.controls.is_empty() {
        return DEFAULT_FRAME_M;
    }
    let (lo, hi) = drawn
        .positions_m()
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let centre = (lo + hi) / 2.0;
    let half = ((hi - lo) / 2.0 + DVec2::splat(2.0)).max(DVec2::new(7.0, 5.0));
    [
        centre.x - half.x,
        centre.y - half.y,
        centre.x + half.x,
        centre.y + half.y,
    ]
}

/// A file stem for the drawing's downloads: letters, digits and `_` only.
pub fn file_stem(name: &str) -> String {
    let stem: String = name
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    let stem = stem.trim_matches('_').to_owned();
    if stem.is_empty() {
        "drawn_track".to_owned()
    } else {
        stem
    }
}

/// The pointer state of the editor (not saved).
#[derive(Clone, Debug, Default)]
pub struct EditorUi {
    pub selected: Option<usize>,
    /// The point being dragged.
    pub dragging: Option<usize>,
}

/// The drawing and what the editor knows of it.
#[derive(Clone, Copy)]
pub struct Drawing<'a> {
    pub drawn: &'a DrawnTrack,
    pub status: &'a DrawingStatus,
}

/// The editor's side panel: name, widths, the selected point, checks, saving.
pub fn panel(
    ui: &mut egui::Ui,
    current: Option<(&str, &Track)>,
    Drawing { drawn, status }: Drawing<'_>,
    editor: &mut EditorUi,
    undo: &UndoState,
    racing_line: (bool, Option<&LiveRacingLine>),
    commands: &mut Vec<Command>,
) {
    header(ui, current, editor, commands);
    let mut next = drawn.clone();
    let gesture = drawing_settings(ui, &mut next);
    selected_point(ui, &mut next, drawn.width_m, editor);
    if next != *drawn {
        commands.push(Command::SetDrawn {
            drawn: Box::new(next),
            gesture,
        });
    }
    ui.separator();
    undo_row(ui, drawn, undo, editor, commands);
    checks(ui, drawn, status);
    racing_line_row(ui, racing_line, commands);
    save_row(ui, status, commands);
}

/// "Show racing line" and, when it is shown, its lap beside the centre line's.
fn racing_line_row(
    ui: &mut egui::Ui,
    (shown, line): (bool, Option<&LiveRacingLine>),
    commands: &mut Vec<Command>,
) {
    let mut on = shown;
    ui.checkbox(&mut on, "Show racing line").on_hover_text(
        "The fastest line the car holds on the drawing, coloured by speed (blue slow, red \
         fast); while you drag it follows at most every 0.3 s, and once the drawing is still",
    );
    if on != shown {
        commands.push(Command::ShowRacingLine(on));
    }
    if let Some(line) = line.filter(|_| shown) {
        ui.label(track_view::racing_line_summary(line));
    }
}

/// The heading, "Done", the help text and "Start from" the track in use.
fn header(
    ui: &mut egui::Ui,
    current: Option<(&str, &Track)>,
    editor: &mut EditorUi,
    commands: &mut Vec<Command>,
) {
    ui.horizontal(|ui| {
        ui.heading("Track editor");
        if ui
            .button("Done")
            .on_hover_text("Back to the track view (the drawing stays the track in use)")
            .clicked()
        {
            commands.push(Command::SetEditing(false));
        }
    });
    ui.label(
        egui::RichText::new(
            "Click to add a point (the first is the start line; the order is the driving \
             direction). Shift-click inserts into the nearest stretch. Drag a point to move \
             it; right-click it or press Delete to remove it. Drag the background to pan, \
             scroll to zoom, double-click to fit.",
        )
        .small()
        .weak(),
    );
    if let Some((name, track)) = current
        && ui
            .button(format!("Start from {name}"))
            .on_hover_text(
                "Replace the drawing with control points about 1.5 m apart along the track in use, with its widths: a start for editing an official shape (undoable)",
            )
            .clicked()
    {
        commands.push(Command::SetDrawn {
            drawn: Box::new(DrawnTrack::following(
                track,
                &format!("{name} copy"),
                1.5,
            )),
            gesture: false,
        });
        commands.push(Command::FitEditorView);
        editor.selected = None;
    }
}

/// Name, width and waypoint spacing of `next`; true while the pointer is down or the name has focus (one undo step).
fn drawing_settings(ui: &mut egui::Ui, next: &mut DrawnTrack) -> bool {
    let mut gesture = ui.input(|i| i.pointer.any_down());
    ui.horizontal(|ui| {
        let label = ui.label("Name");
        let response = ui
            .add(egui::TextEdit::singleline(&mut next.name).desired_width(160.0))
            .labelled_by(label.id);
        gesture |= response.has_focus();
    });
    ui.add(
        egui::Slider::new(&mut next.width_m, WIDTH_RANGE_M.0..=WIDTH_RANGE_M.1)
            .text("Width (m)")
            .fixed_decimals(2),
    )
    .on_hover_text(
        "Road width w, border to border, wherever a point has no width of its own: the \
         borders sit at ±w/2 along the centre line's normal (m)",
    );
    ui.add(
        egui::Slider::new(&mut next.spacing_m, SPACING_RANGE_M.0..=SPACING_RANGE_M.1)
            .text("Waypoint spacing (m)")
            .fixed_decimals(2),
    )
    .on_hover_text(
        "The spline is resampled to waypoints this far apart along the centre line: \
         N = round(L / spacing). re:Invent 2018 has 0.15 m (m)",
    );
    gesture
}

/// The selected point of `next`: its position, its own width, Delete.
fn selected_point(
    ui: &mut egui::Ui,
    next: &mut DrawnTrack,
    default_width_m: f64,
    editor: &mut EditorUi,
) {
    let selected = editor.selected.filter(|i| *i < next.controls.len());
    if let Some(i) = selected {
        ui.separator();
        ui.label(format!(
            "Point {i}{}",
            if i == 0 { " (start line)" } else { "" }
        ));
        let point = &mut next.controls[i];
        ui.horizontal(|ui| {
            ui.add(
                egui::DragValue::new(&mut point.x_m)
                    .speed(0.01)
                    .prefix("x ")
                    .suffix(" m"),
            )
            .on_hover_text("The point's x (m)");
            ui.add(
                egui::DragValue::new(&mut point.y_m)
                    .speed(0.01)
                    .prefix("y ")
                    .suffix(" m"),
            )
            .on_hover_text("The point's y (m)");
        });
        let mut own = point.width_m.is_some();
        if ui
            .checkbox(&mut own, "Own width")
            .on_hover_text(
                "Give this point a width of its own; the width blends linearly to the \
                 neighbours' along the spline",
            )
            .changed()
        {
            point.width_m = own.then_some(default_width_m);
        }
        if let Some(w) = &mut point.width_m {
            ui.add(
                egui::Slider::new(w, WIDTH_RANGE_M.0..=WIDTH_RANGE_M.1)
                    .text("Point width (m)")
                    .fixed_decimals(2),
            )
            .on_hover_text("Road width at this point, border to border (m)");
        }
        if ui
            .button("Delete point")
            .on_hover_text("Remove this point (or right-click it, or press Delete)")
            .clicked()
        {
            next.controls.remove(i);
            editor.selected = None;
        }
    }
}

/// Undo, redo and clear the drawing.
fn undo_row(
    ui: &mut egui::Ui,
    drawn: &DrawnTrack,
    undo: &UndoState,
    editor: &mut EditorUi,
    commands: &mut Vec<Command>,
) {
    ui.horizontal(|ui| {
        if ui
            .add_enabled(undo.can_undo, egui::Button::new("Undo drawing"))
            .on_hover_text("Undo the last change of the drawing (Ctrl+Z)")
            .clicked()
        {
            commands.push(Command::UndoDrawing);
        }
        if ui
            .add_enabled(undo.can_redo, egui::Button::new("Redo drawing"))
            .on_hover_text("Redo (Ctrl+Shift+Z or Ctrl+Y)")
            .clicked()
        {
            commands.push(Command::RedoDrawing);
        }
        if ui
            .add_enabled(!drawn.controls.is_empty(), egui::Button::new("Clear"))
            .on_hover_text("Remove every point (undoable)")
            .clicked()
        {
            commands.push(Command::SetDrawn {
                drawn: Box::new(DrawnTrack {
                    controls: Vec::new(),
                    ..drawn.clone()
                }),
                gesture: false,
            });
            editor.selected = None;
        }
    });
}

/// What the drawing is (or why it is not a track yet) and its warnings.
fn checks(ui: &mut egui::Ui, drawn: &DrawnTrack, status: &DrawingStatus) {
    match (&status.error, &status.track) {
        (Some(error), _) => {
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
        (None, Some(track)) => {
            ui.label(format!(
                "{} control points, {}",
                drawn.controls.len(),
                track.summary()
            ));
        }
        _ => {}
    }
    for warning in &status.warnings {
        ui.colored_label(ui.visuals().warn_fg_color, format!("Warning: {warning}"));
    }
}

/// The downloads: our JSON track and a DeepRacer route file.
fn save_row(ui: &mut egui::Ui, status: &DrawingStatus, commands: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let ok = status.track.is_some();
        if ui
            .add_enabled(ok, egui::Button::new("Save JSON"))
            .on_hover_text("Our JSON track format (the three polylines); drop it back to load it")
            .clicked()
        {
            commands.push(Command::SaveDrawing { npy: false });
        }
        if ui
            .add_enabled(ok, egui::Button::new("Save .npy"))
            .on_hover_text(
                "A DeepRacer route file: shape (N, 6), centre, inner and outer x, y, the first \
                 row repeated at the end",
            )
            .clicked()
        {
            commands.push(Command::SaveDrawing { npy: true });
        }
    });
}

/// The editor's canvas in the centre of the window.
pub fn view(
    ui: &mut egui::Ui,
    Drawing { drawn, status }: Drawing<'_>,
    state_view: &mut TrackViewState,
    frame_m: [f64; 4],
    editor: &mut EditorUi,
    racing_line: Option<&LiveRacingLine>,
    commands: &mut Vec<Command>,
) {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    response
        .widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "Track editor canvas"));
    let canvas = Canvas {
        response: &response,
        rect,
        bounds: (
            DVec2::new(frame_m[0], frame_m[1]),
            DVec2::new(frame_m[2], frame_m[3]),
        ),
    };
    let transform = edit(ui, &canvas, drawn, state_view, editor, commands);
    paint(ui, &response, rect, &transform, drawn, status, editor);
    if let Some(line) = racing_line.filter(|_| status.track.is_some()) {
        track_view::draw_racing_line(&ui.painter_at(rect), &transform, line, 1.5);
    }
}

/// The editor's canvas this frame: its response, its rectangle and the area it shows at
/// zoom 1 (min, max in metres).
struct Canvas<'a> {
    response: &'a egui::Response,
    rect: Rect,
    bounds: (DVec2, DVec2),
}

/// What the pointer and the keys do to the drawing: drag a point, click to add (shift:
/// insert), right-click or Delete to remove, drag the background to pan, scroll to zoom,
/// double-click to fit. The view's transform after the navigation.
fn edit(
    ui: &mut egui::Ui,
    canvas: &Canvas<'_>,
    drawn: &DrawnTrack,
    state_view: &mut TrackViewState,
    editor: &mut EditorUi,
    commands: &mut Vec<Command>,
) -> ScreenFromWorld {
    let Canvas {
        response,
        rect,
        bounds,
    } = *canvas;
    let before = ScreenFromWorld::new(rect, bounds, state_view);
    let hit = |pos: egui::Pos2| {
        drawn
            .controls
            .iter()
            .enumerate()
            .map(|(i, c)| (i, before.apply(c.position_m()).distance(pos)))
            .filter(|(_, d)| *d <= HIT_RADIUS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    };
    if response.drag_started() {
        editor.dragging = ui.input(|i| i.pointer.press_origin()).and_then(hit);
        if editor.dragging.is_some() {
            editor.selected = editor.dragging;
        }
    }
    if response.double_clicked() {
        commands.push(Command::FitEditorView);
    }
    let pan = response.dragged() && editor.dragging.is_none();
    let transform = track_view::navigate(ui, response, rect, bounds, state_view, pan);
    let snap = |p: DVec2| (p * 100.0).round() / 100.0;
    if let (Some(i), true, Some(pos)) = (
        editor.dragging,
        response.dragged(),
        response.interact_pointer_pos(),
    ) && i < drawn.controls.len()
    {
        let p = snap(transform.invert(pos));
        let mut next = drawn.clone();
        (next.controls[i].x_m, next.controls[i].y_m) = (p.x, p.y);
        if next != *drawn {
            commands.push(Command::SetDrawn {
                drawn: Box::new(next),
                gesture: true,
            });
        }
    }
    if response.drag_stopped() {
        editor.dragging = None;
    }
    if response.clicked()
        && let Some(pos) = response.interact_pointer_pos()
    {
        match hit(pos) {
            Some(i) => editor.selected = Some(i),
            None => {
                let p = snap(transform.invert(pos));
                let mut next = drawn.clone();
                let index = if ui.input(|i| i.modifiers.shift) {
                    next.insert_nearest(p)
                } else {
                    next.push(p.x, p.y);
                    next.controls.len() - 1
                };
                editor.selected = Some(index);
                commands.push(Command::SetDrawn {
                    drawn: Box::new(next),
                    gesture: false,
                });
            }
        }
    }
    let remove = |i: usize, editor: &mut EditorUi, commands: &mut Vec<Command>| {
        let mut next = drawn.clone();
        next.controls.remove(i);
        editor.selected = None;
        commands.push(Command::SetDrawn {
            drawn: Box::new(next),
            gesture: false,
        });
    };
    if response.secondary_clicked()
        && let Some(i) = response.interact_pointer_pos().and_then(hit)
    {
        remove(i, editor, commands);
    }
    if let Some(i) = editor.selected.filter(|i| *i < drawn.controls.len())
        && !ui.ctx().egui_wants_keyboard_input()
        && ui.input(|inp| {
            inp.key_pressed(egui::Key::Delete) || inp.key_pressed(egui::Key::Backspace)
        })
    {
        remove(i, editor, commands);
    }
    transform
}

/// The drawing: the road it makes (red while it is not a track), the marks of its warnings,
/// the control points in driving order, the hints and the pointer's coordinates.
fn paint(
    ui: &egui::Ui,
    response: &egui::Response,
    rect: Rect,
    transform: &ScreenFromWorld,
    drawn: &DrawnTrack,
    status: &DrawingStatus,
    editor: &EditorUi,
) {
    let palette = Palette::new(ui.visuals().dark_mode);
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, palette.ground);
    draw_grid(&painter, transform, rect, ui.visuals().dark_mode);
    if let Some(lines) = &status.polylines {
        let to_screen = |pts: &[DVec2]| pts.iter().map(|p| transform.apply(*p)).collect::<Vec<_>>();
        let (inner, outer, centre) = (
            to_screen(&lines.inner_m),
            to_screen(&lines.outer_m),
            to_screen(&lines.centre_m),
        );
        let mut road_palette = Palette::new(ui.visuals().dark_mode);
        if status.track.is_none() {
            road_palette.road = Color32::from_rgb(120, 60, 60);
        }
        track_view::draw_road(
            &painter,
            &road_palette,
            &inner,
            &outer,
            track_view::border_width_of(transform),
        );
        track_view::draw_centre_line(&painter, &palette, &centre);
        track_view::draw_start_line(&painter, &inner, &outer, &centre);
        for k in &status.marks {
            if let Some(p) = centre.get(*k) {
                painter.circle_stroke(*p, 9.0, Stroke::new(2.5, Color32::from_rgb(255, 70, 50)));
            }
        }
    }
    // The control polygon, faint, then the points numbered in driving order.
    let points: Vec<egui::Pos2> = drawn
        .positions_m()
        .iter()
        .map(|p| transform.apply(*p))
        .collect();
    let faint = Stroke::new(1.0, palette.highlight.gamma_multiply(0.5));
    for w in points.windows(2) {
        painter.line_segment([w[0], w[1]], faint);
    }
    let text = ui.visuals().text_color();
    for (i, p) in points.iter().enumerate() {
        let (radius, fill) = if i == 0 {
            (8.0, Color32::from_rgb(60, 200, 90))
        } else {
            (6.0, palette.highlight)
        };
        painter.circle(*p, radius, fill, Stroke::new(1.5, Color32::BLACK));
        if editor.selected == Some(i) {
            painter.circle_stroke(*p, radius + 4.0, Stroke::new(2.0, text));
        }
        painter.text(
            *p + vec2(9.0, -9.0),
            egui::Align2::LEFT_BOTTOM,
            i.to_string(),
            egui::FontId::proportional(12.0),
            text,
        );
    }
    if drawn.controls.len() < 3 {
        painter.text(
            rect.center_top() + vec2(0.0, 24.0),
            egui::Align2::CENTER_TOP,
            format!(
                "Click to place point {} of at least 3",
                drawn.controls.len() + 1
            ),
            egui::FontId::proportional(16.0),
            text,
        );
    }
    track_view::draw_scale_bar(&painter, rect, transform.points_per_m(), text);
    if let Some(pos) = response.hover_pos() {
        let p = transform.invert(pos);
        painter.text(
            rect.right_bottom() + vec2(-12.0, -12.0),
            egui::Align2::RIGHT_BOTTOM,
            format!("x = {:.2} m, y = {:.2} m", p.x, p.y),
            egui::FontId::monospace(12.0),
            text,
        );
    }
}

/// Lines every metre (every 5 m stronger), clipped to the view.
fn draw_grid(painter: &egui::Painter, transform: &ScreenFromWorld, rect: egui::Rect, dark: bool) {
    let ppm = transform.points_per_m();
    let step_m = if ppm < 8.0 { 5.0 } else { 1.0 };
    let lo = transform.invert(rect.left_bottom());
    let hi = transform.invert(rect.right_top());
    let base = if dark { 255 } else { 0 };
    let colour = |strong: bool| {
        Color32::from_rgba_unmultiplied(base, base, base, if strong { 40 } else { 18 })
    };
    let mut x = (lo.x / step_m).floor() * step_m;
    while x <= hi.x {
        let sx = transform.apply(DVec2::new(x, 0.0)).x;
        let strong = (x / 5.0).round() * 5.0 == x;
        painter.line_segment(
            [pos2(sx, rect.top()), pos2(sx, rect.bottom())],
            Stroke::new(1.0, colour(strong)),
        );
        x += step_m;
    }
    let mut y = (lo.y / step_m).floor() * step_m;
    while y <= hi.y {
        let sy = transform.apply(DVec2::new(0.0, y)).y;
        let strong = (y / 5.0).round() * 5.0 == y;
        painter.line_segment(
            [pos2(rect.left(), sy), pos2(rect.right(), sy)],
            Stroke::new(1.0, colour(strong)),
        );
        y += step_m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deepracer::action_space::ActionSpace;

    #[test]
    fn file_stems_are_safe() {
        assert_eq!(file_stem("My loop #2"), "my_loop__2");
        assert_eq!(file_stem("  "), "drawn_track");
        assert_eq!(file_name(" Kidney "), "Kidney (drawn)");
        assert_eq!(file_name(" "), "Unnamed track (drawn)");
    }

    #[test]
    fn the_frame_holds_the_points_with_room_around() {
        assert_eq!(frame_for(&DrawnTrack::default()), DEFAULT_FRAME_M);
        let mut d = DrawnTrack::default();
        d.push(0.0, 0.0);
        d.push(30.0, 2.0);
        let [x0, y0, x1, y1] = frame_for(&d);
        assert!(x0 <= -2.0 && x1 >= 32.0 && y1 - y0 >= 10.0);
    }

    #[test]
    fn the_status_of_a_drawing_names_its_problem() {
        let mut d = DrawnTrack::default();
        d.push(0.0, 0.0);
        let status = DrawingStatus::of(&d, &ActionSpace::default());
        assert_eq!(
            status.error.as_deref(),
            Some("1 control point: a closed track needs at least 3")
        );
        for (x, y) in [(6.0, 0.0), (6.0, 4.0), (0.0, 4.0)] {
            d.push(x, y);
        }
        let status = DrawingStatus::of(&d, &ActionSpace::default());
        assert!(
            status.track.is_some() && status.error.is_none(),
            "{:?}",
            status.error
        );
        assert!(status.warnings.is_empty(), "{:?}", status.warnings);
    }
}
