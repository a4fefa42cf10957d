//! The first screen, driven through AccessKit with egui_kittest (no GPU, no display).
#![cfg(not(target_arch = "wasm32"))]

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use reward_studio::RewardStudioApp;
use reward_studio::app::{DesignOrigin, State};
use reward_studio::track::source::TrackSource;

fn harness(state: State) -> Harness<'static, RewardStudioApp> {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .build_ui_state(
            |ui, app: &mut RewardStudioApp| {
                app.work(ui.ctx());
                for command in app.draw(ui) {
                    app.apply(command);
                }
            },
            RewardStudioApp::with_state(state),
        );
    settle(&mut harness);
    harness
}

/// Run frames until the app waits on nothing: Python answers come from other threads (and
/// wake the UI), so frames go on in real time while something waits on one. The app asks for
/// a frame every 100 ms meanwhile, which is not a UI that never settles.
fn settle(harness: &mut Harness<'static, RewardStudioApp>) {
    let started = std::time::Instant::now();
    // Runs that did not settle with nothing waiting: the frames that took an answer ask for
    // a few more; a UI that never settles fails.
    let mut unsettled = 0;
    loop {
        assert!(
            started.elapsed().as_secs() < 60,
            "still waiting on Python after 60 s"
        );
        if harness.state().is_waiting_on_python() {
            std::thread::sleep(std::time::Duration::from_millis(5));
            harness.step();
            continue;
        }
        match harness.try_run() {
            Ok(_) if !harness.state().is_waiting_on_python() => return,
            Ok(_) => {}
            Err(_) if harness.state().is_waiting_on_python() => {}
            Err(e) if unsettled >= 3 => panic!("{e}"),
            Err(_) => unsettled += 1,
        }
    }
}

#[test]
fn opens_on_reinvent_2018_with_its_facts() {
    let harness = harness(State::default());
    assert_eq!(
        harness.state().state().track,
        TrackSource::builtin("reinvent_base")
    );
    assert_eq!(
        harness.get_by_label("Track").value().as_deref(),
        Some("re:Invent 2018")
    );
    harness.get_by_label("17.709 m");
    harness.get_by_label("119");
}

#[test]
fn picking_a_track_in_the_list_switches_to_it() {
    let mut harness = harness(State::default());
    harness.get_by_label("Track").click();
    settle(&mut harness);
    harness.get_by_label("Ace Speedway (clockwise)").click();
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(
        app.state().track,
        TrackSource::builtin("2022_april_open_cw")
    );
    assert_eq!(app.track().track.waypoints_m().len(), 170);
    harness.get_by_label("50.281 m");
}

#[test]
fn a_saved_track_that_no_longer_exists_falls_back_with_a_message() {
    let state = State {
        track: TrackSource::builtin("no_such_track"),
        ..State::default()
    };
    let harness = harness(state);
    let app = harness.state();
    assert_eq!(app.state().track, TrackSource::builtin("reinvent_base"));
    let message = app.message().expect("a message");
    assert!(
        message.is_error && message.text.contains("\"no_such_track\""),
        "{}",
        message.text
    );
}

#[test]
fn state_survives_a_serde_round_trip_and_old_saves_load() {
    let mut state = State {
        track: TrackSource::builtin("Monaco"),
        ..State::default()
    };
    state.view.zoom = 2.5;
    let json = serde_json::to_string(&state).unwrap();
    assert_eq!(serde_json::from_str::<State>(&json).unwrap(), state);
    // A save from before the view existed still loads, with defaults for the rest, and its
    // track and preset fields are migrated.
    let old: State =
        serde_json::from_str(r#"{"track_stem":"Monaco","preset":"centerline"}"#).unwrap();
    assert_eq!(old.track, TrackSource::builtin("Monaco"));
    assert_eq!(
        old.design_origin,
        DesignOrigin::Preset {
            name: "centerline".to_owned()
        }
    );
    for (preset, origin) in [
        ("link", DesignOrigin::Link),
        (
            "mine.json",
            DesignOrigin::File {
                name: "mine.json".to_owned(),
            },
        ),
    ] {
        let old: State = serde_json::from_str(&format!(r#"{{"preset":"{preset}"}}"#)).unwrap();
        assert_eq!(old.design_origin, origin);
    }
    // What is saved now holds none of the old fields.
    let saved = serde_json::to_string(&old).unwrap();
    assert!(
        !saved.contains("track_stem") && !saved.contains("\"preset\":"),
        "{saved}"
    );
    assert_eq!(old.view.zoom, 1.0);
}

#[test]
fn a_dropped_track_file_is_used_and_a_bad_one_keeps_the_current_track() {
    let mut harness = harness(State::default());
    let bytes = reward_studio::track::catalog::find("Oval_track")
        .unwrap()
        .npy_bytes()
        .unwrap()
        .to_vec();
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "my_oval.npy".to_owned(),
            bytes,
        });
    settle(&mut harness);
    assert_eq!(harness.state().track().id, "my_oval.npy");
    assert_eq!(harness.state().track().track.waypoints_m().len(), 102);
    harness.get_by_label("my_oval.npy");

    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "broken.npy".to_owned(),
            bytes: b"\x93NUMPY\x01\x00".to_vec(),
        });
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(
        app.track().id,
        "my_oval.npy",
        "the bad file did not replace the track"
    );
    let message = app.message().unwrap();
    assert!(message.is_error);
    assert!(
        message.text.starts_with("broken.npy: file is truncated"),
        "{}",
        message.text
    );
    // The user track survives a reload (it is in the saved state).
    let reloaded = RewardStudioApp::with_state(app.state().clone());
    assert_eq!(reloaded.track().track, app.track().track);
}

#[test]
fn driving_in_reverse_reverses_the_waypoints() {
    let mut harness = harness(State::default());
    harness.get_by_label("Drive in reverse").click();
    settle(&mut harness);
    let app = harness.state();
    assert!(app.state().reverse);
    assert!(!app.track().track.is_ccw());
    harness.get_by_label("clockwise");
}

#[test]
fn moving_a_slider_changes_the_design_and_the_plotted_reward() {
    let mut harness = harness(State::default());
    let before = harness.state().episode().total_reward();
    assert_eq!(harness.state().state().design.velocity.target_mps, 1.0);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "v_target")
        .set_value_accesskit(0.8);
    settle(&mut harness);
    let app = harness.state();
    assert!((app.state().design.velocity.target_mps - 0.8).abs() < 1e-9);
    // The episode re-ran: pure pursuit commands 1 m/s here, so every velocity term drops from
    // e^0 = 1 to e^(−3·0.2) = 0.549.
    let after = app.episode().total_reward();
    let calls = app.episode().steps.len() as f64 - 1.0;
    assert!(
        (before - after - calls * (1.0 - (-0.6f64).exp())).abs() < 1e-6 * calls,
        "{before} → {after}"
    );
}

#[test]
fn switching_preset_replaces_the_design_and_reset_restores_it() {
    let mut harness = harness(State::default());
    harness.get_by_label("Preset").click();
    settle(&mut harness);
    harness.get_by_label("centerline").click();
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.state().design_origin.preset(), Some("centerline"));
    assert!(app.state().design.centerline.enabled && !app.state().design.progress.enabled);
    // The centre-line reward pays at most 1 a step.
    let m = app.episode().metrics();
    assert!(m.mean_reward <= 1.0 && m.mean_reward > 0.5, "{m:?}");
    // Turn the step cost on, then reset to the preset.
    harness.get_by_label("Step cost on").click_accesskit();
    settle(&mut harness);
    assert!(harness.state().state().design.step_cost.enabled);
    harness.get_by_label("Reset to preset").click_accesskit();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().design,
        reward_studio::reward::presets::preset("centerline").unwrap()
    );
}

#[test]
fn the_export_panel_shows_the_python_of_the_current_design() {
    let mut harness = harness(State::default());
    harness.get_by_label("Export").click();
    settle(&mut harness);
    assert!(harness.state().state().show_export);
    // The rule check passed and the preview holds the entry point.
    harness.get_by_label_contains("Passes the validator's static rules");
    harness.get_by_label_contains("def reward_function(params):");
    harness.get_by_label("Copy to clipboard").click_accesskit();
    settle(&mut harness);
    let message = harness.state().message().expect("a message").text.clone();
    assert_eq!(message, "Copied reward_function.py.");
    // A design change is in the preview at once.
    harness.get_by_label("Preset").click();
    settle(&mut harness);
    harness.get_by_label("zigzag").click();
    settle(&mut harness);
    harness.get_by_label_contains("ZIGZAG_ON = True");
}

#[test]
fn a_dropped_design_is_used_and_a_bad_one_keeps_the_current_design() {
    let mut harness = harness(State::default());
    let mut design = reward_studio::reward::presets::preset("borders").unwrap();
    design.borders.margin_m = 0.1;
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "mine.design.json".to_owned(),
            bytes: design.to_json().into_bytes(),
        });
    settle(&mut harness);
    assert_eq!(harness.state().state().design, design);
    assert_eq!(
        harness.state().state().design_origin,
        DesignOrigin::File {
            name: "mine.design.json".to_owned()
        }
    );
    // A design with a field out of range: the message names the file and the field, and the
    // design in use stays.
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "bad.design.json".to_owned(),
            bytes:
                br#"{"format": "reward-studio-design", "version": 1, "borders": {"margin_m": 7}}"#
                    .to_vec(),
        });
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.state().design, design);
    let message = app.message().expect("a message");
    assert!(message.is_error);
    assert_eq!(
        message.text,
        "bad.design.json: borders.margin_m = 7 is outside its range [0, 1]"
    );
    harness.get_by_label_contains("borders.margin_m = 7");
}

#[test]
fn playback_buttons_and_keys_move_through_the_episode() {
    let mut harness = harness(State::default());
    let steps = harness.state().episode().steps.len();
    assert_eq!(harness.state().playback(), (steps - 1, false));
    harness.get_by_label("Restart").click_accesskit();
    harness.run_steps(3);
    let (step, playing) = harness.state().playback();
    assert!(playing && step < steps / 2, "{step}");
    harness.key_press(egui::Key::Space);
    settle(&mut harness);
    let (paused_at, playing) = harness.state().playback();
    assert!(!playing);
    harness.key_press(egui::Key::ArrowRight);
    settle(&mut harness);
    assert_eq!(harness.state().playback().0, paused_at + 1);
    harness.get_by_label("Step back").click_accesskit();
    settle(&mut harness);
    assert_eq!(harness.state().playback().0, paused_at);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "Playback step")
        .set_value_accesskit(100.0);
    settle(&mut harness);
    assert_eq!(harness.state().playback(), (100, false));
    // The help overlay lists the shortcuts.
    harness.key_press(egui::Key::F1);
    settle(&mut harness);
    harness.get_by_label("Keyboard shortcuts");
    harness.get_by_label("play / pause");
}

#[test]
fn the_second_plot_stacks_the_chosen_traces() {
    use reward_studio::app::panels::plot_panel::TraceKind;
    let mut harness = harness(State::default());
    assert_eq!(harness.state().state().traces, vec![TraceKind::Curvature]);
    harness.get_by_label("Second plot").click();
    settle(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::CheckBox, "Steering")
        .click();
    settle(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::CheckBox, "Speed")
        .click();
    settle(&mut harness);
    // In the menu's order, whatever order they were ticked in.
    assert_eq!(
        harness.state().state().traces,
        vec![TraceKind::Curvature, TraceKind::Speed, TraceKind::Steering]
    );
    harness
        .get_by_role_and_label(egui::accesskit::Role::CheckBox, "Centre-line curvature")
        .click();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().traces,
        vec![TraceKind::Speed, TraceKind::Steering]
    );
    assert_eq!(
        harness.get_by_label("Second plot").value().as_deref(),
        Some("Speed, Steering")
    );
}

fn shared(file: &str) -> Vec<u8> {
    std::fs::read(format!(
        "{}/../shared/logs/{file}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

#[test]
fn undo_and_redo_step_through_design_changes() {
    let mut harness = harness(State::default());
    let original = harness.state().state().design.clone();
    let undo = |h: &Harness<'static, RewardStudioApp>| {
        use egui_kittest::kittest::NodeT as _;
        h.get_by_label("Undo").accesskit_node().is_disabled()
    };
    assert!(undo(&harness), "nothing to undo at first");
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "v_target")
        .set_value_accesskit(0.8);
    settle(&mut harness);
    let changed = harness.state().state().design.clone();
    assert_ne!(changed, original);
    let total_changed = harness.state().episode().total_reward();
    harness.get_by_label("Undo").click_accesskit();
    settle(&mut harness);
    assert_eq!(harness.state().state().design, original);
    assert_ne!(harness.state().episode().total_reward(), total_changed);
    harness.get_by_label("Redo").click_accesskit();
    settle(&mut harness);
    assert_eq!(harness.state().state().design, changed);
    assert_eq!(harness.state().episode().total_reward(), total_changed);
    // A preset switch is a step too, and Ctrl+Z undoes it.
    harness.get_by_label("Preset").click();
    settle(&mut harness);
    harness.get_by_label("zigzag").click();
    settle(&mut harness);
    assert_eq!(harness.state().state().design.name, "zigzag");
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut harness);
    assert_eq!(harness.state().state().design, changed);
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
    settle(&mut harness);
    assert_eq!(harness.state().state().design.name, "zigzag");
}

