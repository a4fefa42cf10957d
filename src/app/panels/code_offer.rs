//! The prompt for Python from elsewhere ([`crate::app::code_offer`]): the code, coloured as
//! the export panel colours it, where it would run, and Run it / Don't run it. The rest of
//! the window waits behind it.

use crate::app::code_offer::{CodeOffer, WHAT_IT_MAY_DO, WHERE_IT_RUNS};
use crate::app::command::Command;
use crate::reward::PythonSource;

/// The prompt, while an offer waits; `current` is the user's Python file (kept on No).
pub fn prompt(
    ctx: &egui::Context,
    offer: &CodeOffer,
    current: Option<&PythonSource>,
    commands: &mut Vec<Command>,
) {
    let screen = ctx.content_rect();
    let modal = egui::Modal::new(egui::Id::unique("code_offer")).show(ctx, |ui| {
        ui.set_max_width((screen.width() - 80.0).clamp(320.0, 760.0));
        ui.heading("Run Python code from elsewhere?");
        let source = &offer.source;
        let (what, opened) = if offer.from() == crate::export::share::FROM_A_LINK {
            ("This link", " Its track, design and action space are open;")
        } else {
            (offer.from(), " It is the reward the run was trained with;")
        };
        ui.label(format!(
            "{what} carries a Python reward, {} ({} lines).{opened} its code has not run. If \
             you say yes, it runs {WHERE_IT_RUNS}: {WHAT_IT_MAY_DO}.",
            source.short_name(),
            source.code.lines().count(),
        ));
        ui.label("Read it first: run only code you trust.");
        egui::ScrollArea::both()
            .id_salt("code_offer_code")
            .max_height((screen.height() - 260.0).clamp(120.0, 460.0))
            .auto_shrink([false, true])
            .show(ui, |ui| {
                ui.label(super::export_panel::highlight(
                    &source.code,
                    ui.visuals().dark_mode,
                ));
            });
        ui.separator();
        ui.horizontal(|ui| {
            if ui
                .button(format!("Run {}", source.short_name()))
                .on_hover_text("Make it the reward (Undo in the Python panel brings back yours)")
                .clicked()
            {
                commands.push(Command::AnswerCodeOffer(true));
            }
            let keep = match current {
                Some(python) => format!("Don't run it (keep {})", python.short_name()),
                None => "Don't run it".to_owned(),
            };
            if ui
                .button(keep)
                .on_hover_text("Nothing runs, and your Python file stays as it is")
                .clicked()
            {
                commands.push(Command::AnswerCodeOffer(false));
            }
        });
    });
    // Escape or a click beside the prompt is a no.
    if modal.should_close() {
        commands.push(Command::AnswerCodeOffer(false));
    }
}
