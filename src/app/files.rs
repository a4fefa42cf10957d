//! Files dropped on the window (native) or the page (web), read into bytes.
//!
//! Native reads at once; the browser reads asynchronously, so web reads land in an inbox that
//! the next frame drains.

/// A dropped file's name and its bytes, or why it could not be read.
pub type DroppedFile = (String, Result<Vec<u8>, String>);

#[derive(Default)]
pub struct FileInbox {
    #[cfg(target_arch = "wasm32")]
    pending: std::rc::Rc<std::cell::RefCell<Vec<DroppedFile>>>,
}

impl FileInbox {
    /// The files dropped this frame (native) or read since the last frame (web).
    pub fn collect(&self, ctx: &egui::Context) -> Vec<DroppedFile> {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = self;
            dropped
                .into_iter()
                .map(|file| {
                    let name = file_name(file.path());
                    (name, file.bytes())
                })
                .collect()
        }
        #[cfg(target_arch = "wasm32")]
        {
            for file in dropped {
                let pending = self.pending.clone();
                let ctx = ctx.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let read = file.bytes_async().await;
                    pending.borrow_mut().push((file_name(file.path()), read));
                    ctx.request_repaint();
                });
            }
            std::mem::take(&mut *self.pending.borrow_mut())
        }
    }
}

fn file_name(path: &std::path::Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// A veil over the window while files are dragged over it, saying what can be dropped.
pub fn show_drop_hint(ctx: &egui::Context) {
    if ctx.input(|i| i.raw.hovered_files.is_empty()) {
        return;
    }
    let screen = ctx.content_rect();
    let painter = ctx.layer_painter(egui::LayerId::new(
        egui::Order::Foreground,
        egui::Id::unique("drop_hint"),
    ));
    painter.rect_filled(screen, 0.0, egui::Color32::from_black_alpha(170));
    painter.text(
        screen.center(),
        egui::Align2::CENTER_CENTER,
        "Drop a track file: DeepRacer route (.npy) or Reward Studio track (.json)",
        egui::FontId::proportional(20.0),
        egui::Color32::WHITE,
    );
}
