//! The export panel: the `reward_function.py` of the current design with syntax colouring, the
//! validator's static rule check beside it, copy to clipboard and download.

use egui::text::{LayoutJob, TextFormat};
use egui::{Color32, FontId};

use crate::app::command::Command;
use crate::app::live::ExportPreview;
use crate::export::rules;

pub fn show(
    ui: &mut egui::Ui,
    preview: &ExportPreview,
    action_space: &crate::deepracer::action_space::ActionSpace,
    commands: &mut Vec<Command>,
) {
    ui.heading("Export");
    match &preview.result {
        Err(e) => {
            ui.colored_label(ui.visuals().error_fg_color, e.to_string());
        }
        Ok(text) => {
            let violations = rules::check(text);
            if violations.is_empty() {
                ui.label(format!(
                    "reward_function.py: {} characters, {} lines. Passes the validator's \
                     static rules (size, forbidden words, imports, builtins); \
                     `reward-studio export --check` also runs flake8 and CPython.",
                    text.chars().count(),
                    text.lines().count()
                ));
            } else {
                for v in &violations {
                    ui.colored_label(ui.visuals().error_fg_color, v.to_string());
                }
            }
            ui.horizontal(|ui| {
                if ui
                    .button("Copy to clipboard")
                    .on_hover_text(
                        "Paste it where DeepRacer-on-AWS asks for the reward function, or save \
                         it as reward_function.py for DeepRacer for Cloud",
                    )
                    .clicked()
                {
                    ui.ctx().copy_text(text.clone());
                    commands.push(Command::Notify("Copied reward_function.py.".to_owned()));
                }
                if ui
                    .button("Download reward_function.py")
                    .on_hover_text(crate::app::io::files::DOWNLOAD_HINT)
                    .clicked()
                {
                    commands.push(Command::Download {
                        file: "reward_function.py".to_owned(),
                        text: text.clone(),
                    });
                }
                super::driver_panel::metadata_button(ui, action_space, commands);
            });
            ui.separator();
            egui::ScrollArea::both()
                .id_salt("export_preview")
                .auto_shrink([false, false])
                .show(ui, |ui| {
                    ui.label(highlight(text, ui.visuals().dark_mode));
                });
        }
    }
}

const KEYWORDS: [&str; 35] = [
    "def", "return", "if", "elif", "else", "for", "in", "import", "not", "and", "or", "try",
    "except", "None", "True", "False", "is", "from", "as", "class", "while", "global", "lambda",
    "with", "pass", "break", "continue", "raise", "finally", "yield", "del", "assert", "nonlocal",
    "async", "await",
];

/// A Python colouring good enough for reward files: comments, strings, keywords, numbers.
pub fn highlight(text: &str, dark: bool) -> LayoutJob {
    highlight_marked(text, dark, &[])
}

/// As [`highlight`], with the 1-based `marked` lines on a red background (a failure's line,
/// a validator's finding).
pub fn highlight_marked(text: &str, dark: bool, marked: &[u32]) -> LayoutJob {
    let font = FontId::monospace(12.0);
    let (plain, comment, string, keyword, number) = if dark {
        (
            Color32::from_gray(220),
            Color32::from_gray(130),
            Color32::from_rgb(150, 200, 120),
            Color32::from_rgb(200, 150, 230),
            Color32::from_rgb(240, 170, 100),
        )
    } else {
        (
            Color32::from_gray(30),
            Color32::from_gray(120),
            Color32::from_rgb(30, 120, 30),
            Color32::from_rgb(130, 40, 160),
            Color32::from_rgb(170, 80, 0),
        )
    };
    let mark = if dark {
        Color32::from_rgb(90, 30, 30)
    } else {
        Color32::from_rgb(255, 215, 215)
    };
    let mut job = LayoutJob::default();
    let mut background;
    let push = |job: &mut LayoutJob, s: &str, colour: Color32, background: Color32| {
        let mut format = TextFormat::simple(font.clone(), colour);
        format.background = background;
        job.append(s, 0.0, format);
    };
    for (line_number, line) in (1u32..).zip(text.split_inclusive('\n')) {
        background = if marked.contains(&line_number) {
            mark
        } else {
            Color32::TRANSPARENT
        };
        let mut rest = line;
        while !rest.is_empty() {
            let c = rest.chars().next().unwrap_or(' ');
            if c == '#' {
                push(&mut job, rest, comment, background);
                break;
            }
            if c == '"' || c == '\'' {
                let end = rest[1..].find(c).map_or(rest.len(), |i| i + 2);
                push(&mut job, &rest[..end], string, background);
                rest = &rest[end..];
                continue;
            }
            if c.is_ascii_alphanumeric() || c == '_' {
                let end = rest
                    .find(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '_' || ch == '.'))
                    .unwrap_or(rest.len());
                let word = &rest[..end];
                let colour = if KEYWORDS.contains(&word) {
                    keyword
                } else if c.is_ascii_digit() {
                    number
                } else {
                    plain
                };
                push(&mut job, word, colour, background);
                rest = &rest[end..];
                continue;
            }
            let end = rest
                .find(|ch: char| ch.is_ascii_alphanumeric() || matches!(ch, '_' | '#' | '"' | '\''))
                .unwrap_or(rest.len())
                .max(c.len_utf8());
            push(&mut job, &rest[..end], plain, background);
            rest = &rest[end..];
        }
    }
    job
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn highlighting_keeps_every_character() {
        let text = crate::export::export_python(&crate::reward::presets::preset("paper").unwrap())
            .unwrap();
        let job = highlight(&text, true);
        assert_eq!(job.text, text);
        assert!(job.sections.len() > 500);
    }
}