#[test]
fn switching_the_driver_to_greedy_and_to_a_constant_speed() {
    let mut harness = harness(State::default());
    let pure_pursuit = harness.state().episode().clone();
    harness.get_by_label("Greedy").click_accesskit();
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(
        app.state().driver.kind,
        reward_studio::app::DriverKind::Greedy
    );
    assert_ne!(app.episode().steps, pure_pursuit.steps);
    harness.get_by_label("Pure pursuit").click_accesskit();
    settle(&mut harness);
    assert_eq!(harness.state().episode().steps, pure_pursuit.steps);
    harness.get_by_label("Speed plan").click_accesskit();
    settle(&mut harness);
    harness.get_by_label("Constant").click_accesskit();
    settle(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "Speed")
        .set_value_accesskit(0.7);
    settle(&mut harness);
    // Every command is 0.7 m/s (inside the default 0.5–1 m/s range).
    let episode = harness.state().episode();
    assert!(
        episode
            .steps
            .iter()
            .all(|s| (s.action.speed_mps - 0.7).abs() < 1e-12)
    );
    assert!(episode.lap_time_secs().unwrap() > pure_pursuit.lap_time_secs().unwrap());
}

#[test]
fn a_dropped_log_is_replayed_on_its_track_and_re_scored() {
    let mut harness = harness(State::default());
    // Start elsewhere: the log's track_len says re:Invent 2018, so the app switches to it.
    harness
        .state_mut()
        .apply(reward_studio::app::Command::SelectTrack(
            "Monaco".to_owned(),
        ));
    settle(&mut harness);
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "eval.csv".to_owned(),
            bytes: shared("console-evaluation-simtrace-0-iteration.csv"),
        });
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.track().id, "reinvent_base");
    assert_eq!(
        app.state().driver.kind,
        reward_studio::app::DriverKind::Replay
    );
    let message = app.message().unwrap().text.clone();
    assert!(
        message.contains("3 episodes") && message.contains("switched"),
        "{message}"
    );
    // The replayed episode follows the log's rows (positions as logged).
    let text = String::from_utf8(shared("console-evaluation-simtrace-0-iteration.csv")).unwrap();
    let log = reward_studio::deepracer::simtrace::parse_log(&text).unwrap();
    let first = &reward_studio::deepracer::simtrace::episode_ranges(&log.rows)[0];
    let episode = app.episode().clone();
    assert_eq!(episode.steps.len(), first.len());
    for (step, row) in episode.steps.iter().zip(&log.rows[first.clone()]) {
        assert_eq!((step.params.x, step.params.y), (row.x_m, row.y_m));
    }
    // Re-scored: another design changes the rewards, not the path.
    harness.get_by_label("Preset").click();
    settle(&mut harness);
    harness.get_by_label("centerline").click();
    settle(&mut harness);
    let rescored = harness.state().episode();
    assert_ne!(rescored.total_reward(), episode.total_reward());
    assert_eq!(
        reward_studio::sim::front_points_m(&rescored.steps),
        reward_studio::sim::front_points_m(&episode.steps)
    );
    // The second episode is another lap.
    harness.get_by_label("Log episode").click_accesskit();
    settle(&mut harness);
    harness
        .get_by_label_contains("1: episode")
        .click_accesskit();
    settle(&mut harness);
    assert_eq!(harness.state().state().driver.replay_episode, 1);
    assert_ne!(harness.state().episode().steps.len(), episode.steps.len());
    // A file that is not a log says so and keeps the replay.
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "notes.txt".to_owned(),
            bytes: b"hello".to_vec(),
        });
    settle(&mut harness);
    let app = harness.state();
    let message = app.message().unwrap();
    assert!(
        message.is_error && message.text.starts_with("notes.txt: no steps"),
        "{}",
        message.text
    );
    assert_eq!(app.state().driver.replay_episode, 1);
}

#[test]
fn model_metadata_loads_into_the_action_space_and_a_bad_one_is_refused() {
    let mut harness = harness(State::default());
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "model_metadata.json".to_owned(),
            bytes: shared("drfc-model_metadata.json"),
        });
    settle(&mut harness);
    let app = harness.state();
    let expected = reward_studio::deepracer::action_space::ModelMetadata::from_json(
        "m",
        &String::from_utf8(shared("drfc-model_metadata.json")).unwrap(),
    )
    .unwrap()
    .action_space;
    assert_eq!(app.state().action_space, expected);
    // The live episode drives with it: every command is one of its actions (discrete) or
    // inside its ranges (continuous).
    for step in &app.episode().steps {
        assert_eq!(app.state().action_space.nearest(step.action), step.action);
    }
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "bad_metadata.json".to_owned(),
            bytes: br#"{"action_space": {"speed": {"low": 0.5, "high": 9}, "steering_angle": {"low": -30, "high": 30}}, "action_space_type": "continuous"}"#.to_vec(),
        });
    settle(&mut harness);
    let app = harness.state();
    let message = app.message().unwrap();
    assert!(
        message.is_error && message.text.starts_with("bad_metadata.json:"),
        "{}",
        message.text
    );
    assert_eq!(app.state().action_space, expected);
}

#[test]
fn the_action_space_editor_switches_to_a_discrete_list() {
    let mut harness = harness(State::default());
    harness.get_by_label("Action space").click_accesskit();
    settle(&mut harness);
    harness.get_by_label("Discrete").click_accesskit();
    settle(&mut harness);
    let app = harness.state();
    let reward_studio::deepracer::action_space::ActionSpace::Discrete { actions } =
        &app.state().action_space
    else {
        panic!("not discrete: {:?}", app.state().action_space);
    };
    // The console's 5 × 2 grid over ±30° and up to 1 m/s.
    assert_eq!(actions.len(), 10);
    assert_eq!(actions[0].steering_angle_deg, -30.0);
    assert_eq!(actions[9].speed_mps, 1.0);
    harness
        .get_all_by_label("Remove")
        .next()
        .unwrap()
        .click_accesskit();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().action_space.candidates(1, 1).len(),
        9
    );
}

#[test]
fn the_action_space_panel_fits_the_racing_line_and_reports_the_fit() {
    use reward_studio::app::Command;
    use reward_studio::deepracer::action_space::ActionSpace;
    let mut harness = harness(State::default());
    harness.get_by_label("Action space").click_accesskit();
    settle(&mut harness);
    harness
        .get_by_label("Fit to the racing line")
        .click_accesskit();
    settle(&mut harness);
    let app = harness.state();
    let ActionSpace::Discrete { actions } = &app.state().action_space else {
        panic!("not discrete: {:?}", app.state().action_space);
    };
    // The default: 15 actions up to 4 m/s, and the fit that made them.
    assert_eq!(actions.len(), 15);
    let fitted = app.fitted_actions().expect("the fit is kept");
    assert_eq!(fitted.space, app.state().action_space);
    assert_eq!(fitted.usage.iter().sum::<usize>(), fitted.coverage.commands);
    assert_eq!(
        fitted.fitted_lap.status,
        reward_studio::sim::Status::LapComplete
    );
    let max_speed = app.state().action_space.max_speed_mps();
    assert!(max_speed > 3.0 && max_speed <= 4.0, "{max_speed}");
    // The live episode is driven within it: every command is one of the actions.
    assert!(
        app.episode()
            .steps
            .iter()
            .all(|s| actions.contains(&s.action))
    );
    // The report and the editor's step shares are shown.
    let report = format!("of the line's {} steps within 3°", fitted.coverage.commands);
    assert!(harness.query_by_label_contains(&report).is_some());
    let steps_labels =
        |h: &Harness<'static, RewardStudioApp>| h.query_all_by_label("Steps").count();
    let with_shares = steps_labels(&harness);
    // Continuous: the ranges holding every command.
    harness.get_by_label("Continuous fit").click_accesskit();
    settle(&mut harness);
    assert!(harness.state().state().action_fit.continuous);
    harness
        .get_by_label("Fit to the racing line")
        .click_accesskit();
    settle(&mut harness);
    let app = harness.state();
    assert!(matches!(
        app.state().action_space,
        ActionSpace::Continuous { .. }
    ));
    assert_eq!(app.fitted_actions().unwrap().coverage.share(), 1.0);
    // A changed space is no longer the fitted one: the report goes.
    harness
        .state_mut()
        .apply(Command::SetActionSpace(ActionSpace::default()));
    settle(&mut harness);
    assert!(harness.query_by_label_contains("of the line's").is_none());
    // (The editor's step-share column went with it.)
    assert_eq!(steps_labels(&harness), with_shares - 1);
    // No line fits a margin of 0.5 m on this track: the error says so, the space stays.
    let mut design = harness.state().state().design.clone();
    design.line.margin_m = 0.5;
    harness.state_mut().apply(Command::SetDesign {
        design: Box::new(design),
        gesture: false,
    });
    let settings = harness.state().state().action_fit.clone();
    harness.state_mut().apply(Command::FitActionSpace(settings));
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.state().action_space, ActionSpace::default());
    let message = app.message().unwrap();
    assert!(
        message.is_error
            && message
                .text
                .starts_with("reinvent_base: no racing line to fit"),
        "{}",
        message.text
    );
}

#[test]
fn the_default_layout_fits_1280_by_720() {
    let mut harness = Harness::builder()
        .with_size(egui::vec2(1280.0, 720.0))
        .build_ui_state(
            |ui, app: &mut RewardStudioApp| {
                app.work(ui.ctx());
                for command in app.draw(ui) {
                    app.apply(command);
                }
            },
            RewardStudioApp::with_state(State::default()),
        );
    settle(&mut harness);
    // The designer keeps its default width (no long line widens it), so the track view gets
    // most of the window, and the playback bar's last control is inside the window.
    let track_picker = harness.get_by_label("Track").rect();
    assert!(track_picker.right() < 400.0, "{track_picker:?}");
    let speed = harness.get_by_label("Playback speed").rect();
    assert!(speed.right() <= 1280.0, "{speed:?}");
    let second_plot = harness.get_by_label("Second plot").rect();
    assert!(second_plot.right() <= 1280.0, "{second_plot:?}");
}

#[test]
fn track_overlays_switch_and_the_look_ahead_point_follows_the_driver() {
    use egui_kittest::kittest::NodeT as _;
    use reward_studio::app::canvas::track_view::CentreColour;
    let mut harness = harness(State::default());
    assert_eq!(
        harness.state().state().view.centre_colour,
        CentreColour::Plain
    );
    harness.get_by_label("straight / curve").click();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().view.centre_colour,
        CentreColour::Segments
    );
    harness.get_by_label("curvature").click();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().view.centre_colour,
        CentreColour::Curvature
    );
    let look_ahead = |h: &Harness<'static, RewardStudioApp>| {
        h.get_by_label("Look-ahead point")
            .accesskit_node()
            .is_disabled()
    };
    assert!(!look_ahead(&harness));
    harness.get_by_label("Greedy").click_accesskit();
    settle(&mut harness);
    assert!(look_ahead(&harness), "greedy has no look-ahead point");
    // The overlay choice is part of the saved state.
    let json = serde_json::to_string(harness.state().state()).unwrap();
    assert!(json.contains("\"centre_colour\":\"curvature\""), "{json}");
}

#[test]
fn a_large_log_shows_its_progress_and_can_be_cancelled() {
    // 60 copies of a real evaluation trace's rows: about 7 MB, several frames of reading.
    let text = String::from_utf8(shared("console-evaluation-simtrace-0-iteration.csv")).unwrap();
    let (header, body) = text.split_once('\n').unwrap();
    let big = format!("{header}\n{}", body.repeat(60));
    let load = |h: &mut Harness<'static, RewardStudioApp>| {
        h.state_mut().apply(reward_studio::app::Command::LoadFile {
            file: "big.csv".to_owned(),
            bytes: big.clone().into_bytes(),
        })
    };
    let mut harness = harness(State::default());
    let before = harness.state().episode().clone();
    load(&mut harness);
    let first = harness.state().loading_progress().expect("still reading");
    assert!(first > 0.0 && first < 0.5, "{first}");
    harness.step();
    let second = harness.state().loading_progress().expect("still reading");
    assert!(second > first, "{first} → {second}");
    // The progress bar says what it reads.
    harness.get_by_label_contains("Reading big.csv:");
    harness.get_by_label("Cancel").click_accesskit();
    settle(&mut harness);
    let app = harness.state();
    assert!(app.loading_progress().is_none());
    assert!(app.loaded_log().is_none());
    assert_eq!(app.episode(), &before, "nothing changed");
    assert_eq!(app.message().unwrap().text, "Stopped reading big.csv.");
    // Read to the end, it is used.
    load(&mut harness);
    harness.run_steps(12);
    let app = harness.state();
    assert!(app.loading_progress().is_none());
    let rows = body.lines().filter(|l| !l.trim().is_empty()).count() * 60;
    assert_eq!(app.loaded_log(), Some(("big.csv", rows)));
}

