//! Files dropped on the window (native) or the page (web), read into bytes.
//!
//! Native reads at once; the browser reads asynchronously, so web reads land in an inbox that
//! the next frame drains.

/// A dropped file's name and its bytes, or why it could not be read.
pub type DroppedFile = (String, Result<Vec<u8>, String>);

/// The files dropped or picked together (a run is often several).
pub type DroppedBatch = Vec<DroppedFile>;

#[derive(Default)]
pub struct FileInbox {
    #[cfg(target_arch = "wasm32")]
    pending: std::rc::Rc<std::cell::RefCell<Vec<DroppedBatch>>>,
}

impl FileInbox {
    /// The files dropped this frame (native) or read since the last frame (web), batch by
    /// batch as they were dropped or picked together.
    pub fn collect(&self, ctx: &egui::Context) -> Vec<DroppedBatch> {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = self;
            if dropped.is_empty() {
                return Vec::new();
            }
            vec![
                dropped
                    .into_iter()
                    .map(|file| {
                        let name = file_name(file.path());
                        (name, file.bytes())
                    })
                    .collect(),
            ]
        }
        #[cfg(target_arch = "wasm32")]
        {
            if !dropped.is_empty() {
                let pending = self.pending.clone();
                let ctx = ctx.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let mut batch = Vec::with_capacity(dropped.len());
                    for file in dropped {
                        let read = file.bytes_async().await;
                        batch.push((file_name(file.path()), read));
                    }
                    pending.borrow_mut().push(batch);
                    ctx.request_repaint();
                });
            }
            std::mem::take(&mut *self.pending.borrow_mut())
        }
    }
}

impl FileInbox {
    /// Whether this platform has an open dialog (the browser's file picker).
    pub const HAS_OPEN_DIALOG: bool = cfg!(target_arch = "wasm32");

    /// Show the browser's file picker; the chosen files arrive in the inbox like dropped ones.
    ///
    /// Returns why it could not open (natively: drop the file on the window instead).
    pub fn open_dialog(&self, ctx: &egui::Context) -> Result<(), String> {
        self.picker(ctx, false)
    }

    /// Show the browser's folder picker: every file under the folder arrives as one batch,
    /// each named by its path inside the folder (`run/sim-trace/training/…/0-iteration.csv`).
    pub fn open_folder_dialog(&self, ctx: &egui::Context) -> Result<(), String> {
        self.picker(ctx, true)
    }

    fn picker(&self, ctx: &egui::Context, folder: bool) -> Result<(), String> {
        #[cfg(target_arch = "wasm32")]
        {
            use wasm_bindgen::JsCast as _;
            use wasm_bindgen::closure::Closure;
            let fail = |what: &str| format!("the browser refused the file picker ({what})");
            let input: web_sys::HtmlInputElement =
                new_element("input").map_err(|what| fail(&what))?;
            input.set_type("file");
            input.set_multiple(true);
            if folder {
                input
                    .set_attribute("webkitdirectory", "")
                    .map_err(|_| fail("webkitdirectory"))?;
            } else {
                input.set_accept(".npy,.json,.csv,.log,.txt,.py,.gz,.tgz,.tar,.zip");
            }
            let pending = self.pending.clone();
            let ctx = ctx.clone();
            let picked = input.clone();
            let on_change = Closure::<dyn FnMut()>::new(move || {
                let Some(files) = picked.files() else { return };
                let files: Vec<web_sys::File> =
                    (0..files.length()).filter_map(|i| files.get(i)).collect();
                let pending = pending.clone();
                let ctx = ctx.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let mut batch = Vec::with_capacity(files.len());
                    for file in files {
                        let read = wasm_bindgen_futures::JsFuture::from(file.array_buffer())
                            .await
                            .map(|buffer| js_sys::Uint8Array::new(&buffer).to_vec())
                            .map_err(|e| format!("{e:?}"));
                        // A folder's files carry their path inside it.
                        let relative = js_sys::Reflect::get(&file, &"webkitRelativePath".into())
                            .ok()
                            .and_then(|v| v.as_string())
                            .filter(|p| !p.is_empty());
                        batch.push((relative.unwrap_or_else(|| file.name()), read));
                    }
                    pending.borrow_mut().push(batch);
                    ctx.request_repaint();
                });
            });
            input.set_onchange(Some(on_change.as_ref().unchecked_ref()));
            // The input lives as long as the page may call back into it.
            on_change.forget();
            input.click();
            Ok(())
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = (self, ctx, folder);
            Err("no open dialog in the desktop app: drop the files on the window".to_owned())
        }
    }
}

