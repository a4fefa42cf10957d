//! The browser entry point: `index.html` calls [`start`] with the id of its canvas.

use wasm_bindgen::prelude::*;

use crate::app::Command;
use crate::app::RewardStudioApp;

/// The running app, as JavaScript sees it (`window.reward_studio`).
#[wasm_bindgen]
pub struct WebHandle {
    runner: eframe::WebRunner,
    renderer: eframe::Renderer,
}

#[wasm_bindgen]
impl WebHandle {
    /// Whether the app has panicked (the page then shows the message).
    pub fn has_panicked(&self) -> bool {
        self.runner.has_panicked()
    }

    /// The panic message, if any.
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// What draws the page: `wgpu` (on the browser's WebGPU) or `glow` (WebGL 2).
    pub fn renderer(&self) -> String {
        self.renderer.to_string()
    }

    /// A JSON summary of the app's state (frames drawn, track in use…), for tests and scripts.
    pub fn status_json(&self) -> Option<String> {
        self.read(RewardStudioApp::status_json)
    }

    /// Scripting, for tests and automation: the commands the UI issues. Use the built-in
    /// track with this file stem (`2022_april_open_cw`).
    pub fn select_track(&self, stem: &str) {
        self.apply(Command::SelectTrack(stem.to_owned()));
    }

    /// Replace the design with a preset (`paper`, `centerline`, …).
    pub fn select_preset(&self, name: &str) {
        self.apply(Command::SelectPreset(name.to_owned()));
    }

    /// Play the live episode from its first step.
    pub fn restart(&self) {
        self.apply(Command::Restart);
    }

    /// What the Export panel's download button does: offer `reward_function.py`.
    pub fn download_export(&self) {
        if let Some(text) = self
            .read(|app| app.export_text().map(str::to_owned))
            .flatten()
        {
            self.apply(Command::Download {
                file: "reward_function.py".to_owned(),
                text,
            });
        }
    }

    /// The live episode's called steps as JSON lines (`params`, `reward`), as `reward-studio
    /// score` writes them.
    pub fn trace_json(&self) -> Option<String> {
        self.read(RewardStudioApp::trace_json)
    }

    /// What opening or dropping a `.py` file does: make it the reward.
    pub fn set_python(&self, file: &str, code: &str) {
        self.apply(Command::SetPython(crate::reward::PythonSource::new(
            file, code,
        )));
    }

    /// What the prompt's buttons do for a Python file from a link: run it (true) or not.
    pub fn answer_code_offer(&self, yes: bool) {
        self.apply(Command::AnswerCodeOffer(yes));
    }

    /// What the Python panel's Undo does after a yes: bring back the previous file.
    pub fn undo_code_offer(&self) {
        self.apply(Command::UndoCodeOffer);
    }

    /// The plots stacked beside the reward plot, by their names in the status JSON
    /// (`["speed", "return"]`); false for an unknown name.
    pub fn set_traces(&self, json: &str) -> bool {
        match serde_json::from_str(json) {
            Ok(traces) => {
                self.apply(Command::SetTraces(traces));
                true
            }
            Err(_) => false,
        }
    }

    /// What the Python panel's "Check for the validator" does.
    pub fn check_python(&self) {
        self.apply(Command::CheckPython);
    }

    /// What the Python panel's "Fix for the validator" does (the diff then waits for
    /// [`Self::accept_fix`]).
    pub fn fix_python(&self) {
        self.apply(Command::FixPython);
    }

    /// Apply (true) or dismiss the proposed fix.
    pub fn accept_fix(&self, accept: bool) {
        self.apply(Command::AcceptFix(accept));
    }

    /// Pay the car by the Python file (true) or by the design (false).
    pub fn use_python(&self, on: bool) {
        self.apply(Command::UsePython(on));
    }

    /// How long Pyodide took to load in this page (ms), once it has.
    pub fn python_load_ms(&self) -> Option<f64> {
        crate::python::pyodide::load_ms()
    }

    /// How many Python workers the page has started (a link's file runs in one of its own).
    pub fn python_workers_started(&self) -> f64 {
        crate::python::pyodide::workers_started() as f64
    }

    /// How long the Python worker spent on its last request (ms): a batch of calls.
    pub fn python_request_ms(&self) -> Option<f64> {
        crate::python::pyodide::last_request_ms()
    }