#[test]
fn the_trained_driver_learns_laps_live_and_restarts_on_a_design_change() {
    let mut harness = harness(State::default());
    harness.get_by_label("Trained").click_accesskit();
    harness.step();
    assert_eq!(harness.state().training_iterations(), Some(0));
    // A few candidates a frame: after enough frames the policy laps from the start line.
    let mut frames = 0;
    while harness.state().training_iterations().unwrap() < 6 {
        harness.step();
        frames += 1;
        assert!(frames < 400, "training stalled");
    }
    let app = harness.state();
    assert_eq!(
        app.episode().status,
        reward_studio::sim::Status::LapComplete,
        "{:?}",
        app.episode().metrics()
    );
    harness.get_by_label("What does this reward teach?");
    harness.get_by_label_contains("Trained lap");
    harness.get_by_label_contains("Pure pursuit's line is the dashed magenta line");
    // Pause stops the iterations; a slider change starts a new run from zero.
    harness.get_by_label("Pause").click_accesskit();
    harness.step();
    let paused_at = harness.state().training_iterations().unwrap();
    for _ in 0..20 {
        harness.step();
    }
    assert_eq!(harness.state().training_iterations(), Some(paused_at));
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "v_target")
        .set_value_accesskit(0.8);
    harness.step();
    assert!(harness.state().training_iterations().unwrap() < paused_at);
}

#[test]
fn the_trained_driver_trains_with_ppo_and_its_hyperparameters_restart_it() {
    use egui::accesskit::Role;
    let mut harness = harness(State::default());
    harness.get_by_label("Trained").click_accesskit();
    harness.step();
    harness.get_by_label("PPO").click_accesskit();
    harness.step();
    harness.get_by_label("Hyperparameters").click_accesskit();
    harness.step();
    // Quick iterations: 5 episodes, one epoch.
    harness
        .get_by_role_and_label(Role::Slider, "Episodes between updates")
        .set_value_accesskit(5.0);
    harness.step();
    harness
        .get_by_role_and_label(Role::Slider, "Number of epochs")
        .set_value_accesskit(1.0);
    harness.step();
    let driver = harness.state().state().driver.clone();
    assert_eq!(driver.algorithm, reward_studio::train::Algorithm::Ppo);
    assert_eq!(driver.hyperparameters.num_episodes_between_training, 5);
    assert_eq!(driver.hyperparameters.num_epochs, 1);
    let mut frames = 0;
    while harness.state().training_iterations().unwrap() < 2 {
        harness.step();
        frames += 1;
        assert!(frames < 400, "PPO stalled");
    }
    harness.get_by_label_contains("PPO (DeepRacer-like) iteration 2 of 50");
    // Another hyperparameter: a new run from zero.
    harness
        .get_by_role_and_label(Role::Slider, "Entropy")
        .set_value_accesskit(0.05);
    harness.step();
    assert_eq!(harness.state().training_iterations(), Some(0));
    // Console defaults restores them.
    harness.get_by_label("Console defaults").click_accesskit();
    harness.step();
    assert_eq!(
        harness.state().state().driver.hyperparameters,
        reward_studio::train::ppo::Hyperparameters::default()
    );
}

#[test]
fn a_dropped_policy_drives_and_a_broken_one_is_refused() {
    use reward_studio::policy::{Policy, PolicyDriver};
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::Simulator;
    use reward_studio::train::{TrainSettings, Trainer};
    // A policy trained natively for a few iterations.
    let track = reward_studio::track::catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap();
    let sim = Simulator::new(&track);
    let mut trainer = Trainer::new(
        &sim,
        presets::preset("paper").unwrap(),
        TrainSettings::default(),
    );
    for _ in 0..3 {
        trainer.iterate(&sim).unwrap();
    }
    let policy = trainer.policy();
    let mut harness = harness(State::default());
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "policy.json".to_owned(),
            bytes: policy.to_json().into_bytes(),
        });
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(
        app.state().driver.kind,
        reward_studio::app::DriverKind::LoadedPolicy
    );
    assert_eq!(app.loaded_policy_file(), Some("policy.json"));
    // The live episode is the policy's own episode from the start line.
    let mut engine = RewardEngine::new(app.state().design.clone());
    let expected = sim.run_episode(&mut PolicyDriver::new(&policy, &track), &mut engine, 0.0);
    assert_eq!(app.episode().steps, expected.steps);
    harness.get_by_label_contains("policy.json drives");
    // A policy whose layer does not fit: the message names the file and the field; the
    // loaded policy stays.
    let mut broken: Policy = policy.clone();
    broken.layers[0].bias.push(1.0);
    harness
        .state_mut()
        .apply(reward_studio::app::Command::LoadFile {
            file: "broken.json".to_owned(),
            bytes: serde_json::to_vec(&broken).unwrap(),
        });
    settle(&mut harness);
    let app = harness.state();
    let message = app.message().unwrap();
    assert!(
        message.is_error && message.text.starts_with("broken.json: layers[0].bias"),
        "{}",
        message.text
    );
    assert_eq!(app.loaded_policy_file(), Some("policy.json"));
    assert_eq!(app.episode().steps, expected.steps);
}

/// A five-point drawing (a valid track), as in the drawn-track unit tests.
fn pentagon() -> reward_studio::track::drawn::DrawnTrack {
    let mut drawn = reward_studio::track::drawn::DrawnTrack::default();
    for (x, y) in [(0.0, 0.0), (6.0, 0.0), (7.0, 4.0), (3.0, 6.0), (-1.0, 4.0)] {
        drawn.push(x, y);
    }
    drawn
}

/// Click the harness at `pos` (a real pointer press and release, as a user's click).
fn click_at(harness: &mut Harness<'static, RewardStudioApp>, pos: egui::Pos2) {
    harness.hover_at(pos);
    harness.drag_at(pos);
    harness.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    settle(harness);
}