/// A new element of the page's document, as its type; the error names what was missing.
#[cfg(target_arch = "wasm32")]
fn new_element<T: wasm_bindgen::JsCast>(tag: &str) -> Result<T, String> {
    use wasm_bindgen::JsCast as _;
    web_sys::window()
        .and_then(|w| w.document())
        .ok_or_else(|| "no document".to_owned())?
        .create_element(tag)
        .map_err(|_| format!("no <{tag}>"))?
        .dyn_into()
        .map_err(|_| format!("<{tag}> of another type"))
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
        "Drop a track, a design, a reward_function.py, a log or a run's archive, a \
         model_metadata.json or a policy",
        egui::FontId::proportional(20.0),
        egui::Color32::WHITE,
    );
}

#[cfg(target_arch = "wasm32")]
pub const DOWNLOAD_HINT: &str = "Save the file through the browser's download";
#[cfg(not(target_arch = "wasm32"))]
pub const DOWNLOAD_HINT: &str = "Write the file into the folder the app was started from (beside a file of that name, \
     never over it)";

/// Hand `text` to the user as a file named `file` (cleaned by [`plain_file_name`]: a name can
/// come from a link): a browser download on the web, a new file in the working folder natively
/// ([`write_new_file`]). Returns what happened, for the message line.
pub fn download(file: &str, text: &str) -> Result<String, String> {
    download_bytes(file, text.as_bytes())
}

/// `name` as a plain file name: its last path component, without control characters, the
/// characters Windows refuses, or leading dots (no hidden files, no `..`), at most 120
/// characters; "download" when nothing is left.
///
/// ```
/// use reward_studio::app::io::files::plain_file_name;
/// assert_eq!(plain_file_name("../../.bashrc"), "bashrc");
/// assert_eq!(plain_file_name("C:\\Users\\me\\reward?.py"), "reward_.py");
/// assert_eq!(plain_file_name("my track.json"), "my track.json");
/// assert_eq!(plain_file_name("..."), "download");
/// ```
pub fn plain_file_name(name: &str) -> String {
    let last = name.rsplit(['/', '\\']).next().unwrap_or_default();
    let cleaned: String = last
        .chars()
        .filter(|c| !c.is_control())
        .map(|c| if "<>:\"|?*".contains(c) { '_' } else { c })
        .collect();
    let cleaned = cleaned
        .trim_start_matches(['.', ' '])
        .trim_end_matches(['.', ' ']);
    let cleaned: String = cleaned.chars().take(120).collect();
    if cleaned.is_empty() {
        "download".to_owned()
    } else {
        cleaned
    }
}

/// Write `bytes` as a new file `name` in `folder`: beside one of that name, as `name (1).ext`,
/// `name (2).ext`… (as browsers name their downloads), never over it. Returns the path.
#[cfg(not(target_arch = "wasm32"))]
pub fn write_new_file(
    folder: &std::path::Path,
    name: &str,
    bytes: &[u8],
) -> std::io::Result<std::path::PathBuf> {
    use std::io::Write as _;
    let (stem, extension) = match name.rsplit_once('.') {
        Some((stem, extension)) if !stem.is_empty() => (stem, format!(".{extension}")),
        _ => (name, String::new()),
    };
    for n in 0..1000 {
        let candidate = if n == 0 {
            name.to_owned()
        } else {
            format!("{stem} ({n}){extension}")
        };
        let path = folder.join(candidate);
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut file) => {
                file.write_all(bytes)?;
                return Ok(path);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!("{name} and 999 numbered copies exist already"),
    ))
}

