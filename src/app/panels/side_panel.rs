//! The designer panel on the left. For now: the track picker and the facts of the track in use.

use crate::app::command::Command;
use crate::app::live::LoadedTrack;
use crate::app::panels::PanelContext;
use crate::app::state::State;
use crate::track::catalog;

/// The track section: the picker, the track's facts and options, its official description.
pub fn show(ui: &mut egui::Ui, cx: &PanelContext<'_>, commands: &mut Vec<Command>) {
    let (state, track) = (cx.state, &cx.live.track);
    ui.add_space(4.0);
    track_picker(ui, state, track, commands);
    ui.add_space(6.0);
    track_facts(ui, track);
    track_options(ui, state, commands);
    let description = official_description(&track.description);
    if !description.is_empty() {
        ui.add_space(4.0);
        ui.label(egui::RichText::new(description).small().weak());
    }
}

/// A searchable list of all built-in tracks by official name.
fn track_picker(
    ui: &mut egui::Ui,
    state: &State,
    track: &LoadedTrack,
    commands: &mut Vec<Command>,
) {
    let filter_id = ui.scope_id().with("track_filter");
    let mut filter: String = ui.data_mut(|d| d.get_temp(filter_id).unwrap_or_default());
    egui::ComboBox::from_label("Track")
        .selected_text(&track.name)
        .width(ui.available_width() - 48.0)
        .height(400.0)
        .show_ui(ui, |ui| {
            ui.add(
                egui::TextEdit::singleline(&mut filter)
                    .hint_text("Search by name or id")
                    .desired_width(f32::INFINITY),
            );
            let needle = filter.to_lowercase();
            for entry in catalog::entries() {
                let name = entry.display_name();
                if !needle.is_empty()
                    && !name.to_lowercase().contains(&needle)
                    && !entry.file_stem.to_lowercase().contains(&needle)
                {
                    continue;
                }
                let selected = state.track.builtin_stem() == Some(entry.file_stem);
                if ui
                    .selectable_label(selected, name)
                    .on_hover_text(entry.file_stem)
                    .clicked()
                    && !selected
                {
                    commands.push(Command::SelectTrack(entry.file_stem.to_owned()));
                }
            }
        });
    ui.data_mut(|d| d.insert_temp(filter_id, filter));
}

fn track_facts(ui: &mut egui::Ui, track: &LoadedTrack) {
    let t = &track.track;
    let k_max = track
        .curvature_per_m
        .iter()
        .fold(0.0f64, |m, k| m.max(k.abs()));
    egui::Grid::new("track_facts")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            if track.is_builtin {
                ui.label("Id")
                    .on_hover_text("The simulator's WORLD_NAME (with _cw/_ccw)");
            } else {
                ui.label("File");
            }
            ui.monospace(&track.id);
            ui.end_row();
            ui.label("Length")
                .on_hover_text("Centre-line length L, as the simulator's track_len");
            ui.label(format!("{:.3} m", t.length_m()));
            ui.end_row();
            ui.label("Width")
                .on_hover_text("Inner-to-outer border distance, same row");
            ui.label(format!("{} m", t.width_label_m()));
            ui.end_row();
            ui.label("Direction");
            ui.label(track.direction_label());
            ui.end_row();
            ui.label("Waypoints")
                .on_hover_text("len(params[\"waypoints\"]), closing copy included");
            ui.label(t.waypoints_m().len().to_string());
            ui.end_row();
            ui.label("Tightest turn")
                .on_hover_text("Smallest radius 1/|κ| of the centre line (Menger estimator)");
            if k_max > 0.0 {
                ui.label(format!("{:.2} m radius", 1.0 / k_max));
            } else {
                ui.label("straight");
            }
            ui.end_row();
        });
}

/// Direction and waypoint switches, and how to bring a track of one's own.
fn track_options(ui: &mut egui::Ui, state: &State, commands: &mut Vec<Command>) {
    let mut reverse = state.reverse;
    if ui
        .checkbox(&mut reverse, "Drive in reverse")
        .on_hover_text(
            "REVERSE_DIR: all three polylines reversed and params[\"is_reversed\"] = True. \
             For a two-way track, picking its other direction is what the console does instead.",
        )
        .changed()
    {
        commands.push(Command::SetReverse(reverse));
    }
    let mut drop = state.drop_duplicate_waypoints;
    if ui
        .checkbox(&mut drop, "Drop duplicate waypoints")
        .on_hover_text(
            "The community simulator (since 2026-03-12) drops rows within 1e-9 m of the previous \
             one, so N shrinks by one and later indices shift. AWS and DeepRacer-on-AWS keep \
             them (off).",
        )
        .changed()
    {
        commands.push(Command::SetDropDuplicateWaypoints(drop));
    }
    if crate::app::io::files::FileInbox::HAS_OPEN_DIALOG {
        ui.horizontal(|ui| {
            if ui.button("Open file...").on_hover_text(OPEN_HINT).clicked() {
                commands.push(Command::OpenFile);
            }
            if ui
                .button("Open folder...")
                .on_hover_text(
                    "A training run as unpacked: every simtrace CSV, log and metrics file \
                     under the folder is read as one run",
                )
                .clicked()
            {
                commands.push(Command::OpenFolder);
            }
        });
    }
    let mut limit_mib = state.unpack_limit_mib;
    ui.horizontal(|ui| {
        let label = ui.label("Unpack at most");
        let changed = ui
            .add(
                egui::DragValue::new(&mut limit_mib)
                    .range(crate::app::state::UNPACK_LIMIT_RANGE_MIB)
                    .speed(16.0)
                    .suffix(" MiB"),
            )
            .labelled_by(label.id)
            .on_hover_text(format!(
                "The most one dropped archive or file (.tar.gz, .zip, .gz, a log) may unpack \
                 to, in MiB: every byte inflated counts, so a zip bomb stops there with an \
                 error naming the limit. Default {} MiB{}.",
                crate::app::state::DEFAULT_UNPACK_LIMIT_MIB,
                if cfg!(target_arch = "wasm32") {
                    " (the page has 4 GiB of memory in all)"
                } else {
                    ""
                }
            ))
            .changed();
        if changed {
            commands.push(Command::SetUnpackLimit(limit_mib));
        }
    });
    // A wrapping label: it must not widen the panel.
    ui.add(
        egui::Label::new(
            egui::RichText::new(
                "Drop files on the window: a .npy route or .json track, a design .json, a \
                 simtrace .csv or log, or a whole run as downloaded (.tar.gz, .zip, several \
                 files), a model_metadata.json, a policy .json.",
            )
            .small()
            .weak(),
        )
        .wrap(),
    );
}

const OPEN_HINT: &str = "A DeepRacer .npy route file or a Reward Studio .json track; a design \
    .json; a simtrace .csv, a robomaker log or a training run's .tar.gz / .zip (analysed, \
    replayed and re-scored; several files picked together are one run); a model_metadata.json \
    (its action space); a policy .json (it drives)";

/// The prose of a tracks.json description, without its "Length: … / Width: …" lines: those are
/// API figures that can be far off (DEEPRACER.md §2.4); the facts above are computed.
fn official_description(text: &str) -> String {
    text.lines()
        .filter(|line| !line.starts_with("Length:") && !line.starts_with("Width:"))
        .collect::<Vec<_>>()
        .join("\n")
        .trim()
        .to_owned()
}