#[test]
fn drawing_a_track_by_clicking_five_points_drives_it_and_undo_takes_a_point_back() {
    let mut harness = harness(State::default());
    harness.get_by_label("Draw track").click();
    settle(&mut harness);
    assert!(harness.state().state().editing);
    let canvas = harness.get_by_label("Track editor canvas").rect();
    let at = |fx: f32, fy: f32| {
        egui::pos2(
            canvas.left() + fx * canvas.width(),
            canvas.top() + fy * canvas.height(),
        )
    };
    let clicks = [
        (0.3, 0.7),
        (0.7, 0.7),
        (0.8, 0.45),
        (0.5, 0.25),
        (0.2, 0.45),
    ];
    for (k, (fx, fy)) in clicks.iter().enumerate() {
        click_at(&mut harness, at(*fx, *fy));
        assert_eq!(harness.state().state().drawn.controls.len(), k + 1);
    }
    let app = harness.state();
    // Five points make a track: it is the track in use, and the car laps it.
    assert_eq!(app.track().id, "My track (drawn)");
    assert!(app.track().track.is_closed());
    assert_eq!(app.episode().metrics().status.label(), "lap complete");
    let waypoints = app.track().track.waypoints_m().len();
    harness.get_by_label_contains(&format!("5 control points, {waypoints} waypoints"));

    // Undo takes the fifth point back (a four-point track), redo brings it again.
    harness.get_by_label("Undo drawing").click();
    settle(&mut harness);
    assert_eq!(harness.state().state().drawn.controls.len(), 4);
    assert_ne!(harness.state().track().track.waypoints_m().len(), waypoints);
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Y);
    settle(&mut harness);
    assert_eq!(harness.state().state().drawn.controls.len(), 5);
    assert_eq!(harness.state().track().track.waypoints_m().len(), waypoints);

    // Dragging point 2 moves it (one undo step for the whole drag).
    let before = harness.state().state().drawn.controls[2];
    let from = at(0.8, 0.45);
    harness.hover_at(from);
    harness.drag_at(from);
    settle(&mut harness);
    for k in 1..=5 {
        harness.hover_at(from + egui::vec2(8.0 * k as f32, -6.0 * k as f32));
        settle(&mut harness);
    }
    harness.drop_at(from + egui::vec2(40.0, -30.0));
    settle(&mut harness);
    let after = harness.state().state().drawn.controls[2];
    assert!(
        after.x_m > before.x_m && after.y_m > before.y_m,
        "{before:?} → {after:?}"
    );
    // A second drag is a step of its own: undo takes back only the second.
    let moved = after;
    let from = from + egui::vec2(40.0, -30.0);
    harness.hover_at(from);
    harness.drag_at(from);
    settle(&mut harness);
    for k in 1..=3 {
        harness.hover_at(from + egui::vec2(0.0, 10.0 * k as f32));
        settle(&mut harness);
    }
    harness.drop_at(from + egui::vec2(0.0, 30.0));
    settle(&mut harness);
    assert_ne!(harness.state().state().drawn.controls[2], moved);
    harness.get_by_label("Undo drawing").click();
    settle(&mut harness);
    assert_eq!(harness.state().state().drawn.controls[2], moved);
    harness.get_by_label("Undo drawing").click();
    settle(&mut harness);
    assert_eq!(harness.state().state().drawn.controls[2], before);

    // A right-click on a point deletes it.
    harness.hover_at(at(0.5, 0.25));
    harness.event(egui::Event::PointerButton {
        pos: at(0.5, 0.25),
        button: egui::PointerButton::Secondary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    harness.event(egui::Event::PointerButton {
        pos: at(0.5, 0.25),
        button: egui::PointerButton::Secondary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    settle(&mut harness);
    assert_eq!(harness.state().state().drawn.controls.len(), 4);

    // Done: the track view again, on the drawn track.
    harness.get_by_label("Done").click();
    settle(&mut harness);
    assert!(!harness.state().state().editing);
    assert_eq!(harness.state().track().id, "My track (drawn)");
}

#[test]
fn a_drawing_that_is_not_a_track_says_why_and_keeps_the_track_in_use() {
    let mut harness = harness(State::default());
    harness.get_by_label("Draw track").click();
    settle(&mut harness);
    let canvas = harness.get_by_label("Track editor canvas").rect();
    click_at(&mut harness, canvas.center());
    click_at(&mut harness, canvas.center() + egui::vec2(100.0, 0.0));
    harness.get_by_label("2 control points: a closed track needs at least 3");
    assert_eq!(harness.state().track().id, "reinvent_base");
}

#[test]
fn pinning_a_and_moving_a_slider_shows_the_difference_in_the_table() {
    let mut harness = harness(State::default());
    harness.get_by_label("Compare A/B").click();
    settle(&mut harness);
    harness.get_by_label("Pin as A").click();
    settle(&mut harness);
    assert!(harness.state().state().pinned.is_some());
    // B = A so far: no difference.
    harness.get_by_label("B is the same as A: change a slider.");
    let total_a = harness.state().episode().total_reward();
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "v_target")
        .set_value_accesskit(0.8);
    settle(&mut harness);
    let total_b = harness.state().episode().total_reward();
    assert!(total_b < total_a);
    // The table's B − A of the total reward, to its 3 decimals.
    harness.get_by_label(&format!("{:+.3}", total_b - total_a));
    harness.get_by_label("velocity.target_mps: 1.0 → 0.8");
    // Colour the trail by the difference, then unpin.
    harness.get_by_label("Colour the trail by B − A").click();
    settle(&mut harness);
    assert!(harness.state().state().trail_by_difference);
    harness.get_by_label("Unpin").click();
    settle(&mut harness);
    assert!(harness.state().state().pinned.is_none());
}

#[test]
fn a_copied_link_opens_the_same_design_and_drawn_track_in_a_new_app() {
    let mut harness = harness(State::default());
    let drawn = pentagon();
    let app = harness.state_mut();
    app.apply(reward_studio::app::Command::SetDrawn {
        drawn: Box::new(drawn),
        gesture: false,
    });
    app.apply(reward_studio::app::Command::SelectPreset(
        "centerline".to_owned(),
    ));
    settle(&mut harness);
    harness.get_by_label("Link").click();
    settle(&mut harness);
    harness.get_by_label("Copy link").click();
    // The frame that sees the click, then the one that hands the text to the clipboard.
    let mut copied = false;
    for _ in 0..3 {
        harness.step();
        copied |=
            harness.output().platform_output.commands.iter().any(
                |c| matches!(c, egui::OutputCommand::CopyText(text) if text.starts_with("#rs1.")),
            );
    }
    assert!(copied, "the link went to the clipboard");
    settle(&mut harness);
    let link = harness
        .state()
        .status_json()
        .parse::<serde_json::Value>()
        .unwrap()["link"]
        .as_str()
        .unwrap()
        .to_owned();

    // A fresh app opened on the link: the same design, action space and track.
    let mut other = self::harness(State::default());
    other
        .state_mut()
        .apply(reward_studio::app::Command::OpenLink(format!(
            "http://127.0.0.1:8080/#{link}"
        )));
    settle(&mut other);
    let (a, b) = (harness.state(), other.state());
    assert_eq!(b.state().design, a.state().design);
    assert_eq!(b.state().action_space, a.state().action_space);
    assert_eq!(b.track().track, a.track().track);
    assert_eq!(b.state().drawn, a.state().drawn);
    assert_eq!(b.episode(), a.episode());
    // The link's drawing replaced the new app's (empty) one: undo in the editor brings it back.
    other
        .state_mut()
        .apply(reward_studio::app::Command::UndoDrawing);
    assert!(other.state().state().drawn.controls.is_empty());

    // A damaged link says so, and nothing changes.
    let before = other.state().state().clone();
    other
        .state_mut()
        .apply(reward_studio::app::Command::OpenLink(format!(
            "#{}",
            &link[..link.len() - 5]
        )));
    settle(&mut other);
    assert_eq!(other.state().state(), &before);
    let message = other.state().message().unwrap();
    assert!(
        message.is_error && message.text.starts_with("link: "),
        "{}",
        message.text
    );
}

#[test]
fn the_paper_view_draws_the_five_figures_of_the_design() {
    let mut harness = harness(State::default());
    harness.get_by_label("Paper").click();
    settle(&mut harness);
    harness.get_by_label("The paper's figures");
    harness.get_by_label_contains("Figure 1: Velocity reward against velocity error");
    harness.get_by_label_contains("Figure 5: Steering penalty along the pure-pursuit lap");
    harness.get_by_label("R = e^(−α·|v_target − v|)");
}

#[test]
fn the_trained_driver_learns_on_a_drawn_track_and_starts_again_when_it_is_redrawn() {
    let mut harness = harness(State::default());
    let mut drawn = pentagon();
    let set = |harness: &mut Harness<'static, RewardStudioApp>,
               drawn: &reward_studio::track::drawn::DrawnTrack| {
        harness
            .state_mut()
            .apply(reward_studio::app::Command::SetDrawn {
                drawn: Box::new(drawn.clone()),
                gesture: false,
            });
    };
    set(&mut harness, &drawn);
    settle(&mut harness);
    harness.get_by_label("Trained").click_accesskit();
    harness.step();
    let mut frames = 0;
    while harness.state().training_iterations().unwrap() < 3 {
        harness.step();
        frames += 1;
        assert!(frames < 400, "training stalled");
    }
    assert_eq!(harness.state().track().id, "My track (drawn)");
    // Moving a point keeps the track's name but changes its geometry: a new run.
    drawn.controls[2].x_m += 0.5;
    set(&mut harness, &drawn);
    harness.step();
    assert!(harness.state().training_iterations().unwrap() < 3);
}

#[test]
fn a_own_trajectory_is_the_run_its_design_gave_and_the_same_trajectory_is_b_rescored() {
    let mut harness = harness(State::default());
    harness.get_by_label("Greedy").click_accesskit();
    settle(&mut harness);
    // Greedy looks ahead with the reward, so its run depends on the design.
    let run_a = harness.state().episode().clone();
    harness.get_by_label("Compare A/B").click();
    settle(&mut harness);
    harness.get_by_label("Pin as A").click();
    settle(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "v_target")
        .set_value_accesskit(0.6);
    settle(&mut harness);
    let app = harness.state();
    let run_b = app.episode().clone();
    assert_ne!(run_b.steps, run_a.steps, "greedy drove differently for B");
    // Same trajectory: B's run, every step scored by A.
    let same = app.comparison_episode().unwrap();
    assert_eq!(same.steps.len(), run_b.steps.len());
    assert!(
        same.steps
            .iter()
            .zip(&run_b.steps)
            .all(|(a, b)| a.car == b.car)
    );
    let design_a = app.state().pinned.clone().unwrap();
    assert_eq!(
        same,
        &run_b.rescored(&mut reward_studio::reward::RewardEngine::new(design_a))
    );
    // Own trajectories: A's own run is the run A's design gave before the change.
    harness.get_by_label("Own trajectories").click();
    settle(&mut harness);
    assert_eq!(harness.state().comparison_episode().unwrap(), &run_a);
}

#[test]
fn the_editor_starts_from_the_track_in_use_and_the_copy_is_driven() {
    let mut harness = harness(State::default());
    harness.get_by_label("Draw track").click();
    settle(&mut harness);
    harness.get_by_label("Start from re:Invent 2018").click();
    settle(&mut harness);
    let app = harness.state();
    let points = app.state().drawn.controls.len();
    assert!(points >= 10, "{points} control points");
    assert_eq!(app.track().id, "re:Invent 2018 copy (drawn)");
    let official = reward_studio::track::catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap();
    let ratio = app.track().track.length_m() / official.length_m();
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
    assert_eq!(
        app.episode().status,
        reward_studio::sim::Status::LapComplete
    );
    // While the drawing is the track in use, the button is not offered (it would copy itself).
    assert!(harness.query_by_label_contains("Start from").is_none());
    harness.get_by_label("Undo drawing").click();
    settle(&mut harness);
    assert!(harness.state().state().drawn.controls.is_empty());
}

#[test]
fn the_editor_shows_the_drawings_racing_line_and_follows_a_drag_debounced() {
    use reward_studio::app::Command;
    let mut harness = harness(State::default());
    // The track view's line first (re:Invent 2018's, then the last one computed).
    harness.get_by_label("Show racing line").click();
    settle(&mut harness);
    assert!(harness.query_by_label_contains("Racing line: ").is_some());
    harness.get_by_label("Draw track").click();
    settle(&mut harness);
    // An empty drawing is no track: no line is reported for it (the track view's is not).
    assert!(harness.query_by_label_contains("Racing line: ").is_none());
    harness.get_by_label("Start from re:Invent 2018").click();
    settle(&mut harness);
    // Shown at once: the line of the drawing, with its lap in the side panel.
    assert!(harness.state().state().view.show_racing_line);
    assert!(harness.state().racing_line_is_current());
    settle(&mut harness);
    assert!(harness.query_by_label_contains("Racing line: ").is_some());
    // A drag: each step changes the drawing. (How far the line lags a drag is
    // `editor_line_wait_secs`'s, tested by hand there: a debug build's frames are slower
    // than the refresh time, so here every frame of a drag is due.)
    let nudge = |h: &mut Harness<'static, RewardStudioApp>, dx: f64| {
        let mut drawn = h.state().state().drawn.clone();
        drawn.controls[0].x_m += dx;
        h.state_mut().apply(Command::SetDrawn {
            drawn: Box::new(drawn),
            gesture: true,
        });
        h.step();
    };
    nudge(&mut harness, 0.02);
    nudge(&mut harness, 0.02);
    // Still for longer than the settle time: the next frame computes it.
    std::thread::sleep(std::time::Duration::from_secs_f64(
        reward_studio::app::EDITOR_LINE_SETTLE_SECS + 0.05,
    ));
    harness.step();
    assert!(harness.state().racing_line_is_current());
    // Off: nothing is computed for the editor.
    harness.get_by_label("Show racing line").click();
    settle(&mut harness);
    nudge(&mut harness, 0.02);
    std::thread::sleep(std::time::Duration::from_secs_f64(
        reward_studio::app::EDITOR_LINE_SETTLE_SECS + 0.05,
    ));
    harness.step();
    assert!(!harness.state().racing_line_is_current());
}

#[test]
fn a_saved_drawing_comparison_and_editor_come_back_and_a_bad_saved_a_is_dropped() {
    let mut harness = harness(State::default());
    harness.get_by_label("Draw track").click();
    settle(&mut harness);
    harness.get_by_label("Start from re:Invent 2018").click();
    settle(&mut harness);
    harness
        .state_mut()
        .apply(reward_studio::app::Command::Pin(true));
    // A blank name: the track is shown under its file's stem, after a reload too.
    let mut unnamed = harness.state().state().drawn.clone();
    unnamed.name = " ".to_owned();
    harness
        .state_mut()
        .apply(reward_studio::app::Command::SetDrawn {
            drawn: Box::new(unnamed),
            gesture: false,
        });
    settle(&mut harness);
    // What eframe saves, loaded into a new app.
    let saved = serde_json::to_string(harness.state().state()).unwrap();
    let state: State = serde_json::from_str(&saved).unwrap();
    assert_eq!(&state, harness.state().state());
    let reloaded = self::harness(state);
    let app = reloaded.state();
    assert!(app.state().editing);
    assert_eq!(app.track().id, "Unnamed track (drawn)");
    assert_eq!(app.track().name, "Unnamed track (drawn)");
    assert_eq!(harness.state().track().name, "Unnamed track (drawn)");
    assert_eq!(app.track().track, harness.state().track().track);
    assert_eq!(
        app.comparison_episode(),
        harness.state().comparison_episode()
    );
    // A saved A that no longer validates is unpinned instead of scoring with it.
    let mut state: State = serde_json::from_str(&saved).unwrap();
    state.pinned.as_mut().unwrap().velocity.alpha = -5.0;
    let reloaded = self::harness(state);
    assert!(reloaded.state().state().pinned.is_none());
    assert!(reloaded.state().comparison_episode().is_none());
}

/// eframe's storage in memory: what the browser's local storage holds for the app.
struct MemoryStorage(std::collections::BTreeMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

/// `tests/data/saved-state-0.1.0.ron` is what the app of 0.1.0 saved (its storage key
/// and RON, made by driving that app with commands): a drawn pentagon in use, reversed, design
/// A pinned and B with k = 0.08/°, the greedy driver, the export open. A later app restores it.
#[test]
fn a_state_saved_by_the_0_1_0_app_loads() {
    let saved = include_str!("../data/saved-state-0.1.0.ron");
    let storage = MemoryStorage([("reward-studio-state".to_owned(), saved.to_owned())].into());
    let app = RewardStudioApp::from_storage(Some(&storage));
    assert!(app.message().is_none(), "{:?}", app.message());
    let state = app.state();
    assert_eq!(state.drawn.name, "Pentagon");
    // 0.1.0's user_track (its JSON and its drawing) is now the drawn track source.
    assert_eq!(state.track.drawn().map(|d| &d.name[..]), Some("Pentagon"));
    assert_eq!(state.design_origin.preset(), Some("paper"));
    assert_eq!(app.track().name, "Pentagon");
    assert_eq!(app.track().id, "Pentagon (drawn)");
    assert!(state.reverse);
    assert_eq!(state.design.name, "Heavier steering");
    assert_eq!(state.design.steering.k_per_deg, 0.08);
    assert_eq!(
        state.pinned.as_ref().map(|a| a.steering.k_per_deg),
        Some(0.01)
    );
    assert_eq!(state.driver.kind, reward_studio::app::DriverKind::Greedy);
    assert_eq!(state.driver.lookahead_m, 0.7);
    assert!(state.show_export && state.trail_by_difference);
    assert!(app.comparison_episode().is_some());
    assert!(app.episode().steps.len() > 10);
    // And what it saves again loads to the same state.
    let mut again = MemoryStorage(Default::default());
    let mut app = app;
    eframe::App::save(&mut app, &mut again);
    // Saved as JSON now (the page carries no RON writer for the state).
    let text = &again.0["reward-studio-state"];
    assert!(
        text.starts_with("{\"save_format\":3,\"track\":"),
        "{}",
        &text[..text.len().min(80)]
    );
    let reloaded = RewardStudioApp::from_storage(Some(&again));
    assert_eq!(reloaded.state(), app.state());
}

/// The 0.1.0 RON save and states of today written as RON (what apps before 0.4.0
/// saved) read through `ron_to_json` and serde_json as RON's own deserialiser reads them.
#[test]
fn ron_saves_read_through_json_as_ron_reads_them() {
    use reward_studio::reward::PythonSource;
    use reward_studio::util::ron_to_json::ron_to_json;
    let through_json = |ron_text: &str| -> State {
        let json = ron_to_json(ron_text).unwrap_or_else(|e| panic!("{e}"));
        serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}: {json}"))
    };
    let saved = include_str!("../data/saved-state-0.1.0.ron");
    let by_ron: State = ron::from_str(saved).unwrap();
    assert_eq!(through_json(saved), by_ron);
    // Today's fields, each track source, Python files, a discrete action space, odd strings.
    let mut state = by_ron;
    state.python = Some(PythonSource::new(
        "reward_function.py",
        "def reward_function(params):\n    \"\"\"±θ\\t\"\"\"\n    return 1e-3\n",
    ));
    state.use_python = true;
    state.pinned_python = Some(PythonSource::new("a.py", "x = '\u{1F600}'"));
    state.action_space =
        reward_studio::deepracer::action_space::ActionSpace::discrete_grid(30.0, 5, 3.0, 2);
    state.view.zoom = 0.1 + 0.2;
    state.editor_frame_m = [-1e-300, f64::MIN_POSITIVE, 1.7976931348623157e308, -0.0];
    let drawn = state.track.clone();
    for track in [
        TrackSource::builtin("2022_april_open_cw"),
        TrackSource::File {
            name: "my \"oval\".json".to_owned(),
            json: r#"{"centre": [[0.0, 1.5]]}"#.to_owned(),
        },
        drawn,
    ] {
        state.track = track;
        let ron_text = ron::to_string(&state).unwrap();
        assert_eq!(ron::from_str::<State>(&ron_text).unwrap(), state);
        assert_eq!(through_json(&ron_text), state, "{ron_text}");
    }
}

/// An app started from `saved`, which does not restore: it says so in an error containing
/// `says`, and starts from the defaults.
fn restore_fails(saved: &str, says: &str) -> (RewardStudioApp, MemoryStorage) {
    let storage = MemoryStorage([("reward-studio-state".to_owned(), saved.to_owned())].into());
    let app = RewardStudioApp::from_storage(Some(&storage));
    let message = app.message().expect("a message");
    assert!(
        message.is_error && message.text.contains(says),
        "{message:?}"
    );
    assert_eq!(app.state(), &State::default());
    (app, storage)
}

/// A save of a later format than this version writes is not read as if it were today's: its
/// fields may mean something else. It is kept aside as an unreadable save is.
#[test]
fn a_save_from_a_newer_version_is_kept_aside_and_not_read() {
    let saved = r#"{"save_format": 4, "track": {"kind": "builtin", "stem": "2022_april_open_cw"}}"#;
    let (mut app, mut storage) = restore_fails(
        saved,
        "saved by a newer Reward Studio (save format 4; this version reads up to 3)",
    );
    eframe::App::save(&mut app, &mut storage);
    assert_eq!(storage.0["reward-studio-state-unreadable"], saved);
    // A save without the field (format 2, Reward Studio 0.4) reads, and is written as format 3.
    let old = r#"{"track": {"kind": "builtin", "stem": "2022_april_open_cw"}}"#;
    let storage = MemoryStorage([("reward-studio-state".to_owned(), old.to_owned())].into());
    let app = RewardStudioApp::from_storage(Some(&storage));
    assert!(app.message().is_none(), "{:?}", app.message());
    assert_eq!(app.state().save_format, 3);
    assert_eq!(
        app.state().track,
        TrackSource::builtin("2022_april_open_cw")
    );
}

#[test]
fn a_saved_session_that_does_not_read_says_so_and_starts_fresh() {
    // An old RON save and a JSON one, each with a number where the track's stem goes.
    for saved in [
        "(track: Builtin(stem: 7))",
        r#"{"track": {"Builtin": {"stem": 7}}}"#,
    ] {
        let (mut app, mut storage) = restore_fails(saved, "Could not restore the saved session (");
        let message = app.message().expect("a message").clone();
        // It can be downloaded from the message, and the next save keeps it aside before it
        // saves the fresh state.
        assert_eq!(
            message.download,
            Some((
                "reward-studio-unreadable-save.json".to_owned(),
                saved.to_owned()
            ))
        );
        eframe::App::save(&mut app, &mut storage);
        assert_eq!(storage.0["reward-studio-state-unreadable"], saved);
        assert!(storage.0["reward-studio-state"].starts_with("{\"save_format\":3,\"track\":"));
        // A second save leaves the kept copy alone.
        storage.0.insert(
            "reward-studio-state-unreadable".to_owned(),
            "kept".to_owned(),
        );
        eframe::App::save(&mut app, &mut storage);
        assert_eq!(storage.0["reward-studio-state-unreadable"], "kept");
    }
}

#[test]
fn a_dropped_reward_function_py_pays_the_live_episode_and_its_failure_shows_with_the_line() {
    use reward_studio::app::Command;
    use reward_studio::sim::Status;
    let mut harness = harness(State::default());
    let code = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/rewards/drfc-default.py"
    ))
    .unwrap();
    harness.state_mut().apply(Command::LoadFile {
        file: "drfc-default.py".to_owned(),
        bytes: code.clone().into_bytes(),
    });
    settle(&mut harness);
    let app = harness.state();
    assert!(app.state().use_python);
    let episode = app.episode();
    assert_eq!(episode.status, Status::LapComplete);
    // DRfC's default pays 1, 0.5, 0.1 or 0.001 by the distance from the centre line, times
    // 0.8 when |steering| > 15°: computed here from each step's params.
    let mut paid = 0;
    for step in &episode.steps[1..] {
        let p = &step.params;
        let mut expected = if p.distance_from_center <= 0.1 * p.track_width {
            1.0
        } else if p.distance_from_center <= 0.25 * p.track_width {
            0.5
        } else if p.distance_from_center <= 0.5 * p.track_width {
            0.1
        } else {
            1e-3
        };
        if p.steering_angle.abs() > 15.0 {
            expected *= 0.8;
        }
        assert_eq!(
            step.reward.as_ref().unwrap().total,
            expected,
            "steps {}",
            p.steps
        );
        paid += 1;
    }
    assert!(paid > 200);
    harness.get_by_label("Python reward");
    harness.get_by_label("Paid by:");

    // An edit that raises at step 30: the run stops there, and the panel says where.
    let raising = code.replace(
        "    # Read input parameters",
        "    if params['steps'] >= 30:\n        raise ValueError('boom')\n    # Read input parameters",
    );
    harness.state_mut().apply(Command::SetPython(
        reward_studio::reward::PythonSource::new("drfc-default.py", raising),
    ));
    settle(&mut harness);
    let episode = harness.state().episode();
    assert_eq!(episode.status, Status::RewardError);
    let failure = episode.failure.as_ref().unwrap();
    assert_eq!(failure.line, Some(7));
    assert_eq!(failure.steps(), Some(30.0));
    harness.get_by_label(
        "the reward function raised an exception at line 7 on the call with steps = 30: ValueError: boom",
    );
    harness.get_by_label("params of the call (steps = 30)");

    // Back to the design: the sliders pay again, and the file is kept.
    harness.state_mut().apply(Command::UsePython(false));
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.episode().status, Status::LapComplete);
    assert!(app.state().python.is_some());
    assert!(
        app.episode().steps[1]
            .reward
            .as_ref()
            .unwrap()
            .terms
            .iter()
            .any(|t| t.enabled)
    );
}