/// Save `text` under `key` in the app's storage, or say why it could not be. In the browser
/// local storage is written here, so a full quota or a storage the browser withholds is an
/// error; natively eframe writes its file later, on a thread of its own, so this checks that
/// its folder takes a file now.
pub fn store(storage: &mut dyn eframe::Storage, key: &str, text: &str) -> Result<(), String> {
    #[cfg(target_arch = "wasm32")]
    {
        let _ = storage;
        let local = web_sys::window()
            .and_then(|w| w.local_storage().ok().flatten())
            .ok_or("this browser gives the page no storage (a private window?)")?;
        local.set_item(key, text).map_err(|e| {
            let field = |name: &str| {
                js_sys::Reflect::get(&e, &name.into())
                    .ok()
                    .and_then(|v| v.as_string())
                    .unwrap_or_default()
            };
            format!(
                "the browser refused {} of it ({}: {})",
                crate::deepracer::archive::format_bytes(text.len() as u64),
                field("name"),
                field("message")
            )
        })
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        storage.set_string(key, text.to_owned());
        let folder = eframe::storage_dir(crate::app::state::APP_NAME)
            .ok_or("there is no folder for the app's data on this system")?;
        let probe = folder.join(".reward-studio-save-check");
        std::fs::create_dir_all(&folder)
            .and_then(|()| std::fs::write(&probe, b"ok"))
            .and_then(|()| std::fs::remove_file(&probe))
            .map_err(|e| format!("{} takes no file ({e})", folder.display()))
    }
}

/// [`download`] for any bytes (a `.npy`).
pub fn download_bytes(file: &str, bytes: &[u8]) -> Result<String, String> {
    let file = &plain_file_name(file);
    #[cfg(target_arch = "wasm32")]
    {
        let fail = |what: &str| format!("{file}: the browser refused the download ({what})");
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
        let options = web_sys::BlobPropertyBag::new();
        options.set_type("application/octet-stream");
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)
            .map_err(|_| fail("blob"))?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(|_| fail("url"))?;
        let anchor: web_sys::HtmlAnchorElement = new_element("a").map_err(|what| fail(&what))?;
        anchor.set_href(&url);
        anchor.set_download(file);
        anchor.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Ok(format!("Downloaded {file}."))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let folder = std::env::current_dir().map_err(|e| format!("{file}: {e}"))?;
        let path = write_new_file(&folder, file, bytes)
            .map_err(|e| format!("{}: {e}", folder.join(file).display()))?;
        Ok(format!("Wrote {}.", path.display()))
    }
}

/// The page's address without its fragment (a share link is this plus `#rs1.…`); empty
/// natively, where a link is its fragment alone (paste it under Link → Open).
pub fn page_url() -> String {
    #[cfg(target_arch = "wasm32")]
    {
        web_sys::window()
            .and_then(|w| w.location().href().ok())
            .map(|href| href.split('#').next().unwrap_or_default().to_owned())
            .unwrap_or_default()
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        String::new()
    }
}

/// Take a share link out of the address bar (web only), without a reload or a history entry.
pub fn clear_link_from_address_bar() {
    #[cfg(target_arch = "wasm32")]
    if let Some(window) = web_sys::window()
        && let Ok(path) = window.location().pathname()
        && let Ok(history) = window.history()
    {
        let search = window.location().search().unwrap_or_default();
        let _ = history.replace_state_with_url(
            &wasm_bindgen::JsValue::NULL,
            "",
            Some(&format!("{path}{search}")),
        );
    }
}

/// Put `#fragment` in the address bar without a reload or a history entry (web only).
pub fn show_link_in_address_bar(fragment: &str) {
    #[cfg(target_arch = "wasm32")]
    if let Some(history) = web_sys::window().and_then(|w| w.history().ok()) {
        let _ = history.replace_state_with_url(
            &wasm_bindgen::JsValue::NULL,
            "",
            Some(&format!("#{fragment}")),
        );
    }
    #[cfg(not(target_arch = "wasm32"))]
    let _ = fragment;
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    /// A download beside a file of the same name is a numbered copy; the file stays as it was.
    #[test]
    fn a_download_never_overwrites_a_file() {
        let folder = std::env::temp_dir().join(format!("reward-studio-dl-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&folder);
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("reward.py"), "mine").unwrap();
        let first = write_new_file(&folder, "reward.py", b"theirs").unwrap();
        let second = write_new_file(&folder, "reward.py", b"theirs").unwrap();
        let bare = write_new_file(&folder, "bashrc", b"x").unwrap();
        let again = write_new_file(&folder, "bashrc", b"x").unwrap();
        assert_eq!(
            std::fs::read_to_string(folder.join("reward.py")).unwrap(),
            "mine"
        );
        assert_eq!(first, folder.join("reward (1).py"));
        assert_eq!(second, folder.join("reward (2).py"));
        assert_eq!(
            (bare, again),
            (folder.join("bashrc"), folder.join("bashrc (1)"))
        );
        assert_eq!(std::fs::read_to_string(first).unwrap(), "theirs");
        std::fs::remove_dir_all(&folder).unwrap();
    }
}
