//! Replaying the real logs in ../shared/logs: the rebuilt params must agree with what the
//! simulator logged (DEEPRACER.md §4, §10, §13).
#![cfg(not(target_arch = "wasm32"))]

use std::path::PathBuf;

use reward_studio::deepracer::params::Params;
use reward_studio::deepracer::simtrace::{Log, LogFormat, parse_log};
use reward_studio::reward::samples;
use reward_studio::sim::replay::{ReplayedStep, replay};
use reward_studio::track::Track;
use reward_studio::track::catalog;

fn shared_log(name: &str) -> Log {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/logs")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (the tests need ../shared beside the checkout)",
            path.display()
        )
    });
    parse_log(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn track(stem: &str) -> Track {
    catalog::find(stem).unwrap().load().unwrap()
}

/// The CSV's `closest_waypoint`: next if |P − Q_next| < |P − Q_prev|, else prev (§4.2).
fn nearer_waypoint(params: &Params) -> usize {
    let [prev, next] = params.closest_waypoints;
    let p = glam::DVec2::new(params.x, params.y);
    let w = &params.waypoints;
    if p.distance(w[next]) < p.distance(w[prev]) {
        next
    } else {
        prev
    }
}

/// Check every row; returns the replayed steps.
fn check_replay(name: &str, stem: &str, progress_tolerance: f64) -> (Log, Vec<ReplayedStep>) {
    let log = shared_log(name);
    assert!(log.skipped.is_empty(), "{name}: {:?}", log.skipped);
    let track = track(stem);
    let steps = replay(&track, &log.rows);
    assert_eq!(steps.len(), log.rows.len());
    let mut worst = 0.0f64;
    for step in &steps {
        let row = &log.rows[step.row];
        let err = (step.params.progress.value() - row.progress).abs();
        worst = worst.max(err);
        assert!(
            err <= progress_tolerance,
            "{name} line {}: progress {} rebuilt, {} logged (s0 {})",
            row.line,
            step.params.progress.value(),
            row.progress,
            step.start_fraction
        );
        assert_eq!(
            nearer_waypoint(&step.params),
            row.closest_waypoint,
            "{name} line {}: closest waypoint (params {:?})",
            row.line,
            step.params.closest_waypoints
        );
        assert!(step.params.distance_from_center >= 0.0);
    }
    eprintln!(
        "{name}: {} rows, worst progress error {worst:e}",
        steps.len()
    );
    (log, steps)
}

#[test]
fn console_training_csv_replays_exactly() {
    let (log, _) = check_replay(
        "console-training-simtrace-2-iteration.csv",
        "reinvent_base",
        1e-6,
    );
    assert_eq!(log.format, LogFormat::SimtraceCsv { columns: 17 });
    assert_eq!(log.rows.len(), 456);
}

#[test]
fn console_evaluation_csv_replays_exactly() {
    let (log, _) = check_replay(
        "console-evaluation-simtrace-0-iteration.csv",
        "reinvent_base",
        1e-6,
    );
    assert_eq!(log.rows.len(), 737);
}

#[test]
fn drfc_training_csv_replays_and_rescores_exactly() {
    let (log, steps) = check_replay(
        "drfc-training-simtrace-2-iteration.csv",
        "reinvent_base",
        1e-6,
    );
    assert_eq!(log.rows.len(), 472);
    // The run used the centre-line sample: re-scoring reproduces the reward column exactly.
    let mut scored = 0;
    for step in &steps {
        let row = &log.rows[step.row];
        if row.is_prepare_or_pause() {
            assert_eq!(row.reward, 0.0);
            continue;
        }
        assert_eq!(
            samples::centre_line(&step.params),
            row.reward,
            "line {}",
            row.line
        );
        scored += 1;
    }
    assert_eq!(scored, 472 - 20);
}

#[test]
fn droa_continuous_csv_replays_on_the_cw_file() {
    let (log, _) = check_replay(
        "drona-continuous-training-simtrace-0-iteration.csv",
        "reInvent2019_wide_cw",
        1e-6,
    );
    assert_eq!(log.format, LogFormat::SimtraceCsv { columns: 19 });
    assert_eq!(log.rows.len(), 397);
}

#[test]
fn robomaker_sim_trace_lines_replay_within_their_printed_precision() {
    // X, Y are printed with 4 decimals (±5e-5 m) and progress too: the rebuilt progress can
    // differ by the rounding of both, 100·(5e-5·√2)/L + 5e-5 ≈ 5e-4 %.
    let (log, _) = check_replay(
        "console-evaluation-robomaker-SIM_TRACE_LOG-lines.log",
        "reinvent_base",
        1e-3,
    );
    assert_eq!(log.format, LogFormat::SimTraceLog);
    assert_eq!(log.rows.len(), 737);
}

#[test]
fn droa_simulation_log_replays_and_its_summaries_add_up() {
    let (log, _) = check_replay(
        "drona-simulation-log-SIM_TRACE_LOG-first300.log",
        "reInvent2019_wide_cw",
        1e-3,
    );
    assert_eq!(log.rows.len(), 300);
    assert_eq!(log.summaries.len(), 5);
    // Total reward = the sum of the episode's rewards (printed to 4 dp); episode = simtrace + 1.
    for summary in &log.summaries {
        let total: f64 = log
            .rows
            .iter()
            .filter(|r| r.episode + 1 == summary.episode)
            .map(|r| r.reward)
            .sum();
        assert!(
            (total - summary.total_reward).abs() < 0.01,
            "episode {}: {total} vs {}",
            summary.episode,
            summary.total_reward
        );
    }
}

/// The test vectors of DEEPRACER.md §13.
#[test]
fn test_vectors_of_deepracer_md_13() {
    struct Vector {
        log: &'static str,
        stem: &'static str,
        episode: i64,
        steps: f64,
        s0: f64,
        nd: f64,
        closest: [usize; 2],
        dfc: f64,
        width: f64,
        left: bool,
        proj: f64,
        progress: f64,
    }
    let vectors = [
        Vector {
            log: "console-training-simtrace-2-iteration.csv",
            stem: "reinvent_base",
            episode: 40,
            steps: 2.0,
            s0: 0.0,
            nd: 0.0079055136,
            closest: [0, 1],
            dfc: 0.0,
            width: 0.7619998,
            left: true,
            proj: 0.14,
            progress: 0.79055136,
        },
        Vector {
            log: "console-training-simtrace-2-iteration.csv",
            stem: "reinvent_base",
            episode: 59,
            steps: 25.0,
            s0: 0.95,
            nd: 0.0745575263,
            closest: [8, 9],
            dfc: 0.5563812,
            width: 0.7620001,
            left: false,
            proj: 1.3203511,
            progress: 12.45575263,
        },
        Vector {
            log: "drona-continuous-training-simtrace-0-iteration.csv",
            stem: "reInvent2019_wide_cw",
            episode: 3,
            steps: 8.0,
            s0: 0.15,
            nd: 0.1945106674,
            closest: [12, 13],
            dfc: 0.0206357,
            width: 1.0598565,
            left: true,
            proj: 3.2285056,
            progress: 4.45106674,
        },
    ];
    for v in vectors {
        let log = shared_log(v.log);
        let track = track(v.stem);
        let steps = replay(&track, &log.rows);
        let step = steps
            .iter()
            .find(|s| log.rows[s.row].episode == v.episode && log.rows[s.row].steps == v.steps)
            .unwrap();
        let p = &step.params;
        let what = format!("{} ep{} st{}", v.log, v.episode, v.steps);
        assert!(
            (step.start_fraction - v.s0).abs() < 1e-12,
            "{what}: s0 {}",
            step.start_fraction
        );
        assert!(
            (p.projection_distance / p.track_length - v.nd).abs() < 1e-10,
            "{what}: nd"
        );
        assert_eq!(p.closest_waypoints, v.closest, "{what}");
        assert!(
            (p.distance_from_center - v.dfc).abs() < 1e-7,
            "{what}: dfc {}",
            p.distance_from_center
        );
        assert!(
            (p.track_width - v.width).abs() < 1e-7,
            "{what}: width {}",
            p.track_width
        );
        assert_eq!(p.is_left_of_center, v.left, "{what}");
        assert!(
            (p.projection_distance - v.proj).abs() < 1e-7,
            "{what}: proj"
        );
        assert!(
            (p.progress.value() - v.progress).abs() < 1e-8,
            "{what}: progress"
        );
    }
}

#[test]
fn replayed_episodes_carry_the_logged_statuses_and_rewards() {
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::Status;
    use reward_studio::sim::replay::replay_episodes;
    let log = shared_log("drfc-training-simtrace-2-iteration.csv");
    let mut engine = RewardEngine::new(presets::preset("centerline").unwrap());
    let episodes = replay_episodes(&track("reinvent_base"), &log.rows, &mut engine);
    assert_eq!(episodes.len(), 20);
    let mut row = 0;
    for episode in &episodes {
        assert_eq!(episode.status, Status::OffTrack);
        assert_eq!(episode.steps[0].status, Status::Prepare);
        assert!(episode.steps[0].reward.is_none());
        for step in &episode.steps {
            let logged = &log.rows[row];
            if let Some(b) = &step.reward {
                // The run used the centre-line sample: the logged reward, exactly.
                assert_eq!(b.total, logged.reward, "row {}", logged.line);
            }
            assert_eq!(step.action.speed_mps, logged.speed_mps);
            row += 1;
        }
    }
    assert_eq!(row, log.rows.len());
    // One worker: the engine saw every non-prepare row.
    assert_eq!(engine.state().calls() as usize, log.rows.len() - 20);
}

#[test]
fn every_log_parsed_in_pieces_equals_the_whole_parse() {
    // Pieces of a few kilobytes, cut after a newline, as the app feeds a large file frame by
    // frame: the same rows, summaries, skipped lines and line numbers.
    for name in [
        "console-evaluation-simtrace-0-iteration.csv",
        "console-training-simtrace-2-iteration.csv",
        "drfc-training-simtrace-2-iteration.csv",
        "drona-continuous-training-simtrace-0-iteration.csv",
        "console-evaluation-robomaker-SIM_TRACE_LOG-lines.log",
        "drona-simulation-log-SIM_TRACE_LOG-first300.log",
    ] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/logs")
            .join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let (mut parser, mut offset) =
            reward_studio::deepracer::simtrace::LogParser::new(&text).unwrap();
        let mut line_no = parser.first_line_no;
        let mut pieces = 0;
        while offset < text.len() {
            let wanted = (offset + 3000).min(text.len());
            let end = text[wanted..]
                .find('\n')
                .map_or(text.len(), |i| wanted + i + 1);
            let piece = &text[offset..end];
            parser.feed(piece, line_no);
            line_no += piece.lines().count();
            offset = end;
            pieces += 1;
        }
        assert!(pieces > 5, "{name}: {pieces}");
        assert_eq!(
            parser.finish().unwrap(),
            parse_log(&text).unwrap(),
            "{name}"
        );
    }
}
