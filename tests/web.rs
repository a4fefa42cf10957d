//! Tests that run inside headless Chromium (wasm-bindgen-test-runner, from `scripts/test.sh`):
//! the core computes the same numbers in wasm, and the real eframe app starts on a canvas and
//! draws.
#![cfg(target_arch = "wasm32")]

use reward_studio::track::catalog;
use wasm_bindgen::JsCast as _;
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

// `ALL_TRACK_FILES`: every route file of `tracks/` (build.rs), which the page fetches.
include!(concat!(env!("OUT_DIR"), "/all_track_files.rs"));

/// Hand every route file to the catalog, as the page's downloads do (the web build embeds the
/// default track only).
fn provide_every_track() {
    for &(stem, bytes) in ALL_TRACK_FILES {
        let entry = catalog::find(stem).unwrap();
        entry.provide(bytes.to_vec()).unwrap();
    }
}

#[wasm_bindgen_test]
fn the_default_track_is_embedded_and_the_others_load_once_provided() {
    assert_eq!(catalog::entries().len(), 91);
    assert_eq!(ALL_TRACK_FILES.len(), 91);
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    assert_eq!(track.length_m(), 17.709159380834848);
    let ace = catalog::find("2022_april_open_cw").unwrap();
    // Tests share the module: another may have provided it already.
    if !ace.is_available() {
        assert!(matches!(
            ace.load(),
            Err(reward_studio::track::TrackError::NotDownloaded)
        ));
    }
    provide_every_track();
    for entry in catalog::entries() {
        let track = entry
            .load()
            .unwrap_or_else(|e| panic!("{}: {e}", entry.file_stem));
        assert_eq!(
            track.length_m().to_bits(),
            entry.centre_length_m().to_bits()
        );
    }
}

#[path = "common/raceline_check.rs"]
mod raceline_check;