#[test]
fn a_python_a_compares_with_a_python_b_on_the_same_trajectory_and_on_its_own() {
    use reward_studio::app::{Command, CompareMode};
    let shared = |name: &str| {
        std::fs::read_to_string(format!(
            "{}/../shared/rewards/{name}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    };
    let mut harness = harness(State::default());
    let app = harness.state_mut();
    app.apply(Command::SetPython(
        reward_studio::reward::PythonSource::new("drfc-default.py", shared("drfc-default.py")),
    ));
    app.apply(Command::Pin(true));
    app.apply(Command::SetPython(
        reward_studio::reward::PythonSource::new(
            "akielbowicz-RatesModel-L1.py",
            shared("akielbowicz-RatesModel-L1.py"),
        ),
    ));
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(
        app.state().pinned_python.as_ref().unwrap().file_name,
        "drfc-default.py"
    );
    let b = app.episode().clone();
    let a = app.comparison_episode().unwrap().clone();
    // The same trajectory, scored by each file: A pays what drfc-default pays (B's params).
    assert_eq!(a.steps.len(), b.steps.len());
    assert!(a.steps.iter().zip(&b.steps).all(|(x, y)| x.car == y.car));
    let pays = |e: &reward_studio::sim::Episode| -> Vec<f64> {
        e.steps
            .iter()
            .filter_map(|s| s.reward.as_ref().map(|r| r.total))
            .collect()
    };
    assert_ne!(pays(&a), pays(&b));
    assert!(
        pays(&a)
            .iter()
            .all(|r| [1.0, 0.8, 0.5, 0.4, 0.1, 0.08, 1e-3, 8e-4].contains(r))
    );
    harness.get_by_label("A: drfc-default.py, B: akielbowicz-RatesModel-L1.py");
    // Own trajectories: pure pursuit drives the same for both, A still paid by its file.
    harness
        .state_mut()
        .apply(Command::SetCompareMode(CompareMode::OwnTrajectories));
    settle(&mut harness);
    let own = harness.state().comparison_episode().unwrap().clone();
    assert_eq!(pays(&own), pays(&a));
}

/// The rewards the live episode was paid.
fn paid(app: &RewardStudioApp) -> Vec<f64> {
    app.episode()
        .steps
        .iter()
        .filter_map(|s| s.reward.as_ref().map(|r| r.total))
        .collect()
}

/// A link's Python waits behind a prompt that shows it; nothing of it runs (its import would
/// write a file) until the user says yes; no keeps the user's file; yes runs it, and Undo
/// brings the user's file back.
#[test]
fn a_links_python_runs_only_after_yes_and_undo_brings_back_the_users_file() {
    use reward_studio::app::Command;
    use reward_studio::reward::{CodeOrigin, PythonSource};
    let marker = std::env::temp_dir().join(format!("reward-studio-ran-{}", std::process::id()));
    let _ = std::fs::remove_file(&marker);
    let code = format!(
        "open({:?}, 'w').close()\n\n\ndef reward_function(params):\n    return 0.25\n",
        marker.to_str().unwrap()
    );
    let mut sender = harness(State::default());
    sender
        .state_mut()
        .apply(Command::SetPython(PythonSource::new(
            "quarter.py",
            code.clone(),
        )));
    // The sender's own run of it (in its thread) writes the marker: gone before the link.
    settle(&mut sender);
    assert!(marker.exists());
    let _ = std::fs::remove_file(&marker);
    let fragment = reward_studio::export::share::encode(&sender.state().shared_state());
    let mine = PythonSource::new("mine.py", "def reward_function(params):\n    return 0.5\n");
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::SetPython(mine.clone()));
    settle(&mut harness);
    let open = |harness: &mut Harness<'static, RewardStudioApp>| {
        harness
            .state_mut()
            .apply(Command::OpenLink(format!("#{fragment}")));
        settle(harness);
    };
    open(&mut harness);
    // The prompt: where the code runs, the code itself, and the two answers.
    harness.get_by_label("Run Python code from elsewhere?");
    let app = harness.state();
    assert_eq!(app.code_offer().unwrap().source.code, code);
    assert!(
        harness
            .query_by_label_contains("on this computer, as you, with your files")
            .is_some()
    );
    assert!(harness.query_by_label_contains("return 0.25").is_some());
    assert_eq!(app.state().python.as_ref(), Some(&mine));
    assert!(paid(app).iter().all(|r| *r == 0.5), "{:?}", paid(app));
    assert!(!marker.exists(), "the link's code ran before the answer");
    harness.get_by_label("Don't run it (keep mine.py)").click();
    settle(&mut harness);
    let app = harness.state();
    assert!(app.code_offer().is_none() && !marker.exists());
    assert_eq!(app.state().python.as_ref(), Some(&mine));
    assert!(app.state().use_python && paid(app).iter().all(|r| *r == 0.5));
    // Yes, this time: it runs, from a link.
    open(&mut harness);
    harness.get_by_label("Run quarter.py").click();
    settle(&mut harness);
    let app = harness.state();
    assert!(marker.exists(), "the accepted code did not run");
    let python = app.state().python.clone().unwrap();
    assert_eq!(python.code, code);
    assert_eq!(
        python.origin,
        CodeOrigin::Foreign {
            from: "a link".to_owned()
        }
    );
    let rewards = paid(app);
    assert!(rewards.len() > 200 && rewards.iter().all(|r| *r == 0.25));
    // The same link again (a reload with the link in the address bar): no second question.
    open(&mut harness);
    assert!(harness.state().code_offer().is_none());
    // The undo survives a reload.
    let mut storage = MemoryStorage(Default::default());
    eframe::App::save(harness.state_mut(), &mut storage);
    let saved: State = serde_json::from_str(&storage.0["reward-studio-state"]).unwrap();
    let mut reloaded = self::harness(saved);
    reloaded.get_by_label("Undo: back to mine.py").click();
    settle(&mut reloaded);
    assert_eq!(reloaded.state().state().python.as_ref(), Some(&mine));
    harness.get_by_label("Undo: back to mine.py").click();
    settle(&mut harness);
    let app = harness.state();
    assert_eq!(app.state().python.as_ref(), Some(&mine));
    assert!(app.state().use_python && paid(app).iter().all(|r| *r == 0.5));
    assert!(app.replaced_python().is_none());
    let _ = std::fs::remove_file(&marker);
}

/// A link's Python on a fresh start: the link's design pays until the answer, and no runs it
/// not at all (no Python file is set).
#[test]
fn declining_a_links_python_on_a_fresh_start_leaves_the_design_paying() {
    use reward_studio::app::Command;
    use reward_studio::reward::PythonSource;
    let mut sender = harness(State::default());
    sender
        .state_mut()
        .apply(Command::SetPython(PythonSource::new(
            "quarter.py",
            "def reward_function(params):\n    return 0.25\n",
        )));
    let fragment = reward_studio::export::share::encode(&sender.state().shared_state());
    let mut harness = harness(State::default());
    let design_paid = paid(harness.state());
    harness
        .state_mut()
        .apply(Command::OpenLink(format!("#{fragment}")));
    settle(&mut harness);
    let status: serde_json::Value = serde_json::from_str(&harness.state().status_json()).unwrap();
    assert_eq!(status["code_offer"]["file"], "quarter.py");
    assert_eq!(status["code_offer"]["from"], "a link");
    assert_eq!(status["python"], serde_json::Value::Null);
    assert_eq!(paid(harness.state()), design_paid);
    harness.get_by_label("Don't run it").click();
    settle(&mut harness);
    let app = harness.state();
    assert!(app.code_offer().is_none() && app.state().python.is_none());
    assert!(!app.state().use_python);
    let message = app.message().unwrap();
    assert!(
        message
            .text
            .contains("Did not run quarter.py from a link: the design pays the car"),
        "{}",
        message.text
    );
}

#[test]
fn the_fixer_rewrites_a_refused_file_after_showing_its_diff_and_the_check_names_what_is_left() {
    use reward_studio::app::Command;
    let code = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/rewards/drfc-debug.py"
    ))
    .unwrap();
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFile {
        file: "drfc-debug.py".to_owned(),
        bytes: code.clone().into_bytes(),
    });
    settle(&mut harness);
    harness.state_mut().apply(Command::CheckPython);
    settle(&mut harness);
    settle(&mut harness);
    let status: serde_json::Value = serde_json::from_str(&harness.state().status_json()).unwrap();
    let flake8 = status["verdict"]["flake8"]["Ok"]
        .as_array()
        .unwrap()
        .clone();
    assert!(flake8.iter().any(|p| {
        p.as_str()
            .unwrap()
            .contains("F401 'math' imported but unused")
    }));
    harness.get_by_label("flake8: line 1:1: F401 'math' imported but unused");
    harness.state_mut().apply(Command::FixPython);
    settle(&mut harness);
    settle(&mut harness);
    // The diff is shown; nothing changed yet.
    harness.get_by_label("Apply the fix");
    harness.get_by_label("-import math");
    assert_eq!(harness.state().state().python.as_ref().unwrap().code, code);
    harness.state_mut().apply(Command::AcceptFix(true));
    settle(&mut harness);
    settle(&mut harness);
    let status: serde_json::Value = serde_json::from_str(&harness.state().status_json()).unwrap();
    // flake8 passes the fixed file; the import of time is used, so it is named, not removed.
    assert_eq!(
        status["verdict"]["flake8"]["Ok"],
        serde_json::json!([]),
        "{status}"
    );
    let rules = status["verdict"]["rules"].as_array().unwrap();
    assert_eq!(rules.len(), 1, "{rules:?}");
    assert!(rules[0].as_str().unwrap().contains("imports \"time\""));
    // The validator's runtime tests: one parameter, no import at call time, five inputs.
    let runtime = status["verdict"]["runtime"]["Ok"].as_array().unwrap();
    let passed = runtime
        .iter()
        .filter(|l| l.as_str().unwrap().starts_with("pass:"))
        .count();
    assert_eq!(passed, 6, "{runtime:?}");
    let applied = &harness.state().state().python.as_ref().unwrap().code;
    assert!(!applied.contains("import math") && applied.contains("import time"));
}