    /// Pause the playback at this step (scripting, and a screenshot of a whole lap).
    pub fn seek(&self, step: usize) {
        self.apply(Command::SeekStep(step));
    }

    /// Choose the driver: "pure_pursuit", "racing_line", "greedy", "replay", "trained" or
    /// "loaded_policy" (the names of the status JSON). False for an unknown name.
    pub fn set_driver(&self, kind: &str) -> bool {
        self.change_driver(kind, |driver, kind| driver.kind = kind)
    }

    /// The driver settings with `name` (a saved-state name, read as `T`) set by `set`; false
    /// when `name` is no `T` or the app is not up.
    fn change_driver<T: serde::de::DeserializeOwned>(
        &self,
        name: &str,
        set: impl FnOnce(&mut crate::app::DriverSettings, T),
    ) -> bool {
        let Ok(value) = serde_json::from_value(serde_json::Value::from(name)) else {
            return false;
        };
        let Some(mut driver) = self.read(|app| app.state().driver.clone()) else {
            return false;
        };
        set(&mut driver, value);
        self.apply(Command::SetDriver(driver));
        true
    }

    /// Choose the trained driver's trainer: "cem" or "ppo" (the saved state's names). False
    /// for an unknown name.
    pub fn set_algorithm(&self, algorithm: &str) -> bool {
        self.change_driver(algorithm, |driver, algorithm| driver.algorithm = algorithm)
    }

    /// Set the race from its JSON (`{"race_type": "object_avoidance", "obstacles": {…}}`, the
    /// saved state's form; missing fields at their defaults). False for JSON that is not one.
    pub fn set_race(&self, json: &str) -> bool {
        match serde_json::from_str::<crate::deepracer::objects::Race>(json) {
            Ok(race) => {
                self.apply(Command::SetRace(Box::new(race)));
                true
            }
            Err(_) => false,
        }
    }

    /// What "Place boxes by clicking the track" does.
    pub fn set_placing_boxes(&self, on: bool) {
        self.apply(Command::SetPlacingBoxes(on));
    }

    /// What "Pure pursuit plans round them" does.
    pub fn set_plan_round_objects(&self, on: bool) {
        let Some(mut driver) = self.read(|app| app.state().driver.clone()) else {
            return;
        };
        driver.plan_round_objects = on;
        self.apply(Command::SetDriver(driver));
    }

    /// The page point `[x, y]` where the track view drew the centre line at `fraction` of the
    /// lap, `offset_m` to its left (for scripts that click the road).
    pub fn track_screen_point(&self, fraction: f64, offset_m: f64) -> Option<Vec<f32>> {
        self.read(|app| app.track_screen_point(fraction, offset_m))
            .flatten()
            .map(|p| p.to_vec())
    }

    /// Show the folder picker, as "Open folder..." does (the page needs a user's gesture
    /// shortly before: a click).
    pub fn open_folder(&self) {
        self.apply(Command::OpenFolder);
    }

    /// Open or close the run window (the status JSON's `run.show_window`).
    pub fn show_run(&self, on: bool) {
        self.apply(Command::SetShowRun(on));
    }

    /// The run's heatmap on the track: "density", "reward_logged", "reward_rescored",
    /// "speed", "off_track", or anything else for none.
    pub fn set_heatmap(&self, layer: &str) {
        use crate::analysis::run::HeatLayer;
        let layer = match layer {
            "density" => Some(HeatLayer::Density),
            "reward_logged" => Some(HeatLayer::RewardLogged),
            "reward_rescored" => Some(HeatLayer::RewardRescored),
            "speed" => Some(HeatLayer::Speed),
            "off_track" => Some(HeatLayer::OffTrack),
            _ => None,
        };
        self.apply(Command::SetHeatmap(layer));
    }

    /// Open or close the "Train for real" window (the status JSON's `bundle`).
    pub fn show_bundle(&self, on: bool) {
        self.apply(Command::SetShowBundle(on));
    }

    /// The bundle's own settings as JSON (`{"target": "Drfc" | "Droa", "workers": 3, …}`,
    /// the rest at their defaults); ignored when they do not read.
    pub fn set_bundle(&self, json: &str) {
        if let Ok(settings) = serde_json::from_str(json) {
            self.apply(Command::SetBundle(settings));
        }
    }