/// Every built-in track's racing line, computed in the browser and checked against its
/// track; the time each took goes to the test log (docs/measurements.md). The test yields to
/// the page between tracks: all 91 take about 20 s, and the runner's WebDriver calls time out
/// when the page does not answer for that long.
#[wasm_bindgen_test]
async fn every_built_in_track_gets_a_closed_racing_line_inside_the_margin() {
    let mut failures = Vec::new();
    let mut times_ms = Vec::new();
    // The racing-line preset's export of each line: within the validator's rules and size.
    let design = reward_studio::reward::presets::preset("raceline").unwrap();
    let mut largest_export = (0, "");
    provide_every_track();
    for entry in catalog::entries() {
        sleep_ms(0).await;
        let track = entry.load().unwrap();
        let (found, plan) = raceline_check::check(entry.file_stem, &track);
        failures.extend(found);
        if let Some((plan, plan_secs)) = plan {
            let plan_ms = plan_secs * 1e3;
            times_ms.push(plan_ms);
            let table = reward_studio::reward::line::LineTable::of_line(
                &plan.line,
                &raceline_check::limits(),
                design.line.grip_share,
            )
            .unwrap();
            let export = reward_studio::export::ExportLine {
                table: &table,
                track: entry.file_stem,
            };
            match reward_studio::export::export_python_with_line(&design, Some(export)) {
                Ok(text) => largest_export = largest_export.max((text.len(), entry.file_stem)),
                Err(e) => failures.push(format!("{}: the export: {e}", entry.file_stem)),
            }
            console_log!(
                "raceline {} points {} line {:.2} s centre {:.2} s in {:.0} ms",
                entry.file_stem,
                plan.line.points_m.len(),
                plan.line.lap_time_secs(),
                plan.centre.lap_time_secs,
                plan_ms
            );
        }
    }
    // The drawn track of docs/measurements.md (`reward-studio draw --point 0,0 --point 4,0
    // --point 7,2 --point 5,5 --point 2,4 --point -1,5 --point -3,2 --width 1.0`).
    let mut drawn = reward_studio::track::drawn::DrawnTrack {
        width_m: 1.0,
        ..Default::default()
    };
    for (x, y) in [
        (0.0, 0.0),
        (4.0, 0.0),
        (7.0, 2.0),
        (5.0, 5.0),
        (2.0, 4.0),
        (-1.0, 5.0),
        (-3.0, 2.0),
    ] {
        drawn.push(x, y);
    }
    let track = drawn.polylines().unwrap().into_track().unwrap();
    let (found, plan) = raceline_check::check("drawn", &track);
    failures.extend(found);
    if let Some((plan, plan_secs)) = plan {
        console_log!(
            "raceline drawn points {} line {:.2} s centre {:.2} s in {:.0} ms",
            plan.line.points_m.len(),
            plan.line.lap_time_secs(),
            plan.centre.lap_time_secs,
            plan_secs * 1e3
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    times_ms.sort_by(f64::total_cmp);
    console_log!(
        "raceline in wasm: median {:.0} ms, max {:.0} ms over {} tracks; the largest \
         racing-line export {} characters ({})",
        times_ms[times_ms.len() / 2],
        times_ms[times_ms.len() - 1],
        times_ms.len(),
        largest_export.0,
        largest_export.1
    );
    assert!(largest_export.0 < 60_000, "{largest_export:?}");
}

#[wasm_bindgen_test]
async fn the_app_starts_on_a_canvas_and_draws_frames() {
    let document = web_sys::window().unwrap().document().unwrap();
    let canvas: web_sys::HtmlCanvasElement = document
        .create_element("canvas")
        .unwrap()
        .dyn_into()
        .unwrap();
    canvas.set_id("test_canvas");
    canvas
        .set_attribute("style", "width: 800px; height: 600px")
        .unwrap();
    document.body().unwrap().append_child(&canvas).unwrap();

    let handle = reward_studio::web::start("test_canvas")
        .await
        .expect("the app starts");
    // Give the browser a few animation frames.
    let mut frames = 0;
    for _ in 0..100 {
        sleep_ms(50).await;
        let status: serde_json::Value =
            serde_json::from_str(&handle.status_json().expect("app is running")).unwrap();
        frames = status["frames"].as_u64().unwrap();
        if frames >= 3 {
            assert_eq!(status["track"], "reinvent_base");
            break;
        }
    }
    assert!(frames >= 3, "the app drew {frames} frames in 5 s");
    assert!(!handle.has_panicked());
    handle.destroy();
}

#[wasm_bindgen_test]
fn simulation_speed_in_the_browser() {
    // The wasm half of `cargo bench --bench simulate`: a recorded pure-pursuit lap of re:Invent
    // 2018 replayed through the car model, the params and the paper reward, for about a second;
    // then pure pursuit driving it, for another.
    use reward_studio::deepracer::action_space::Action;
    use reward_studio::drivers::{PurePursuit, Recorded};
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::{Driver, Simulator, Status};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let design = presets::preset("paper").unwrap();
    let lap = sim.run_episode(
        &mut PurePursuit::default(),
        &mut RewardEngine::new(design.clone()),
        0.0,
    );
    assert_eq!(lap.status, Status::LapComplete);
    assert!((260..280).contains(&lap.steps.len()), "{}", lap.steps.len());
    let actions: Vec<Action> = lap.steps.iter().map(|s| s.action).collect();
    // Episodes for about a second with each driver: the lap's actions replayed, then pure
    // pursuit driving it (its cost in the loop, as the bench's "episode, pure pursuit driving").
    let steps_per_sec = |label: &str, new_driver: &dyn Fn() -> Box<dyn Driver>| {
        let started = js_sys::Date::now();
        let mut steps = 0usize;
        while js_sys::Date::now() - started < 1000.0 {
            let mut engine = RewardEngine::new(design.clone());
            steps += sim
                .run_episode(&mut *new_driver(), &mut engine, 0.0)
                .steps
                .len();
        }
        let secs = (js_sys::Date::now() - started) / 1000.0;
        console_log!(
            "simulate in wasm{label}: {steps} steps in {secs:.2} s = {:.0} steps/s",
            steps as f64 / secs
        );
    };
    steps_per_sec("", &|| Box::new(Recorded::new(actions.clone())));
    steps_per_sec(", pure pursuit driving", &|| {
        Box::new(PurePursuit::default())
    });
}

#[wasm_bindgen_test]
fn the_fast_trainer_in_the_browser() {
    // The paper's setting (re:Invent 2018, continuous 0.5–1 m/s, ±30°, the paper preset), as
    // `reward-studio train` runs it natively: the wall time until the mean policy laps from
    // all four training starts (printed; the README keeps the figure).
    use reward_studio::reward::presets;
    use reward_studio::sim::Simulator;
    use reward_studio::train::{TrainSettings, Trainer};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let mut trainer = Trainer::new(
        &sim,
        presets::preset("paper").unwrap(),
        TrainSettings::default(),
    );
    let started = js_sys::Date::now();
    let mut curve = Vec::new();
    while curve
        .last()
        .is_none_or(|it: &reward_studio::train::Iteration| it.laps < 4)
    {
        assert!(
            curve.len() < 20,
            "no lap from every start after 20 iterations"
        );
        curve.push(trainer.iterate(&sim).unwrap());
    }
    let ms = js_sys::Date::now() - started;
    let last = curve.last().unwrap();
    console_log!(
        "fast trainer in wasm: laps from all 4 starts after {} iterations, {} steps, {ms:.0} ms",
        curve.len(),
        last.steps
    );
}

#[path = "common/boxes_training.rs"]
mod boxes_training;

#[wasm_bindgen_test]
fn the_fast_trainer_passes_three_boxes_in_the_browser() {
    // DeepRacer-on-AWS's three default boxes on re:Invent 2018, the paper-objects preset and
    // CEM's settings for a race with objects, as the native test
    // (`cem_learns_to_pass_three_boxes_and_still_laps_the_empty_track`) runs them: the wall
    // time until the mean policy laps from the first start without a crash and laps the empty
    // track too (printed; docs/measurements.md keeps the figure).
    use reward_studio::deepracer::objects::RaceType;
    use reward_studio::train::{LearnerSettings, TrainSettings};
    let started = js_sys::Date::now();
    let iterations = boxes_training::iterations_to_pass_three_boxes(
        LearnerSettings::Cem(TrainSettings::for_race(RaceType::ObjectAvoidance)),
        15,
    );
    let ms = js_sys::Date::now() - started;
    console_log!(
        "fast trainer in wasm, three boxes: a crash-free lap after {iterations} iterations, \
         {ms:.0} ms"
    );
}

#[wasm_bindgen_test]
fn ppo_in_the_browser() {
    // PPO with the console's hyperparameters in the paper's setting, as the native test runs
    // it: the wall time until the deterministic policy laps from the four report starts
    // (printed; the README keeps the figure), then a lap from all 20 round-robin starts.
    use reward_studio::policy::PolicyDriver;
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::{Simulator, Status};
    use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let design = presets::preset("paper").unwrap();
    let mut trainer = PpoTrainer::new(&sim, design.clone(), PpoSettings::default());
    let started = js_sys::Date::now();
    let mut iterations = 0;
    let mut last = trainer.iterate(&sim).unwrap();
    while last.laps < 4 {
        iterations += 1;
        assert!(
            iterations < 40,
            "no lap from every start after 40 iterations"
        );
        last = trainer.iterate(&sim).unwrap();
    }
    let ms = js_sys::Date::now() - started;
    console_log!(
        "PPO in wasm: laps from all 4 report starts after {} iterations, {} steps, {ms:.0} ms",
        last.index + 1,
        last.steps
    );
    let policy = trainer.policy();
    let mut engine = RewardEngine::new(design);
    let mut driver = PolicyDriver::new(&policy, &track);
    for k in 0..20 {
        let episode = sim.run_numbered_episode(&mut driver, &mut engine, k as f64 * 0.05, k);
        assert_eq!(episode.status, Status::LapComplete, "start {k}");
    }
}

#[wasm_bindgen_test]
fn ppo_speed_in_the_browser() {
    // The native speed run in the browser: PPO with the console's hyperparameters on
    // re:Invent 2018 (paper preset, 32 tanh units), 40 iterations from a fresh start, as
    // `train --algo ppo --track reinvent_base --preset paper --iterations 40` (the same
    // 262,355 steps). Printed; docs/measurements.md keeps the figures. The whole run is
    // timed: a window of the first few iterations (8,612 steps, about 100 ms) swung by half
    // between runs of one module and weighs the short episodes of an untrained policy.
    use reward_studio::reward::presets;
    use reward_studio::sim::Simulator;
    use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let mut trainer = PpoTrainer::new(
        &sim,
        presets::preset("paper").unwrap(),
        PpoSettings::default(),
    );
    let started = js_sys::Date::now();
    let mut steps = 0;
    for _ in 0..40 {
        steps = trainer.iterate(&sim).unwrap().steps;
    }
    let ms = js_sys::Date::now() - started;
    assert!(steps > 0);
    console_log!(
        "PPO speed in wasm: {steps} steps in 40 iterations, {ms:.0} ms, {:.0} steps/s",
        steps as f64 / ms * 1e3
    );
}

async fn sleep_ms(ms: i32) {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        web_sys::window()
            .unwrap()
            .set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, ms)
            .unwrap();
    });
    wasm_bindgen_futures::JsFuture::from(promise).await.unwrap();
}

