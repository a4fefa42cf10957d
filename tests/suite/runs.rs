//! Whole runs as downloaded (../shared/logs/runs) and every single log in ../shared/logs, read
//! by the run reader and analysed: the facts, the episodes, the track, the worker split.
#![cfg(not(target_arch = "wasm32"))]

use std::path::PathBuf;

use reward_studio::analysis::run::analyze;
use reward_studio::deepracer::action_space::ActionSpace;
use reward_studio::deepracer::archive::{ArchiveKind, Member, Unpacker};
use reward_studio::deepracer::run::track_match::{MatchedBy, identify};
use reward_studio::deepracer::run::{FileKind, Phase, Run, RunReader, split_by_worker};
use reward_studio::deepracer::simtrace::parse_log;

fn shared(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/logs")
        .join(path)
}

fn read(name: &str) -> Vec<u8> {
    let path = shared(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn run_of(name: &str) -> (ArchiveKind, Run) {
    let mut unpacker = Unpacker::open(name, read(name)).unwrap();
    let kind = unpacker.kind();
    let mut reader = RunReader::default();
    while let Some(member) = unpacker.next_member() {
        reader.add(member.unwrap());
    }
    (
        kind,
        reader.finish().unwrap_or_else(|e| panic!("{name}: {e}")),
    )
}

fn kinds(run: &Run) -> Vec<(String, FileKind)> {
    run.files
        .iter()
        .map(|f| {
            let name = f.path.rsplit('/').next().unwrap().to_owned();
            (name, f.kind.clone())
        })
        .collect()
}

#[test]
fn the_console_archive_reads_as_a_run_on_an_older_august_open() {
    let (kind, run) = run_of("runs/console-training-2022_august_open.tar.gz");
    assert_eq!(kind, ArchiveKind::TarGz);
    let files = kinds(&run);
    let simtraces: Vec<(Option<usize>, usize)> = files
        .iter()
        .filter_map(|(_, k)| match k {
            FileKind::Simtrace {
                phase: Phase::Training,
                iteration,
                rows,
            } => Some((*iteration, *rows)),
            _ => None,
        })
        .collect();
    assert_eq!(simtraces.len(), 3);
    assert_eq!(
        simtraces.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
        [Some(0), Some(1), Some(2)]
    );
    assert_eq!(run.episodes.len(), 60);
    assert_eq!(run.workers, 1);
    assert!(
        files.iter().any(|(name, k)| name.ends_with("robomaker.log")
            && matches!(
                k,
                FileKind::StepLog {
                    steps_used: false,
                    ..
                }
            )),
        "{files:?}"
    );
    assert!(
        files
            .iter()
            .any(|(name, k)| name.ends_with("sagemaker.log") && *k == FileKind::Log)
    );
    assert!(files.iter().any(|(_, k)| matches!(
        k,
        FileKind::Metrics {
            phase: Phase::Training,
            ..
        }
    )));
    let facts = &run.facts;
    assert_eq!(facts.world_name.as_deref(), Some("2022_august_open"));
    assert_eq!(facts.race_type.as_deref(), Some("TIME_TRIAL"));
    assert_eq!(facts.algorithm.as_deref(), Some("clipped_ppo"));
    assert_eq!(facts.started.as_deref(), Some("2022-08-03 09:01:17"));
    assert_eq!(facts.hyperparameters["discount_factor"], 0.999);
    assert_eq!(facts.hyperparameters["num_epochs"], 10);
    let Some(ActionSpace::Discrete { actions }) = &facts.action_space else {
        panic!("{:?}", facts.action_space)
    };
    // The console's 7 × 3 grid: −30…30° by 10°, 1.33 / 2.67 / 4 m/s.
    assert_eq!(actions.len(), 21);
    assert_eq!(
        (actions[2].steering_angle_deg, actions[2].speed_mps),
        (-30.0, 4.0)
    );
    // 60 training episodes and 5 evaluation episodes after each of the 3 iterations.
    let phase = |p: &str| {
        run.training_metrics
            .iter()
            .filter(|m| m.phase.as_deref() == Some(p))
            .count()
    };
    assert_eq!((phase("training"), phase("evaluation")), (60, 15));
    // The track: 43.312 m logged, today's file is 43.305 m: found by the positions, with a note.
    let found = identify(&run.rows, facts.world_name.as_deref()).unwrap();
    assert_eq!(found.entry.file_stem, "2022_august_open_ccw");
    assert_eq!(found.by, MatchedBy::Positions);
    let note = found.note().unwrap();
    assert!(
        note.contains("43.312 m") && note.contains("43.305 m"),
        "{note}"
    );
}

#[test]
fn the_droa_archive_has_training_and_evaluation_with_both_lap_times() {
    let (_, run) = run_of("runs/droa-2026-03-Spain_track.tar.gz");
    assert_eq!(run.episodes_of(Phase::Training).count(), 40);
    assert_eq!(run.episodes_of(Phase::Evaluation).count(), 3);
    assert_eq!(run.facts.world_name.as_deref(), Some("Spain_track"));
    assert_eq!(run.facts.started.as_deref(), Some("2026-03-06 18:33:59"));
    assert_eq!(run.facts.hyperparameters["discount_factor"], 0.95);
    let found = identify(&run.rows, run.facts.world_name.as_deref()).unwrap();
    assert_eq!(
        (found.entry.file_stem, found.by, found.note()),
        ("Spain_track", MatchedBy::Length, None)
    );
    let track = found.entry.load().unwrap();
    let analysis = analyze(&run, &track, None);
    let laps: Vec<(Option<f64>, Option<f64>)> = analysis
        .evaluation
        .iter()
        .map(|r| (r.lap_secs, r.metrics_lap_secs))
        .collect();
    let round = |v: Option<f64>| v.map(|x| (x * 1000.0).round() / 1000.0);
    assert_eq!(
        laps.iter()
            .map(|(a, b)| (round(*a), round(*b)))
            .collect::<Vec<_>>(),
        [
            (Some(30.825), Some(30.884)),
            (Some(28.507), Some(28.573)),
            (Some(28.252), Some(28.312))
        ]
    );
    assert_eq!(analysis.evaluation[0].off_track_count, Some(1));
    assert_eq!(analysis.iterations.len(), 2);
    assert!(analysis.iterations.iter().all(|r| r.episodes == 20));
}

/// Every single log of ../shared/logs, read as a run of one file: its track found, its
/// episodes counted as the README says.
#[test]
fn every_single_shared_log_reads_as_a_run() {
    for (file, track, episodes, phase) in [
        (
            "console-training-simtrace-2-iteration.csv",
            "reinvent_base",
            20,
            Phase::Training,
        ),
        (
            "console-evaluation-simtrace-0-iteration.csv",
            "reinvent_base",
            3,
            Phase::Evaluation,
        ),
        (
            "console-evaluation-robomaker-SIM_TRACE_LOG-lines.log",
            "reinvent_base",
            3,
            Phase::Evaluation,
        ),
        (
            "drfc-training-simtrace-2-iteration.csv",
            "reinvent_base",
            20,
            Phase::Training,
        ),
        (
            "drona-continuous-training-simtrace-0-iteration.csv",
            "reInvent2019_wide_cw",
            20,
            Phase::Training,
        ),
        (
            "drona-simulation-log-SIM_TRACE_LOG-first300.log",
            "reInvent2019_wide_cw",
            17,
            Phase::Training,
        ),
    ] {
        let (kind, run) = run_of(file);
        assert_eq!(kind, ArchiveKind::Plain);
        assert_eq!(run.episodes_of(phase).count(), episodes, "{file}");
        let found = identify(&run.rows, None).unwrap();
        assert_eq!(found.entry.file_stem, track, "{file}");
        assert_eq!(found.note(), None, "{file}");
        // And through `analyze`, as a user gives it.
        let json = analyze_json(&[&shared(file)]);
        assert_eq!(json["track"], track, "{file}");
        let counted = match phase {
            Phase::Training => json["episodes"].as_u64(),
            Phase::Evaluation => json["evaluation"].as_array().map(|a| a.len() as u64),
        };
        assert_eq!(counted, Some(episodes as u64), "{file}");
    }
}

#[test]
fn a_log_holding_two_workers_interleaved_is_split_per_worker() {
    let a =
        String::from_utf8(read("console-evaluation-robomaker-SIM_TRACE_LOG-lines.log")).unwrap();
    let b = String::from_utf8(read("drona-simulation-log-SIM_TRACE_LOG-first300.log")).unwrap();
    // As `docker compose logs` prints two robomaker containers: a name, a bar, a timestamp.
    let mut lines = Vec::new();
    let (mut ia, mut ib) = (a.lines(), b.lines());
    loop {
        let (la, lb) = (ia.next(), ib.next());
        if la.is_none() && lb.is_none() {
            break;
        }
        if let Some(l) = la {
            lines.push(format!("robomaker-1  | 2026-03-06T20:36:57.936Z {l}"));
        }
        if let Some(l) = lb {
            lines.push(format!("robomaker-2  | 2026-03-06T20:36:58.001Z {l}"));
        }
    }
    let text = lines.join("\n");
    let workers = split_by_worker(&text).unwrap();
    assert_eq!(workers.len(), 2);
    let strip = |rows: &[reward_studio::deepracer::simtrace::LogRow]| {
        rows.iter()
            .map(|r| {
                let mut r = r.clone();
                r.line = 0;
                r
            })
            .collect::<Vec<_>>()
    };
    let log_b = parse_log(&b).unwrap();
    assert_eq!(
        strip(&workers[0].log.rows),
        strip(&parse_log(&a).unwrap().rows)
    );
    assert_eq!(strip(&workers[1].log.rows), strip(&log_b.rows));
    assert_eq!(workers[1].log.summaries.len(), log_b.summaries.len());
    // As a run: two workers, each its own episodes.
    let mut reader = RunReader::default();
    reader.add(Member {
        path: "logs/training/robomaker.log".to_owned(),
        bytes: text.into_bytes(),
    });
    let run = reader.finish().unwrap();
    assert_eq!(run.workers, 2);
    let per_worker = |w: usize| run.episodes.iter().filter(|e| e.worker == w).count();
    assert_eq!((per_worker(0), per_worker(1)), (3, 17));
}

#[test]
fn not_a_run_says_what_was_there() {
    let mut reader = RunReader::default();
    reader.add(Member {
        path: "notes/readme.txt".to_owned(),
        bytes: b"nothing here".to_vec(),
    });
    reader.add(Member {
        path: "x/0-iteration.csv".to_owned(),
        bytes: b"episode,steps\n1,2\n".to_vec(),
    });
    let error = reader.finish().unwrap_err().to_string();
    assert!(error.starts_with("no steps"), "{error}");
    assert!(
        error.contains("x/0-iteration.csv: the simtrace header has no \"X\" column"),
        "{error}"
    );
}

fn analyze_json(paths: &[&std::path::Path]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_reward-studio"))
        .arg("analyze")
        .args(paths)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The same run as a `.tar.gz`, as a `.zip` of its files and as the folder they unpack to:
/// one analysis (the file list aside, whose paths name the container).
#[test]
fn a_run_reads_the_same_from_a_tarball_a_zip_and_a_folder() {
    let name = "runs/droa-2026-03-Spain_track.tar.gz";
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("droa-run");
    let _ = std::fs::remove_dir_all(&dir);
    let zip_path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("droa-run.zip");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&zip_path).unwrap());
    let mut unpacker = Unpacker::open(name, read(name)).unwrap();
    while let Some(member) = unpacker.next_member() {
        let member = member.unwrap();
        let path = dir.join(&member.path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &member.bytes).unwrap();
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.start_file(member.path.as_str(), options).unwrap();
        std::io::Write::write_all(&mut zip, &member.bytes).unwrap();
    }
    zip.finish().unwrap();
    let without_files = |mut v: serde_json::Value| {
        let files = v.as_object_mut().unwrap().remove("files").unwrap();
        (v, files.as_array().unwrap().len())
    };
    let (tarball, n) = without_files(analyze_json(&[&shared(name)]));
    assert_eq!(n, 7); // 3 simtrace CSVs, 2 simulation logs, 2 metrics files
    assert_eq!(
        without_files(analyze_json(&[&zip_path])),
        (tarball.clone(), n)
    );
    assert_eq!(without_files(analyze_json(&[&dir])), (tarball.clone(), n));
    assert_eq!(tarball["track"], "Spain_track");
    assert_eq!(tarball["episodes"], 40);
    // Not a run: the error names what it was given and what was missing.
    let notes = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("notes.txt");
    std::fs::write(&notes, "nothing").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_reward-studio"))
        .args(["analyze", notes.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("notes.txt: no steps: no simtrace CSV"),
        "{stderr}"
    );
}

/// A log whose `track_len` is printed with two decimals (as DRfC prints it: 17.71) finds its
/// built-in track by the length, with no note: the length agrees at the printed precision.
#[test]
fn a_two_decimal_track_len_finds_its_built_in_track() {
    let text = String::from_utf8(read("drfc-training-simtrace-2-iteration.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let column = header.split(',').position(|c| c == "track_len").unwrap();
    let mut rounded = vec![header.to_owned()];
    for line in lines {
        let mut fields: Vec<String> = line.split(',').map(str::to_owned).collect();
        let len: f64 = fields[column].parse().unwrap();
        fields[column] = format!("{len:.2}");
        rounded.push(fields.join(","));
    }
    let mut reader = RunReader::default();
    reader.add(Member {
        path: "2-iteration.csv".to_owned(),
        bytes: rounded.join("\n").into_bytes(),
    });
    let run = reader.finish().unwrap();
    assert_eq!(run.rows[0].track_len_m, 17.71);
    let found = identify(&run.rows, None).unwrap();
    assert_eq!(
        (found.entry.file_stem, found.by, found.note()),
        ("reinvent_base", MatchedBy::Length, None)
    );
}

/// A head-to-bot run (`tests/data/h2b-robomaker.log`, a simulated run written in the console
/// robomaker log's format by `tests/python/make_h2b_log.py`): its facts say what was on the
/// track, its crashed episodes are counted, and the crash heatmap holds one exit per crash.
#[test]
fn a_head_to_bot_run_reads_its_bots_and_counts_its_crashes() {
    let log = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/h2b-robomaker.log");
    let text = std::fs::read_to_string(&log).unwrap();
    // The truth, from the lines themselves: episodes whose last step says crashed.
    let crashed_lines = text
        .lines()
        .filter(|l| l.starts_with("SIM_TRACE_LOG:") && l.contains(",crashed,"))
        .count();
    assert!(crashed_lines >= 3, "{crashed_lines}");
    let json = analyze_json(&[&log]);
    assert_eq!(json["race_type"], "HEAD_TO_BOT");
    assert_eq!(json["world_name"], "reinvent_base");
    let bots = &json["scenario"]["bots"];
    assert_eq!(bots["count"], 3);
    assert_eq!(bots["speed_mps"], 0.4);
    assert_eq!(bots["lane_change"], true);
    assert_eq!(bots["lane_change_secs"], serde_json::json!([3.0, 5.0]));
    assert_eq!(json["scenario"]["obstacles"], serde_json::Value::Null);
    // The truncated value roslaunch printed is not read as a fact.
    assert!(json["scenario_keys"].get("METRICS_S3_BUCKET").is_none());
    assert_eq!(json["crashed_episodes"], crashed_lines);
    let per_iteration: u64 = json["iterations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["crashes"].as_u64().unwrap())
        .sum();
    assert_eq!(per_iteration as usize, crashed_lines);
    // The crash heatmap: one count per crash, in the cell of its last step.
    let mut reader = RunReader::default();
    reader.add(Member {
        path: "logs/training/h2b-robomaker.log".to_owned(),
        bytes: text.into_bytes(),
    });
    let run = reader.finish().unwrap();
    let track = reward_studio::track::catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap();
    let analysis = analyze(&run, &track, None);
    let crashes = analysis
        .heatmaps
        .values(reward_studio::analysis::run::HeatLayer::Crashes);
    let total: f64 = crashes.iter().map(|(_, n)| n).sum();
    assert_eq!(total as usize, crashed_lines);
}

fn reward_studio(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_reward-studio"))
        .args(args)
        .output()
        .unwrap()
}

/// `analyze --compare-preview` on both whole runs: the real curve beside the preview's. The
/// DeepRacer-on-AWS archive's simtrace holds two iterations, its training metrics all 29
/// (580 episodes): the real side is the metrics', hand-counted here from the JSON; the
/// console's metrics hold no more than its simtrace, so its side is the simtrace's.
#[test]
fn compare_preview_sets_the_preview_beside_both_real_runs() {
    let droa = shared("runs/droa-2026-03-Spain_track.tar.gz");
    let args = |path: &std::path::Path, json: bool| {
        let mut a = vec![
            "analyze".to_owned(),
            path.to_string_lossy().into_owned(),
            "--preset".to_owned(),
            "centerline".to_owned(),
            "--compare-preview".to_owned(),
            "--preview-seeds".to_owned(),
            "1".to_owned(),
        ];
        if json {
            a.push("--json".to_owned());
        }
        a
    };
    let run = |a: Vec<String>| {
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        let out = reward_studio(&refs);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let value: serde_json::Value = serde_json::from_str(&run(args(&droa, true))).unwrap();
    let preview = &value["preview"];
    assert_eq!(preview["seeds"], 1);
    assert_eq!(preview["iterations"], 29);
    // The run's own hyperparameters: 3 epochs, γ 0.95.
    assert_eq!(preview["hyperparameters"]["num_epochs"], 3);
    assert_eq!(preview["hyperparameters"]["discount_factor"], 0.95);
    let rows = preview["comparison"]["iterations"].as_array().unwrap();
    assert_eq!(rows.len(), 29);
    // Iteration 28, episodes 561–580 of the metrics file: 8 of 20 laps, mean progress 64.3 %
    // (counted from the metrics JSON with python3's json module).
    assert_eq!(rows[28]["real_completion_pct"], 40.0);
    let progress = rows[28]["real_progress_pct"].as_f64().unwrap();
    assert!((progress - 64.3).abs() < 0.05, "{progress}");
    assert_eq!(
        rows[0]["real_progress_pct"]
            .as_f64()
            .map(|p| (p * 10.0).round()),
        Some(24.0)
    );
    for row in rows {
        let p = row["preview_progress_pct"].as_f64().unwrap();
        assert!(p.is_finite() && (0.0..=100.0).contains(&p), "{row}");
    }
    assert_eq!(
        preview["comparison"]["real_laps_s"],
        serde_json::json!([30.884, 28.573, 28.312])
    );
    let findings = preview["comparison"]["findings"].as_array().unwrap();
    assert_eq!(findings.len(), 3, "{findings:?}");
    assert!(
        findings[0]
            .as_str()
            .unwrap()
            .contains("real completion peaked at 40 % (iteration 28)"),
        "{findings:?}"
    );
    assert!(
        findings[2]
            .as_str()
            .unwrap()
            .contains("the real best lap is 28.31 s"),
        "{findings:?}"
    );
    let table = run(args(&droa, false));
    assert!(
        table.contains("preview: PPO in the simulator, 1 seed(s) × 29 iteration(s)"),
        "{table}"
    );
    assert!(
        table.contains("the real curve is the training metrics'"),
        "{table}"
    );
    // The console run: three iterations from the simtrace, no evaluation.
    let console = shared("runs/console-training-2022_august_open.tar.gz");
    let value: serde_json::Value = serde_json::from_str(&run(args(&console, true))).unwrap();
    let rows = value["preview"]["comparison"]["iterations"]
        .as_array()
        .unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(
        rows[1]["real_progress_pct"],
        value["iterations"][1]["mean_progress"]
    );
    assert!(
        value["preview"]["comparison"]["findings"][2]
            .as_str()
            .unwrap()
            .contains("no evaluation lap")
    );
    // Without a reward the run does not hold, the preview cannot train.
    let out = reward_studio(&["analyze", console.to_str().unwrap(), "--compare-preview"]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("holds no reward_function.py"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
