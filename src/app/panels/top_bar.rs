//! The bar across the top: the app's name, messages, the log being read, the editor, the
//! paper view, the share link and the theme.

use crate::app::command::Command;
use crate::app::message::Message;
use crate::app::state::State;

pub fn top_bar(
    ui: &mut egui::Ui,
    message: Option<&Message>,
    job: Option<(&str, f32)>,
    downloading: Option<String>,
    state: &State,
    commands: &mut Vec<Command>,
) {
    let show_export = state.show_export;
    ui.horizontal(|ui| {
        ui.heading("Reward Studio");
        ui.label(
            egui::RichText::new(concat!("v", env!("CARGO_PKG_VERSION")))
                .small()
                .weak(),
        );
        ui.separator();
        theme_picker(ui);
        if ui
            .button("Fit view")
            .on_hover_text("Show the whole track (or double-click the track)")
            .clicked()
        {
            commands.push(Command::FitView);
        }
        if ui
            .selectable_label(show_export, "Export")
            .on_hover_text("Show the reward_function.py of this design, to copy or download")
            .clicked()
        {
            commands.push(Command::SetShowExport(!show_export));
        }
        if ui
            .selectable_label(state.editing, "Draw track")
            .on_hover_text(
                "The track editor: click control points of a closed smooth curve; the drawing is the track in use as soon as it is valid",
            )
            .clicked()
        {
            commands.push(Command::SetEditing(!state.editing));
        }
        if ui
            .selectable_label(state.show_paper, "Paper")
            .on_hover_text("The paper's five figures, drawn from this design and the live lap")
            .clicked()
        {
            commands.push(Command::SetShowPaper(!state.show_paper));
        }
        if ui
            .selectable_label(state.show_audit, "Audit")
            .on_hover_text(
                "What the reward pays for before any training: a battery of behaviours (the fast \
                 lap, the crawl, the centre line at each speed, weaving, the border lines, \
                 running off, standing still) ranked by the discounted return, the traps found, \
                 and the landscape of one step's reward over the track",
            )
            .clicked()
        {
            commands.push(Command::SetShowAudit(!state.show_audit));
        }
        if ui
            .selectable_label(state.show_bundle, "Train for real")
            .on_hover_text(
                "Hand this training to DeepRacer for Cloud (an experiment folder) or \
                 DeepRacer-on-AWS (its CreateModel request): every value shown, with warnings",
            )
            .clicked()
        {
            commands.push(Command::SetShowBundle(!state.show_bundle));
        }
        link_menu(ui, commands);
        if let Some((file, progress)) = job {
            ui.separator();
            ui.add(
                egui::ProgressBar::new(progress)
                    .desired_width(160.0)
                    .text(format!("Reading {file}: {:.0} %", progress * 100.0)),
            );
            if ui
                .button("Cancel")
                .on_hover_text("Stop reading the log; nothing changes")
                .clicked()
            {
                commands.push(Command::CancelLoad);
            }
        }
        if let Some(tracks) = downloading {
            ui.separator();
            ui.spinner();
            ui.label(format!("Downloading {tracks}…")).on_hover_text(
                "The web app fetches a built-in track from the site the first time it is used; \
                 what you asked for happens once it has come",
            );
        }
        if let Some(message) = message {
            ui.separator();
            let colour = if message.is_error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().text_color()
            };
            ui.colored_label(colour, &message.text);
            if let Some((file, text)) = &message.download
                && ui
                    .small_button(format!("Download {file}"))
                    .on_hover_text(crate::app::io::files::DOWNLOAD_HINT)
                    .clicked()
            {
                commands.push(Command::Download {
                    file: file.clone(),
                    text: text.clone(),
                });
            }
            if ui.small_button("Dismiss").clicked() {
                commands.push(Command::DismissMessage);
            }
        }
    });
}

/// Copy a share link of the current state, or open one (pasted).
fn link_menu(ui: &mut egui::Ui, commands: &mut Vec<Command>) {
    ui.menu_button("Link", |ui| {
        if ui
            .button("Copy link")
            .on_hover_text(
                "A link to this design, action space and track (a drawn track travels with it); opening it restores exactly this state",
            )
            .clicked()
        {
            commands.push(Command::CopyLink);
            ui.close();
        }
        ui.separator();
        let id = ui.scope_id().with("pasted_link");
        let mut text: String = ui.data_mut(|d| d.get_temp(id).unwrap_or_default());
        ui.add(
            egui::TextEdit::singleline(&mut text)
                .hint_text("Paste a link (…#rs1.…)")
                .desired_width(240.0),
        );
        if ui
            .add_enabled(!text.trim().is_empty(), egui::Button::new("Open link"))
            .clicked()
        {
            commands.push(Command::OpenLink(std::mem::take(&mut text)));
            ui.close();
        }
        ui.data_mut(|d| d.insert_temp(id, text));
    });
}

/// System / Dark / Light, in words (egui's own switch uses emoji that the bundled fonts lack).
fn theme_picker(ui: &mut egui::Ui) {
    let mut preference = ui.options(|o| o.theme_preference);
    let before = preference;
    for (value, label) in [
        (egui::ThemePreference::System, "System"),
        (egui::ThemePreference::Dark, "Dark"),
        (egui::ThemePreference::Light, "Light"),
    ] {
        ui.selectable_value(&mut preference, value, label)
            .on_hover_text("Colour theme");
    }
    if preference != before {
        ui.set_theme(preference);
    }
}