#[test]
fn the_check_shows_the_object_key_findings_of_the_aws_object_avoidance_sample() {
    use reward_studio::app::Command;
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFile {
        file: "reward_function.py".to_owned(),
        bytes: reward_studio::reward::samples::AWS_OBJECT_AVOIDANCE_PY
            .as_bytes()
            .to_vec(),
    });
    settle(&mut harness);
    harness.state_mut().apply(Command::CheckPython);
    settle(&mut harness);
    settle(&mut harness);
    let status: serde_json::Value = serde_json::from_str(&harness.state().status_json()).unwrap();
    let rules: Vec<&str> = status["verdict"]["object_keys"]
        .as_array()
        .unwrap_or_else(|| panic!("{status}"))
        .iter()
        .map(|f| f["rule"].as_str().unwrap())
        .collect();
    assert_eq!(
        rules,
        [
            "unguarded object index",
            "objects_distance is not a distance",
            "term never fires"
        ]
    );
    // The validator accepts the file: the findings are warnings beside its pass.
    assert_eq!(status["verdict"]["passes"], true);
    harness.get_by_label_contains("object keys: line 35: The term reward_avoid never fires");
}

#[test]
fn the_racing_line_overlay_shows_its_lap_beside_the_centre_lines() {
    let mut harness = harness(State::default());
    // A label's text is its AccessKit value.
    let summary = |h: &Harness<'static, RewardStudioApp>| {
        h.query_by_label_contains("Racing line: ")
            .and_then(|node| node.value())
    };
    assert_eq!(summary(&harness), None, "off by default");
    harness.get_by_label("Show racing line").click();
    settle(&mut harness);
    assert!(harness.state().state().view.show_racing_line);
    let text = summary(&harness).expect("the summary is shown");
    // With the default action space (0.5–1 m/s) the car holds its top speed everywhere, so the
    // line is the shorter way round: "Racing line: 15.82 s estimated from rest at 1.02 m/s
    // throughout; centre line 17.71 s".
    let numbers: Vec<f64> = text
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    assert_eq!(numbers.len(), 3, "{text}");
    assert!(numbers[0] < numbers[2], "the line is faster: {text}");
    assert_eq!(
        numbers[1], 1.02,
        "the action space's top speed, held: {text}"
    );
    assert!(text.contains("throughout"), "{text}");
    // A faster action space changes the line (the cache follows it).
    harness
        .state_mut()
        .apply(reward_studio::app::Command::SetActionSpace(
            reward_studio::deepracer::action_space::ActionSpace::continuous(0.5, 4.0, 30.0),
        ));
    settle(&mut harness);
    let fast = summary(&harness).unwrap();
    assert!(fast.contains("–") && !fast.contains("throughout"), "{fast}");
    // The racing-line driver laps faster than pure pursuit on the centre line.
    let lap = |h: &Harness<'static, RewardStudioApp>| {
        let app = h.state();
        let metrics = app.episode().metrics();
        assert_eq!(metrics.status, reward_studio::sim::Status::LapComplete);
        metrics.lap_time_secs.unwrap()
    };
    let centre = lap(&harness);
    harness.get_by_label("Racing line").click_accesskit();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().driver.kind,
        reward_studio::app::DriverKind::RacingLine
    );
    let racing = lap(&harness);
    assert!(racing < centre - 0.5, "{racing} vs {centre}");
}

#[test]
fn a_racing_line_design_pays_against_the_tracks_line_and_exports_it() {
    use reward_studio::app::Command;
    use reward_studio::reward::Term;
    let mut harness = harness(State::default());
    let design = reward_studio::reward::presets::preset("raceline").unwrap();
    harness.state_mut().apply(Command::SetDesign {
        design: Box::new(design.clone()),
        gesture: false,
    });
    settle(&mut harness);
    // The export embeds the line of the track in use.
    let text = harness
        .state()
        .export_text()
        .expect("a line design exports")
        .to_owned();
    assert!(
        text.contains("# Racing line of reinvent_base: "),
        "{}",
        &text[..400]
    );
    assert!(text.contains("\nRACING_LINE = (\n    ("));
    assert!(reward_studio::export::rules::check(&text).is_empty());
    // The live episode is paid by the line terms: on the line the distance term is near 1.
    let paid = |h: &Harness<'static, RewardStudioApp>, term: Term| -> f64 {
        h.state()
            .episode()
            .steps
            .iter()
            .filter_map(|s| s.reward.as_ref())
            .map(|b| b.term(term).contribution)
            .sum()
    };
    let steps = harness.state().episode().steps.len() as f64;
    let on_centre = paid(&harness, Term::LineDistance);
    assert!(on_centre > 0.0 && on_centre < steps, "{on_centre}");
    assert!(paid(&harness, Term::LineSpeed) > 0.0);
    // The racing-line driver holds the line: its distance term pays more a step.
    harness.get_by_label("Racing line").click_accesskit();
    settle(&mut harness);
    let racing_steps = harness.state().episode().steps.len() as f64;
    let on_line = paid(&harness, Term::LineDistance);
    assert!(
        on_line / racing_steps > on_centre / steps,
        "{on_line}/{racing_steps} vs {on_centre}/{steps}"
    );
    // A margin no line fits on this track: the export says why, and the app keeps running.
    let mut tight = design;
    tight.line.margin_m = 0.5;
    harness.state_mut().apply(Command::SetDesign {
        design: Box::new(tight),
        gesture: false,
    });
    settle(&mut harness);
    assert!(harness.state().export_text().is_none());
    assert_eq!(paid(&harness, Term::LineDistance), 0.0);
}

fn shared_run(file: &str) -> Vec<u8> {
    shared(&format!("runs/{file}"))
}

/// Frames until the run is read and analysed (a slow machine takes more of them).
fn settle_run(harness: &mut Harness<'static, RewardStudioApp>) {
    for _ in 0..500 {
        let app = harness.state();
        if app.loading_progress().is_none() && app.run_analysis_progress().is_none() {
            break;
        }
        harness.step();
    }
    // And one more: a window shows in the frame after the one that sized it.
    settle(harness);
}

/// The members of a shared run's archive: (path, bytes).
fn shared_run_files(file: &str) -> Vec<(String, Vec<u8>)> {
    let mut unpacker =
        reward_studio::deepracer::archive::Unpacker::open(file, shared_run(file)).unwrap();
    let mut files = Vec::new();
    while let Some(member) = unpacker.next_member() {
        let member = member.unwrap();
        files.push((member.path, member.bytes));
    }
    files
}

#[test]
fn a_dropped_run_archive_opens_the_run_window_with_its_curves_evaluation_and_episodes() {
    use reward_studio::analysis::run::HeatLayer;
    use reward_studio::app::Command;
    use reward_studio::deepracer::action_space::ActionSpace;
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFile {
        file: "droa.tar.gz".to_owned(),
        bytes: shared_run("droa-2026-03-Spain_track.tar.gz"),
    });
    settle_run(&mut harness);
    let app = harness.state();
    assert!(app.loading_progress().is_none());
    assert_eq!(app.track().id, "Spain_track");
    let ActionSpace::Discrete { actions } = &app.state().action_space else {
        panic!("{:?}", app.state().action_space)
    };
    assert_eq!(actions.len(), 11, "the run's action space is in use");
    let message = app.message().unwrap().text.clone();
    assert!(
        message.contains("43 episodes") && message.contains("2 iterations"),
        "{message}"
    );
    let analysis = app.run_analysis().expect("analysed");
    assert_eq!(analysis.iterations.len(), 2);
    let rescored = analysis.iterations[0].mean_reward_rescored.unwrap();
    // The window: the facts, and the tabs.
    harness.get_by_label_contains("(by its track_len)");
    harness.get_by_label("Learning curves");
    harness.get_by_label("Evaluation").click();
    settle(&mut harness);
    harness.get_by_label("30.825");
    harness.get_by_label("30.884");
    // An episode clicked is replayed.
    harness.get_by_label("Episodes").click();
    settle(&mut harness);
    harness
        .get_by_label_contains("    3      it   0 ep     3")
        .click_accesskit();
    settle(&mut harness);
    assert_eq!(harness.state().state().driver.replay_episode, 3);
    let rows = harness.state().loaded_run().unwrap().episodes[3].rows.len();
    assert_eq!(harness.state().episode().steps.len(), rows);
    // A heatmap on the track.
    harness.get_by_label("Heatmap on the track").click();
    settle(&mut harness);
    harness.get_by_label("Where the car went").click();
    settle(&mut harness);
    assert_eq!(
        harness.state().state().view.heatmap,
        Some(HeatLayer::Density)
    );
    // Another design re-scores the run; the logged curve stays.
    harness.get_by_label("Preset").click();
    settle(&mut harness);
    harness.get_by_label("centerline").click();
    settle_run(&mut harness);
    let after = harness.state().run_analysis().unwrap();
    assert_ne!(after.iterations[0].mean_reward_rescored, Some(rescored));
    assert_eq!(
        after.iterations[0].mean_reward_logged,
        analysis_logged(&harness)
    );
    // The AWS centre-line sample as a Python file pays what the centerline preset pays: the
    // run re-scored by CPython (a python3 worker here, Pyodide in the browser) equals it.
    let by_preset = after.iterations[0].mean_reward_rescored.unwrap();
    let code = String::from_utf8(shared("drfc-reward_function.py")).unwrap();
    harness.state_mut().apply(Command::SetPython(
        reward_studio::reward::PythonSource::new("reward_function.py".to_owned(), code),
    ));
    settle_run(&mut harness);
    let by_python = harness.state().run_analysis().unwrap().iterations[0]
        .mean_reward_rescored
        .unwrap();
    assert!(
        (by_python - by_preset).abs() < 1e-9 * by_preset.abs().max(1.0),
        "{by_python} against {by_preset}"
    );
    harness.get_by_label("Learning curves").click();
    settle(&mut harness);
    harness.get_by_label_contains("Re-scored by reward_function.py");
    // Closed, it stays closed until the next run.
    harness.state_mut().apply(Command::SetShowRun(false));
    settle(&mut harness);
    assert!(harness.query_by_label("Learning curves").is_none());
}

fn analysis_logged(harness: &Harness<'static, RewardStudioApp>) -> f64 {
    harness.state().run_analysis().unwrap().iterations[0].mean_reward_logged
}

/// The console run's three simtrace CSVs dropped together are one run of three iterations,
/// on the older version of its track, which the window notes.
#[test]
fn files_dropped_together_are_one_run() {
    use reward_studio::app::Command;
    // By their names alone, as a user drops them from a file manager.
    let files: Vec<(String, Vec<u8>)> =
        shared_run_files("console-training-2022_august_open.tar.gz")
            .into_iter()
            .filter(|(path, _)| path.ends_with("-iteration.csv"))
            .map(|(path, bytes)| (path.rsplit('/').next().unwrap().to_owned(), bytes))
            .collect();
    assert_eq!(files.len(), 3);
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFiles(files));
    settle_run(&mut harness);
    let app = harness.state();
    assert_eq!(app.track().id, "2022_august_open_ccw");
    assert_eq!(app.run_analysis().unwrap().iterations.len(), 3);
    // In the message and in the window's note.
    harness.get_by_label("Note");
    assert_eq!(
        harness
            .query_all_by_label_contains("recorded on another version of this track")
            .count(),
        2
    );
    // Another track picked: the run is replayed there, and the window says so.
    assert!(harness.query_by_label_contains("(your pick)").is_none());
    harness
        .state_mut()
        .apply(Command::SelectTrack("Monaco".to_owned()));
    settle_run(&mut harness);
    harness.get_by_label_contains("(your pick)");
}