#[path = "common/cross_target.rs"]
mod cross_target;

#[wasm_bindgen_test]
fn a_saved_policy_drives_the_same_trajectory_as_natively() {
    // The same constants `tests/train.rs` checks natively: bit-identical episodes and training.
    assert_eq!(
        cross_target::policy_episode(),
        cross_target::EXPECTED_EPISODE
    );
    assert_eq!(
        cross_target::short_training(),
        cross_target::EXPECTED_TRAINING
    );
    // PPO's batched layers, tanh and Adam: the same parameters bit for bit.
    assert_eq!(
        cross_target::short_ppo_training(),
        cross_target::EXPECTED_PPO
    );
}

#[path = "common/untrusted_inputs.rs"]
mod untrusted_inputs;

/// The inputs of issue 38 that panicked, where `usize` is 32 bits wide: an episode number of
/// 1e9 overflowed the capacity here, and a v2 `.npy` header length the addition.
#[wasm_bindgen_test]
fn the_inputs_that_panicked_are_errors_on_32_bit_usize_too() {
    assert_eq!(usize::BITS, 32);
    untrusted_inputs::a_huge_episode_number_is_refused_not_a_capacity_overflow();
    untrusted_inputs::a_track_of_three_rows_once_its_duplicate_is_dropped_is_an_error();
    untrusted_inputs::a_npy_header_that_declares_four_gib_is_truncated();
    untrusted_inputs::a_track_of_200000_rows_is_refused_with_the_limit_and_10000_load();
    untrusted_inputs::a_row_far_off_the_track_is_outside_the_heatmap_not_an_overflow();
}

/// eframe's storage is not what the app writes with in the page (`files::store` writes local
/// storage itself, to hear its refusal); this stands in for it.
struct NoStorage;

impl eframe::Storage for NoStorage {
    fn get_string(&self, _: &str) -> Option<String> {
        None
    }
    fn set_string(&mut self, _: &str, _: String) {}
    fn remove_string(&mut self, _: &str) {}
    fn flush(&mut self) {}
}

/// A save larger than the browser's local storage quota (5 MiB in Chromium) is an error that
/// says how much and what the browser said; one that fits is stored.
#[wasm_bindgen_test]
fn a_save_over_the_storage_quota_says_so() {
    use reward_studio::app::io::files::store;
    let key = "reward-studio-test-quota";
    store(&mut NoStorage, key, "{}").unwrap();
    let local = web_sys::window().unwrap().local_storage().unwrap().unwrap();
    assert_eq!(local.get_item(key).unwrap().as_deref(), Some("{}"));
    let huge = "x".repeat(12 << 20);
    let why = store(&mut NoStorage, key, &huge).unwrap_err();
    assert!(
        why.starts_with("the browser refused 12 MiB of it (QuotaExceededError"),
        "{why}"
    );
    local.remove_item(key).unwrap();
}