    /// Download the window's `.zip` as its button does (nothing when it has none).
    pub fn download_bundle(&self) {
        let zip = self
            .read(|app| match app.bundle() {
                Some(Ok(bundle)) => bundle.zip().ok().map(|bytes| (bundle.zip_name(), bytes)),
                _ => None,
            })
            .flatten();
        if let Some((file, bytes)) = zip {
            self.apply(Command::DownloadBytes { file, bytes });
        }
    }

    /// Open or close the audit window (the status JSON's `audit`).
    pub fn show_audit(&self, on: bool) {
        self.apply(Command::SetShowAudit(on));
    }

    /// The reward landscape over the track, or none; at `speed_mps` (≤ 0: the action space's
    /// top speed) and `heading_offset_deg`.
    pub fn set_landscape(&self, on: bool, speed_mps: f64, heading_offset_deg: f64) {
        self.apply(Command::SetLandscape(crate::app::LandscapeView {
            shown: on,
            speed_mps: (speed_mps > 0.0).then_some(speed_mps),
            heading_offset_deg,
        }));
    }

    /// Draw the racing line on the track view, or stop (the status JSON's `racing_line`).
    pub fn show_racing_line(&self, on: bool) {
        self.apply(Command::ShowRacingLine(on));
    }

    /// Open or close the track editor.
    pub fn edit_track(&self, editing: bool) {
        self.apply(Command::SetEditing(editing));
    }

    /// What the Link menu's "Copy link" does; returns the fragment (without `#`), which is
    /// also put in the address bar.
    pub fn copy_link(&self) -> Option<String> {
        self.apply(Command::CopyLink);
        self.read(|app| app.last_link().map(str::to_owned))
            .flatten()
    }

    /// Restore the state of a share link (a URL or its fragment).
    pub fn open_link(&self, link: &str) {
        self.apply(Command::OpenLink(link.to_owned()));
    }

    /// Pin the live design as A of a comparison (false: unpin).
    pub fn pin(&self, pin: bool) {
        self.apply(Command::Pin(pin));
    }

    /// Set one numeric parameter of the design by its path (`velocity.target_mps`, as in the
    /// design file), clamped to its range, as its slider does. False for an unknown path.
    pub fn set_parameter(&self, path: &str, value: f64) -> bool {
        let Some(knob) = crate::reward::design::Knob::find(path) else {
            return false;
        };
        let Some(mut design) = self.read(|app| app.state().design.clone()) else {
            return false;
        };
        (knob.set)(&mut design, value.clamp(knob.min, knob.max));
        self.apply(Command::SetDesign {
            design: Box::new(design),
            gesture: false,
        });
        true
    }

    /// Colour the trail by B − A while a design is pinned.
    pub fn trail_by_difference(&self, on: bool) {
        self.apply(Command::SetTrailByDifference(on));
    }

    /// Switch the colour theme: "dark", "light" or "system".
    pub fn set_theme(&self, theme: &str) {
        let preference = match theme {
            "dark" => egui::ThemePreference::Dark,
            "light" => egui::ThemePreference::Light,
            _ => egui::ThemePreference::System,
        };
        self.read(|app| app.set_theme(preference));
    }

    /// Something read from the app (None before it runs).
    fn read<T>(&self, f: impl FnOnce(&RewardStudioApp) -> T) -> Option<T> {
        self.runner.app_mut::<RewardStudioApp>().map(|app| f(&app))
    }

    fn apply(&self, command: Command) {
        if let Some(mut app) = self.runner.app_mut::<RewardStudioApp>() {
            app.apply(command);
            app.request_repaint();
        }
    }

    pub fn destroy(&self) {
        self.runner.destroy();
    }
}