/// A folder picked (or its files dropped together) is one run with every file in it: the
/// DeepRacer-on-AWS metrics JSON, which carries a "version" like a design, joins the run.
#[test]
fn a_runs_files_picked_together_are_read_whole() {
    use reward_studio::app::Command;
    let files = shared_run_files("droa-2026-03-Spain_track.tar.gz");
    assert_eq!(files.len(), 7);
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFiles(files));
    settle_run(&mut harness);
    let run = harness.state().loaded_run().expect("a run");
    assert_eq!(run.files.len(), 7);
    // Named by the folder they share.
    assert_eq!(
        harness.state().loaded_log().map(|(name, _)| name),
        Some("sample-droa-solution-logs (7 files)")
    );
    assert!(!run.training_metrics.is_empty() && !run.evaluation_metrics.is_empty());
    assert!(!harness.state().message().unwrap().is_error);
}

/// A run's analysis under way stops on Stop (the button's command); the run stays loaded,
/// and the last finished analysis stays on screen. The analysis is started by a new design
/// and stopped before any frame works on it, so the test does not race the machine.
#[test]
fn an_analysis_under_way_can_be_stopped() {
    use reward_studio::app::Command;
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFile {
        file: "train.csv".to_owned(),
        bytes: shared("console-training-simtrace-2-iteration.csv"),
    });
    settle(&mut harness);
    let finished = harness.state().run_analysis().cloned().expect("analysed");
    harness
        .state_mut()
        .apply(Command::SelectPreset("centerline".to_owned()));
    assert_eq!(harness.state().run_analysis_progress(), Some(0.0));
    harness.state_mut().apply(Command::CancelRunAnalysis);
    let app = harness.state();
    assert!(app.run_analysis_progress().is_none());
    assert_eq!(app.message().unwrap().text, "Stopped analysing the run.");
    assert!(app.loaded_run().is_some());
    assert_eq!(app.run_analysis(), Some(&finished));
    // Nothing to stop: no message.
    harness.state_mut().apply(Command::DismissMessage);
    harness.state_mut().apply(Command::CancelRunAnalysis);
    assert!(harness.state().message().is_none());
}

/// A reward that cancels its alarm and never returns, in the desktop app: it runs on the file's
/// own thread, the parent stops it at its deadline (2 s and the 1 s slack), and meanwhile no
/// frame waits on it.
#[test]
fn no_frame_waits_on_a_reward_that_never_returns() {
    use reward_studio::app::Command;
    use reward_studio::reward::{FailureKind, PythonSource};
    let mut harness = harness(State::default());
    let code = "import signal\n\n\ndef reward_function(params):\n    \
                signal.setitimer(signal.ITIMER_REAL, 0)\n    while True:\n        pass\n";
    let started = std::time::Instant::now();
    harness
        .state_mut()
        .apply(Command::SetPython(PythonSource::new("stubborn.py", code)));
    let mut frames_ms = Vec::new();
    while harness.state().episode().failure.is_none() {
        assert!(started.elapsed().as_secs() < 60, "not stopped within 60 s");
        let frame = std::time::Instant::now();
        harness.step();
        frames_ms.push(frame.elapsed().as_secs_f64() * 1e3);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let stopped_secs = started.elapsed().as_secs_f64();
    let failure = harness.state().episode().failure.clone().unwrap();
    assert_eq!(failure.kind, FailureKind::TimedOut, "{failure}");
    assert!(
        failure.message.contains("did not stop at its alarm"),
        "{failure}"
    );
    // Not before the deadline; after it as soon as the machine lets it (reported).
    assert!(stopped_secs >= 2.9, "stopped after {stopped_secs} s");
    // The first frames lay out the Python panel the file opened (its editor's text): that is
    // egui's work, unoptimised in the tests, and the same for any file.
    let mut frames_ms = frames_ms.split_off(3.min(frames_ms.len()));
    frames_ms.sort_by(f64::total_cmp);
    let slowest = frames_ms.last().copied().unwrap_or_default();
    eprintln!(
        "{} frames while the reward ran ({stopped_secs:.2} s), median {:.1} ms, slowest \
         {slowest:.1} ms",
        frames_ms.len(),
        frames_ms[frames_ms.len() / 2]
    );
    // Frames went on while it ran, and none waited for it: a frame that did would last the
    // reward's whole silence (2.9 s and more). How fast they were is the machine's.
    assert!(
        frames_ms.len() > 10 && slowest < 2900.0,
        "{} frames, the slowest {slowest} ms",
        frames_ms.len()
    );
}

/// A run's own `reward_function.py` is a file from elsewhere: its button shows the prompt, and
/// only a yes makes it the reward that re-scores the run.
#[test]
fn a_runs_reward_function_is_offered_and_rescores_the_run_on_yes() {
    use reward_studio::app::Command;
    use reward_studio::reward::CodeOrigin;
    use std::io::Write as _;
    let code = "def reward_function(params):\n    return 0.125\n";
    let mut tar = tar::Builder::new(Vec::new());
    let mut members = shared_run_files("droa-2026-03-Spain_track.tar.gz");
    members.push((
        "model/reward_function.py".to_owned(),
        code.as_bytes().to_vec(),
    ));
    for (path, bytes) in &members {
        let mut header = tar::Header::new_gnu();
        header.set_size(bytes.len() as u64);
        header.set_mode(0o644);
        header.set_cksum();
        tar.append_data(&mut header, path, &bytes[..]).unwrap();
    }
    let mut gzip = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gzip.write_all(&tar.into_inner().unwrap()).unwrap();
    let mut harness = harness(State::default());
    harness.state_mut().apply(Command::LoadFile {
        file: "their-run.tar.gz".to_owned(),
        bytes: gzip.finish().unwrap(),
    });
    settle_run(&mut harness);
    let by_design = harness.state().run_analysis().unwrap().iterations[0]
        .mean_reward_rescored
        .unwrap();
    harness
        .get_by_label("Re-score with its reward_function.py…")
        .click();
    settle(&mut harness);
    harness.get_by_label("Run Python code from elsewhere?");
    assert!(
        harness
            .query_by_label_contains("their-run.tar.gz carries a Python reward")
            .is_some()
    );
    assert!(harness.state().state().python.is_none());
    harness.get_by_label("Run reward_function.py").click();
    settle_run(&mut harness);
    let app = harness.state();
    let python = app.state().python.as_ref().unwrap();
    assert_eq!(
        python.origin,
        CodeOrigin::Foreign {
            from: "their-run.tar.gz".to_owned()
        }
    );
    assert!(app.state().use_python);
    let rescored = app.run_analysis().unwrap().iterations[0]
        .mean_reward_rescored
        .unwrap();
    assert_ne!(rescored, by_design);
    // The replayed episode is paid by the file: 0.125 a step.
    let rewards = paid(app);
    assert!(
        !rewards.is_empty() && rewards.iter().all(|r| *r == 0.125),
        "{rewards:?}"
    );
}

/// The unpack limit is the user's to set: a file past it is refused with the limit named and
/// where to change it; with a higher limit the same file is read.
#[test]
fn the_unpack_limit_is_a_setting_and_its_error_says_where() {
    use reward_studio::app::Command;
    use std::io::Write as _;
    let mut gzip = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    let line = b"SIM_TRACE_LOG:0,1,2\n";
    for _ in 0..(24 << 20) / line.len() {
        gzip.write_all(line).unwrap();
    }
    let bytes = gzip.finish().unwrap();
    let mut harness = harness(State::default());
    harness.get_by_label("Unpack at most");
    harness.state_mut().apply(Command::SetUnpackLimit(16));
    harness.state_mut().apply(Command::LoadFile {
        file: "big.log.gz".to_owned(),
        bytes: bytes.clone(),
    });
    settle_run(&mut harness);
    let message = harness.state().message().unwrap().text.clone();
    assert!(
        message.contains("would unpack to more than 16 MiB")
            && message.contains("Raise it with \"Unpack at most\""),
        "{message}"
    );
    harness.state_mut().apply(Command::SetUnpackLimit(64));
    assert_eq!(harness.state().state().unpack_limit_mib, 64);
    harness.state_mut().apply(Command::LoadFile {
        file: "big.log.gz".to_owned(),
        bytes,
    });
    settle_run(&mut harness);
    let message = harness.state().message().unwrap().text.clone();
    assert!(!message.contains("would unpack"), "{message}");
    assert!(message.contains("no readable step rows"), "{message}");
}

/// `tests/data/saved-state-87afc73.json` and `links-87afc73.txt` were written by the app at
/// `87afc73` (before the rooms of 0.5.0 moved): Ace Speedway reversed, the paper design with
/// k = 0.08/° and A pinned at 0.01/°, the greedy driver, a 5 × 2 discrete action space, the
/// user's `mine.py` kept beside the design, the export open; then links of the design, of
/// `mine.py` and of a drawn pentagon. This version restores the state and opens each link to
/// the same state.
#[test]
fn a_state_saved_and_links_made_before_the_rooms_moved_open_the_same() {
    use reward_studio::app::{Command, DriverKind};
    use reward_studio::deepracer::action_space::ActionSpace;
    let saved = include_str!("../data/saved-state-87afc73.json");
    let storage = MemoryStorage([("reward-studio-state".to_owned(), saved.to_owned())].into());
    let app = RewardStudioApp::from_storage(Some(&storage));
    assert!(app.message().is_none(), "{:?}", app.message());
    let state = app.state();
    let space = ActionSpace::discrete_grid(30.0, 5, 3.0, 2);
    assert_eq!(state.track, TrackSource::builtin("2022_april_open_cw"));
    assert!(state.reverse && state.show_export && !state.use_python);
    assert_eq!(state.design.steering.k_per_deg, 0.08);
    assert_eq!(
        state.pinned.as_ref().map(|a| a.steering.k_per_deg),
        Some(0.01)
    );
    assert_eq!(state.driver.kind, DriverKind::Greedy);
    assert_eq!(state.driver.lookahead_m, 0.7);
    assert_eq!(state.action_space, space);
    let python = state.python.as_ref().expect("mine.py kept");
    assert_eq!(python.file_name, "mine.py");
    assert_eq!(
        python.code,
        "def reward_function(params):\n    return float(params['speed'])\n"
    );
    assert_eq!(app.track().id, "2022_april_open_cw");
    // Saved again, it reads back to the same state.
    let mut again = MemoryStorage(Default::default());
    let mut app = app;
    eframe::App::save(&mut app, &mut again);
    assert_eq!(
        RewardStudioApp::from_storage(Some(&again)).state(),
        app.state()
    );

    let links: Vec<&str> = include_str!("../data/links-87afc73.txt").lines().collect();
    assert_eq!(links.len(), 3);
    let opened = |link: &str| {
        let mut app = RewardStudioApp::with_state(State::default());
        app.apply(Command::OpenLink(link.to_owned()));
        assert!(
            app.message().is_none_or(|m| !m.is_error),
            "{link}: {:?}",
            app.message()
        );
        app
    };
    let design = opened(links[0]);
    assert_eq!(
        design.state().track,
        TrackSource::builtin("2022_april_open_cw")
    );
    assert_eq!(design.state().design.steering.k_per_deg, 0.08);
    assert_eq!(design.state().action_space, space);
    assert!(!design.state().use_python);
    // The link's Python waits for a yes, then pays the car.
    let mut python = opened(links[1]);
    assert_eq!(
        python.code_offer().map(|offer| &offer.source.code[..]),
        Some("def reward_function(params):\n    return float(params['speed'])\n")
    );
    python.apply(Command::AnswerCodeOffer(true));
    assert!(python.state().use_python);
    assert_eq!(python.state().action_space, space);
    let drawn = opened(links[2]);
    assert_eq!(
        drawn.state().track.drawn().map(|d| d.controls.len()),
        Some(5)
    );
    assert_eq!(drawn.state().design.steering.k_per_deg, 0.08);
}

/// Object avoidance in the app: DeepRacer-on-AWS's three boxes go on the track, pure pursuit
/// passes them, drives into the first with planning off, and clicks place and remove boxes.
#[test]
fn object_avoidance_puts_boxes_on_the_track_and_clicks_place_them() {
    use reward_studio::app::Command;
    use reward_studio::deepracer::objects::{Lane, ObstacleLayout, RaceType};
    use reward_studio::sim::Status;
    let mut harness = harness(State::default());
    let app = harness.state_mut();
    let mut race = app.state().race.clone();
    race.race_type = RaceType::ObjectAvoidance;
    app.apply(Command::SetRace(Box::new(race)));
    settle(&mut harness);
    let episode = harness.state().episode();
    assert_eq!(episode.status, Status::LapComplete);
    assert_eq!(episode.steps[0].scene.as_ref().unwrap().objects().len(), 3);
    // The panel shows the race and its boxes.
    harness.get_by_label("Place boxes by clicking the track");
    // The step's object keys, object_in_camera beside what it was meant to say.
    harness.get_by_label("closest_objects");
    harness.get_by_label("object_in_camera");
    // Planning off: the car runs into the first box.
    let mut driver = harness.state().state().driver.clone();
    driver.plan_round_objects = false;
    harness.state_mut().apply(Command::SetDriver(driver));
    settle(&mut harness);
    let episode = harness.state().episode();
    assert_eq!(episode.status, Status::Crashed);
    assert!(episode.steps.last().unwrap().params.is_crashed);
    // A click on the road at 80 % of the lap places a fourth box there, in track order.
    let track = reward_studio::track::catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap();
    let at = track.centre_line().interpolate(0.8 * track.length_m());
    harness.state_mut().apply(Command::BoxAt {
        point_m: at,
        remove: false,
    });
    settle(&mut harness);
    let positions =
        |h: &Harness<'static, RewardStudioApp>| match &h.state().state().race.obstacles.layout {
            ObstacleLayout::Fixed { positions } => positions.clone(),
            other => panic!("{other:?}"),
        };
    let placed = positions(&harness);
    assert_eq!(placed.len(), 4);
    assert!((placed[3].fraction - 0.8).abs() < 1e-3, "{placed:?}");
    assert_eq!(
        harness.state().episode().steps[0]
            .scene
            .as_ref()
            .unwrap()
            .objects()
            .len(),
        4
    );
    // A right-click on the second box removes it.
    let second = harness.state().episode().steps[0]
        .scene
        .as_ref()
        .unwrap()
        .objects()[1]
        .pose
        .position_m;
    harness.state_mut().apply(Command::BoxAt {
        point_m: second,
        remove: true,
    });
    settle(&mut harness);
    let left = positions(&harness);
    assert_eq!(left.len(), 3);
    assert!((left[1].fraction - 0.45).abs() < 1e-9, "{left:?}");
    // A drag carries the first box (0.15, inside) to the outside lane at 60 %; released off
    // the road, a box stays where it was.
    let first = harness.state().episode().steps[0]
        .scene
        .as_ref()
        .unwrap()
        .objects()[0]
        .pose
        .position_m;
    let lanes = reward_studio::deepracer::objects::Lanes::new(&track);
    let outside = lanes
        .place(&track, 0.6 * track.length_m(), Lane::Outer)
        .position_m;
    harness.state_mut().apply(Command::MoveBox {
        from_m: first + glam::DVec2::new(0.1, 0.0),
        to_m: outside,
    });
    settle(&mut harness);
    let moved = positions(&harness);
    assert_eq!(moved.len(), 3);
    assert!((moved[0].fraction - 0.45).abs() < 1e-9, "{moved:?}");
    assert!((moved[1].fraction - 0.6).abs() < 1e-3, "{moved:?}");
    assert_eq!(moved[1].lane, Lane::Outer);
    harness.state_mut().apply(Command::MoveBox {
        from_m: outside,
        to_m: glam::DVec2::new(-100.0, -100.0),
    });
    settle(&mut harness);
    assert_eq!(positions(&harness), moved);
    assert!(
        harness
            .state()
            .message()
            .is_some_and(|m| m.text.contains("stays where it was"))
    );
    // The race survives a reload, and travels in a share link (version 3).
    let saved = serde_json::to_string(harness.state().state()).unwrap();
    let restored: State = serde_json::from_str(&saved).unwrap();
    assert_eq!(restored.race, harness.state().state().race);
    let mut shared = reward_studio::export::share::SharedState::builtin("reinvent_base", "paper");
    shared.race = restored.race.clone();
    let link = reward_studio::export::share::encode(&shared);
    assert!(link.starts_with("rs3."), "{link}");
    assert_eq!(
        reward_studio::export::share::decode(&link).unwrap().race,
        restored.race
    );
}