/// Start the app on the canvas with this id. Errors (no WebGPU and no WebGL, a missing canvas)
/// are returned to JavaScript, which shows them on the page.
///
/// The renderer is wgpu where the browser's WebGPU gives an adapter and egui_glow on WebGL 2
/// where it does not; `?renderer=glow` or `?renderer=wgpu` in the page's address asks for one.
/// When wgpu cannot start after all, the page is drawn with glow on a fresh canvas.
#[wasm_bindgen]
pub async fn start(canvas_id: &str) -> Result<WebHandle, JsValue> {
    // Route `log` to the console once; a second start (tests) keeps the first logger.
    let _ = eframe::WebLogger::init(log::LevelFilter::Info);
    let window = web_sys::window().ok_or_else(|| JsValue::from_str("no window"))?;
    let document = window
        .document()
        .ok_or_else(|| JsValue::from_str("no document"))?;
    let canvas = document
        .get_element_by_id(canvas_id)
        .ok_or_else(|| JsValue::from_str(&format!("no element with id {canvas_id:?}")))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| JsValue::from_str(&format!("#{canvas_id} is not a canvas")))?;
    let asked = window
        .location()
        .search()
        .ok()
        .and_then(|query| asked_renderer(&query));
    let renderer = match asked {
        Some(renderer) => renderer,
        None if eframe::wgpu::util::is_browser_webgpu_supported().await => eframe::Renderer::Wgpu,
        None => eframe::Renderer::Glow,
    };
    let (runner, renderer) = match start_runner(canvas.clone(), renderer).await {
        Ok(runner) => (runner, renderer),
        Err(error) if renderer == eframe::Renderer::Wgpu => {
            log::warn!("WebGPU did not start ({error:?}); drawing with WebGL 2 instead");
            // A canvas that has handed out a WebGPU context gives no WebGL one.
            let fresh = canvas
                .clone_node()?
                .dyn_into::<web_sys::HtmlCanvasElement>()
                .map_err(|_| JsValue::from_str("the canvas did not clone"))?;
            canvas.replace_with_with_node_1(&fresh)?;
            (
                start_runner(fresh, eframe::Renderer::Glow).await?,
                eframe::Renderer::Glow,
            )
        }
        Err(error) => return Err(error),
    };
    log::info!("drawing with {renderer}");
    let handle = WebHandle { runner, renderer };
    // A share link opened the page, or the fragment changes later (a link pasted into the
    // address bar of an open page).
    let location_hash = || {
        web_sys::window()
            .and_then(|w| w.location().hash().ok())
            .filter(|h| h.len() > 1)
    };
    if let Some(hash) = location_hash() {
        handle.open_link(&hash);
    }
    let runner = handle.runner.clone();
    let on_hash_change = Closure::<dyn FnMut()>::new(move || {
        if let Some(hash) = location_hash()
            && let Some(mut app) = runner.app_mut::<RewardStudioApp>()
        {
            app.apply(Command::OpenLink(hash));
            app.request_repaint();
        }
    });
    if let Some(window) = web_sys::window() {
        let _ = window.add_event_listener_with_callback(
            "hashchange",
            on_hash_change.as_ref().unchecked_ref(),
        );
    }
    // The listener lives as long as the page.
    on_hash_change.forget();
    Ok(handle)
}

/// The renderer a page's query string asks for (`?renderer=glow`, `?renderer=wgpu`), if any.
fn asked_renderer(query: &str) -> Option<eframe::Renderer> {
    query
        .trim_start_matches('?')
        .split('&')
        .find_map(|pair| pair.strip_prefix("renderer="))
        .and_then(|name| name.parse().ok())
}

/// The app started on `canvas` with `renderer`.
async fn start_runner(
    canvas: web_sys::HtmlCanvasElement,
    renderer: eframe::Renderer,
) -> Result<eframe::WebRunner, JsValue> {
    if renderer == eframe::Renderer::Glow {
        webgl2_without_multisampling(&canvas)?;
    }
    let runner = eframe::WebRunner::new();
    let options = eframe::WebOptions {
        renderer,
        ..eframe::WebOptions::default()
    };
    runner
        .start(
            canvas,
            options,
            Box::new(|cc| Ok(Box::new(RewardStudioApp::new(cc)))),
        )
        .await?;
    Ok(runner)
}

/// Create the canvas's WebGL 2 context before eframe asks for it, without multisampling or a
/// depth buffer: a canvas hands every later request its first context, and the defaults
/// (multisampling, a depth buffer) cost a software rasteriser frames for nothing — egui
/// feathers its own edges and draws no depth. (wgpu's WebGL backend asked for no multisampling
/// either.)
fn webgl2_without_multisampling(canvas: &web_sys::HtmlCanvasElement) -> Result<(), JsValue> {
    let attributes = js_sys::Object::new();
    for (name, value) in [("antialias", false), ("depth", false)] {
        js_sys::Reflect::set(&attributes, &name.into(), &value.into())?;
    }
    // None means no WebGL 2 here: eframe's own request then fails with its message (or falls
    // back to WebGL 1).
    let _context = canvas.get_context_with_context_options("webgl2", &attributes)?;
    Ok(())
}