/// The audit as the status reports it.
fn audit_status(harness: &Harness<'static, RewardStudioApp>) -> serde_json::Value {
    let status: serde_json::Value = serde_json::from_str(&harness.state().status_json()).unwrap();
    status["audit"].clone()
}

fn ranking(audit: &serde_json::Value) -> Vec<String> {
    audit["battery"]["ranking"]
        .as_array()
        .unwrap_or_else(|| panic!("no ranking in {audit}"))
        .iter()
        .map(|n| n.as_str().unwrap().to_owned())
        .collect()
}

#[test]
fn the_audit_window_ranks_the_behaviours_follows_the_reward_and_plays_one() {
    use reward_studio::app::Command;
    let mut harness = harness(State::default());
    harness.get_by_label("Audit").click();
    settle(&mut harness);
    harness.get_by_label("Audit: what does the reward pay for?");
    let paper = ranking(&audit_status(&harness));
    // The default space (0.5–1 m/s): the centre line at 1 m/s is its only constant speed
    // above the crawl, so 10 behaviours.
    assert_eq!(paper.len(), 10, "{paper:?}");
    // The table: a Watch button per behaviour.
    assert_eq!(harness.query_all_by_label("Watch").count(), 10);

    // A design change re-pays the same trajectories at once.
    harness
        .state_mut()
        .apply(Command::SelectPreset("centerline".to_owned()));
    settle(&mut harness);
    let centre = ranking(&audit_status(&harness));
    assert_ne!(centre, paper);
    assert_eq!(centre[0], "standing still");

    // A Python file pays the battery through its host: `return 1.0` pays each call 1.
    harness.state_mut().apply(Command::SetPython(
        reward_studio::reward::PythonSource::new(
            "one.py",
            "def reward_function(params):\n    return 1.0\n".to_owned(),
        ),
    ));
    settle(&mut harness);
    let audit = audit_status(&harness);
    let warnings = audit["battery"]["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("expect a slow car")),
        "{audit}"
    );

    // Play the first behaviour of the table (sorted by discounted return: the top one).
    let top = ranking(&audit_status(&harness))[0].clone();
    assert_eq!(top, "standing still");
    harness.get_all_by_label("Watch").next().unwrap().click();
    // It plays (so the UI repaints while it does).
    harness.run_steps(2);
    assert!(harness.state().status_json().contains(r#""playing":true"#));
    let episode = harness.state().episode();
    assert_eq!(
        episode.steps.len(),
        3000,
        "standing still runs to the step cap"
    );
    assert!(
        episode
            .steps
            .iter()
            .skip(1)
            .all(|s| s.reward.as_ref().is_some_and(|r| r.total == 1.0))
    );

    // The landscape: drawn over the track, a value per probe.
    harness.state_mut().apply(Command::Play(false));
    harness
        .state_mut()
        .apply(Command::SetLandscape(reward_studio::app::LandscapeView {
            shown: true,
            ..Default::default()
        }));
    settle(&mut harness);
    let audit = audit_status(&harness);
    assert_eq!(audit["landscape"]["probes"], 177 * 11, "{audit}");
    assert_eq!(audit["landscape"]["range"], serde_json::json!([1.0, 1.0]));
}

/// The "Train for real" window: every value it shows is the zip's, each on its key's row, and
/// each warning and refusal sits under the input that raised it (between that input's row and
/// the next one's).
#[test]
fn train_for_real_shows_the_zips_values_and_each_finding_on_its_input() {
    use reward_studio::export::bundle::{Input, Target};
    let mut state = State {
        show_bundle: true,
        ..State::default()
    };
    // 20 episodes over 3 workers: a warning on the workers.
    state.bundle.workers = 3;
    let mut harness = harness(state);
    let bundle = harness
        .state()
        .bundle()
        .expect("the window built its bundle")
        .clone()
        .expect("DRfC takes it");
    assert_eq!(bundle.target, Target::Drfc);
    // The values are the zip's files'.
    let bytes = bundle.zip().unwrap();
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut files = std::collections::HashMap::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let mut text = String::new();
        std::io::Read::read_to_string(&mut entry, &mut text).unwrap();
        let path = entry.name().unwrap().split_once('/').unwrap().1.to_owned();
        files.insert(path, text);
    }
    assert_eq!(files.len(), 6);
    super::bundle::values_are_the_files(&bundle, |path| files[path].clone());
    for value in &bundle.values {
        // Shown: the key, and its value on the same row.
        let key = harness.get_by_label(&value.key);
        let row = key.rect().center().y;
        assert!(
            harness
                .get_all_by_label(&value.value)
                .any(|v| (v.rect().center().y - row).abs() < 2.0),
            "{} = {} is not on its row",
            value.key,
            value.value
        );
    }
    let warning = bundle
        .warnings
        .iter()
        .find(|w| w.input == Input::Workers)
        .expect("a warning on the workers");
    let under = |shown: egui::Rect, input: egui::Rect, next: egui::Rect, what: &str| {
        let y = shown.center().y;
        assert!(
            input.top() < y && y < next.top(),
            "{what} at y {y} is not between its input ({}) and the next ({})",
            input.top(),
            next.top()
        );
    };
    under(
        harness
            .get_by_label(&format!("Warning: {}", warning.text))
            .rect(),
        harness.get_by_label("Workers").rect(),
        harness.get_by_label("Training time").rect(),
        "the workers' warning",
    );
    // DeepRacer-on-AWS with 2 epochs: refused, under the PPO row.
    harness.get_by_label("DeepRacer-on-AWS").click();
    settle(&mut harness);
    let mut state = harness.state().state().clone();
    state.driver.hyperparameters.num_epochs = 2;
    let mut harness = self::harness(state);
    let refused = match harness.state().bundle().unwrap() {
        Err(e) => e.clone(),
        Ok(_) => panic!("DeepRacer-on-AWS took 2 epochs"),
    };
    let problem = refused
        .problems
        .iter()
        .find(|p| p.input == Input::Hyperparameters)
        .expect("a refusal on the hyperparameters");
    under(
        harness.get_by_label(&format!("Refused: {problem}")).rect(),
        harness
            .get_by_label_contains("PPO (the Trained driver's settings)")
            .rect(),
        harness.get_by_label("Race: TIME_TRIAL").rect(),
        "the epochs' refusal",
    );
    assert!(harness.query_by_label_contains("Download").is_none());
    settle(&mut harness);
}

/// A "Train for real" link (version 4) opens the window on the same bundle: the same files,
/// byte for byte, from a fresh app.
#[test]
fn a_train_for_real_link_opens_the_window_on_the_same_bundle() {
    let mut state = State {
        show_bundle: true,
        ..State::default()
    };
    state.bundle.workers = 3;
    state.bundle.name = "shared-run".to_owned();
    state.driver.hyperparameters.num_episodes_between_training = 30;
    let mut sender = harness(state);
    sender.get_by_label("Copy link to these settings").click();
    settle(&mut sender);
    let link = sender.state().last_link().expect("a link").to_owned();
    assert!(link.starts_with("rs4."), "{link}");
    let sent = sender.state().bundle().unwrap().clone().unwrap();
    assert_eq!(sent.name, "shared-run");
    let mut receiver = harness(State::default());
    assert!(!receiver.state().state().show_bundle);
    receiver.state_mut().open_link(&link);
    settle(&mut receiver);
    assert!(receiver.state().state().show_bundle);
    let got = receiver.state().bundle().unwrap().clone().unwrap();
    assert_eq!(got.files, sent.files);
}

/// The run window trains the preview as the run was trained and sets it beside the real curve:
/// the console run's three iterations, three seeds of the preview, and the findings
/// `analyze --compare-preview` prints (the same analysis::preview).
#[test]
fn the_run_window_sets_the_preview_beside_the_real_run() {
    use reward_studio::app::Command;
    let mut harness = harness(State::default());
    harness
        .state_mut()
        .apply(Command::LoadFiles(shared_run_files(
            "console-training-2022_august_open.tar.gz",
        )));
    settle_run(&mut harness);
    let real: Vec<f64> = harness
        .state()
        .run_analysis()
        .expect("analysed")
        .iterations
        .iter()
        .map(|r| r.mean_progress)
        .collect();
    assert_eq!(real.len(), 3);
    // Below the curves, out of the window's view: clicked through AccessKit.
    harness
        .get_by_label("Train the preview as this run was trained")
        .click_accesskit();
    let started = std::time::Instant::now();
    while harness.state().preview().is_none() {
        assert!(
            started.elapsed().as_secs() < 120,
            "the preview did not finish: {:?} {:?}",
            harness.state().preview_progress(),
            harness.state().message().map(|m| m.text.clone())
        );
        harness.step();
    }
    settle(&mut harness);
    let comparison = harness.state().preview().unwrap().clone();
    let shown: Vec<f64> = comparison
        .iterations
        .iter()
        .map(|i| i.real_progress_pct)
        .collect();
    assert_eq!(shown, real, "the real side is the run's own curve");
    assert!(
        comparison
            .iterations
            .iter()
            .all(|i| i.preview_progress_pct.is_some_and(|p| p > 0.0 && p < 100.0))
    );
    assert_eq!(comparison.preview_laps_secs.len(), 3);
    assert_eq!(comparison.findings.len(), 3);
    for finding in &comparison.findings {
        harness.get_by_label(&format!("- {finding}"));
    }
}
