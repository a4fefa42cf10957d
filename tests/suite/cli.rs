//! The `reward-studio` binary: presets, design files and their errors, scoring with a design.
#![cfg(not(target_arch = "wasm32"))]

use std::path::PathBuf;
use std::process::{Command, Output};

use reward_studio::reward::Design;

pub(crate) fn reward_studio(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reward-studio"))
        .args(args)
        .output()
        .expect("the binary runs")
}

pub(crate) fn stdout(output: &Output) -> String {
    String::from_utf8(output.stdout.clone()).unwrap()
}

pub(crate) fn stderr(output: &Output) -> String {
    String::from_utf8(output.stderr.clone()).unwrap()
}

/// The command failed, and its standard error says `text`.
fn fails_saying(out: &Output, text: &str) {
    assert!(!out.status.success(), "it succeeded: {}", stdout(out));
    assert!(stderr(out).contains(text), "{}", stderr(out));
}

fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn presets_lists_every_preset_and_design_prints_valid_json() {
    let out = reward_studio(&["presets"]);
    assert!(out.status.success());
    let names: Vec<String> = stdout(&out)
        .lines()
        .map(|l| l.split_whitespace().next().unwrap().to_owned())
        .collect();
    assert_eq!(
        names,
        [
            "paper",
            "paper-unweighted",
            "paper-objects",
            "centerline",
            "borders",
            "zigzag",
            "aws-object-avoidance",
            "raceline"
        ]
    );
    for name in &names {
        let out = reward_studio(&["design", "--preset", name]);
        assert!(out.status.success(), "{}", stderr(&out));
        let design = Design::from_json(name, &stdout(&out)).unwrap();
        assert_eq!(
            design,
            reward_studio::reward::presets::preset(name).unwrap()
        );
    }
}

#[test]
fn a_bad_design_file_is_an_error_naming_the_file_and_field() {
    let path = scratch(
        "bad-design.json",
        r#"{"version": 1, "steering": {"enabled": true, "k_per_deg": 50}}"#,
    );
    let out = reward_studio(&["design", "--design", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("bad-design.json: steering.k_per_deg = 50 is outside its range [0, 10]"),
        "{err}"
    );
    let out = reward_studio(&["design", "--preset", "nope"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("unknown preset \"nope\""));
}

#[test]
fn score_with_a_design_file_writes_every_component() {
    let design = scratch(
        "velocity-only.json",
        r#"{"version": 1, "velocity": {"enabled": true, "alpha": 1.0, "target_mps": 2.0},
            "step_cost": {"enabled": true, "cost": 0.5}}"#,
    );
    let log = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/logs/console-training-simtrace-2-iteration.csv");
    let out = reward_studio(&[
        "score",
        "--track",
        "reinvent_base",
        "--design",
        design.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut scored = 0;
    for line in stdout(&out).lines() {
        let row: serde_json::Value = serde_json::from_str(line).unwrap();
        if row["status"] == "prepare" {
            assert_eq!(row["reward"], 0.0);
            continue;
        }
        // R = e^(−|2 − v|) − 0.5 with v the logged (commanded) speed.
        let speed = row["params"]["speed"].as_f64().unwrap();
        let velocity = (-(2.0 - speed).abs()).exp();
        let components = &row["components"];
        assert_eq!(components["velocity"].as_f64().unwrap(), velocity);
        assert_eq!(components["step_cost"].as_f64().unwrap(), -0.5);
        assert_eq!(components.as_object().unwrap().len(), 2);
        assert!((row["reward"].as_f64().unwrap() - (velocity - 0.5)).abs() < 1e-15);
        scored += 1;
    }
    assert!(scored > 100, "{scored} rows scored");
}

#[test]
fn figures_writes_five_pngs_and_csvs() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("figures");
    let _ = std::fs::remove_dir_all(&dir);
    let out = reward_studio(&["figures", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let ids = [
        "velocity_alpha",
        "velocity_scatter",
        "progress_regularisation",
        "steering_smooth_abrupt",
        "steering_curvature_weighting",
    ];
    for id in ids {
        let png = std::fs::File::open(dir.join(format!("{id}.png"))).unwrap();
        let reader = png::Decoder::new(std::io::BufReader::new(png))
            .read_info()
            .unwrap();
        assert_eq!(
            (reader.info().width, reader.info().height),
            (1200, 760),
            "{id}"
        );
        let csv = std::fs::read_to_string(dir.join(format!("{id}.csv"))).unwrap();
        assert!(
            csv.starts_with("series,x,y\n") && csv.lines().count() > 100,
            "{id}"
        );
    }
    // Figure 1 at α = 3: R = e^(−3·error) on every row.
    let csv = std::fs::read_to_string(dir.join("velocity_alpha.csv")).unwrap();
    let rows: Vec<(f64, f64)> = csv
        .lines()
        .filter(|l| l.starts_with("α = 3,"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 101);
    for (error, r) in rows {
        assert!((r - (-3.0 * error).exp()).abs() < 1e-12);
    }
    // Figure 5: the weighted penalty is never below the unweighted one at the same step.
    let csv = std::fs::read_to_string(dir.join("steering_curvature_weighting.csv")).unwrap();
    let of = |name: &str| -> Vec<f64> {
        csv.lines()
            .filter(|l| l.starts_with(name))
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let (unweighted, weighted) = (of("unweighted,"), of("curvature-weighted,"));
    assert_eq!(unweighted.len(), weighted.len());
    assert!(unweighted.iter().zip(&weighted).all(|(u, w)| w >= u));
    assert!(unweighted.iter().zip(&weighted).any(|(u, w)| w > u));
}

#[test]
fn export_writes_a_file_that_passes_its_own_check() {
    let py = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("paper_reward_function.py");
    let out = reward_studio(&["export", "--preset", "paper", "--out", py.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&py).unwrap();
    assert!(text.starts_with("# Reward function for AWS DeepRacer."));
    assert!(text.contains("\ndef reward_function(params):\n"));
    let check = reward_studio(&["export", "--check", py.to_str().unwrap()]);
    let report = stdout(&check);
    assert!(check.status.success(), "{report}{}", stderr(&check));
    assert!(report.contains("passes every check"), "{report}");
    // With python3 present (it is wherever scripts/test.sh ran its set-up), the runtime tests
    // ran on all five validator inputs.
    if report.contains("no import at call time") {
        assert_eq!(report.matches(" input -> ").count(), 5, "{report}");
    }
}

#[test]
fn export_check_rejects_what_the_validator_rejects() {
    let py = scratch(
        "bad_reward.py",
        "import os\n# download the model\n\n\ndef reward_function(params):\n    return 1\n",
    );
    let check = reward_studio(&["export", "--check", py.to_str().unwrap()]);
    assert!(!check.status.success());
    let report = stdout(&check);
    assert!(report.contains("\"load\""), "{report}");
    assert!(report.contains("imports \"os\""), "{report}");
    if report.contains("no import at call time") || report.contains("input") {
        // CPython ran it: `return 1` is an int, not a float.
        assert!(report.contains("not a float"), "{report}");
    }
    // A design that is not valid is refused before anything is written.
    let design = scratch(
        "bad_export_design.json",
        r#"{"version": 1, "zigzag": {"factor": 2}}"#,
    );
    let out = reward_studio(&["export", "--design", design.to_str().unwrap(), "--out", "-"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("zigzag.factor = 2 is outside its range [0, 1]"));
}

#[test]
fn train_writes_a_policy_that_evaluate_drives_and_a_bad_policy_is_named() {
    let policy = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("policy.json");
    let out = reward_studio(&[
        "train",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--iterations",
        "6",
        "--seed",
        "3",
        "--out",
        policy.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The learning curve: a header and one line per iteration.
    let curve = stderr(&out);
    assert!(
        curve.lines().next().unwrap().contains("mean return"),
        "{curve}"
    );
    assert_eq!(curve.lines().count(), 7, "{curve}");
    let text = std::fs::read_to_string(&policy).unwrap();
    assert!(text.contains("\"format\": \"reward-studio-policy\""));
    let out = reward_studio(&[
        "evaluate",
        "--track",
        "reinvent_base",
        "--policy",
        policy.to_str().unwrap(),
        "--episodes",
        "4",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let lines: Vec<serde_json::Value> = stderr(&out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    assert!(
        lines
            .iter()
            .all(|l| l["metrics"]["status"] == "lap_complete"),
        "{lines:?}"
    );
    // A policy with a wrong shape: the error names the file and the field.
    let broken = scratch(
        "broken_policy.json",
        &text.replacen("\"bias\": [", "\"bias\": [0.5, ", 1),
    );
    let out = reward_studio(&[
        "evaluate",
        "--track",
        "reinvent_base",
        "--policy",
        broken.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("broken_policy.json: layers[0].bias has 3 entries"),
        "{err}"
    );
}

#[test]
fn experiment_prints_a_table_per_design_and_a_csv_row_per_run() {
    let csv = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("experiment.csv");
    let out = reward_studio(&[
        "experiment",
        "--track",
        "reinvent_base",
        "--designs",
        "paper,centerline",
        "--seeds",
        "2",
        "--iterations",
        "2",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let table = stdout(&out);
    let whole = section(&table, "Whole laps");
    assert_eq!(whole.len(), 3, "{table}");
    assert!(whole[0].contains("completion %") && whole[0].contains("xtrack m"));
    assert!(whole[1].starts_with("paper ") && whole[2].starts_with("centerline "));
    let segments = section(&table, "By segment");
    assert!(segments[0].contains("|Δsteer| ° curves") && segments[0].contains("straights"));
    // Every comparison of centerline with paper, one row per metric, with its interval.
    let diffs = section(&table, "Differences from paper");
    assert!(diffs.len() > 3, "{table}");
    assert!(diffs[1].starts_with("centerline − paper"), "{table}");
    // Every cell is "mean ± sd" (or "-" for a lap time without laps), never NaN.
    assert!(!table.contains("NaN") && !table.contains("inf"), "{table}");
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(rows.lines().count(), 1 + 4, "{rows}");
    assert!(rows.lines().nth(1).unwrap().starts_with("paper,0,"));
    assert!(
        rows.lines()
            .next()
            .unwrap()
            .contains("curves_mean_abs_steering_change_deg")
    );
    // The same seed gives the same row (training is deterministic), alone and with others.
    let csv_again = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("experiment_again.csv");
    let again = reward_studio(&[
        "experiment",
        "--track",
        "reinvent_base",
        "--designs",
        "paper",
        "--seeds",
        "1",
        "--iterations",
        "2",
        "--csv",
        csv_again.to_str().unwrap(),
    ]);
    assert!(again.status.success());
    let rows_again = std::fs::read_to_string(&csv_again).unwrap();
    assert_eq!(rows_again.lines().nth(1), rows.lines().nth(1));
    // An unknown design names itself.
    let bad = reward_studio(&[
        "experiment",
        "--track",
        "reinvent_base",
        "--designs",
        "nope",
        "--seeds",
        "1",
    ]);
    assert!(!bad.status.success());
    assert!(
        stderr(&bad).contains("nope: not a preset"),
        "{}",
        stderr(&bad)
    );
}

#[test]
fn experiment_resumes_from_the_runs_it_wrote() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("experiment_resume");
    let _ = std::fs::remove_dir_all(&dir);
    let run = |iterations: &str, resume: bool| {
        let mut args = vec![
            "experiment",
            "--track",
            "reinvent_base",
            "--designs",
            "paper,paper-unweighted",
            "--seeds",
            "2",
            "--iterations",
            iterations,
            "--out",
            dir.to_str().unwrap(),
        ];
        if resume {
            args.push("--resume");
        }
        let out = reward_studio(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        (stdout(&out), stderr(&out))
    };
    let (first, _) = run("2", false);
    let runs = std::fs::read_dir(dir.join("runs")).unwrap().count();
    assert_eq!(runs, 4);
    // Everything kept: the same report, no training.
    let (again, log) = run("2", true);
    assert_eq!(again, first);
    assert_eq!(log.matches(", kept]").count(), 4, "{log}");
    // One run lost: only it is trained again, to the same numbers.
    let lost = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::remove_file(lost).unwrap();
    let (resumed, log) = run("2", true);
    assert_eq!(resumed, first);
    assert_eq!(log.matches(", kept]").count(), 3, "{log}");
    // Other settings are other runs.
    let (_, log) = run("3", true);
    assert_eq!(log.matches(", kept]").count(), 0, "{log}");
    let bad = reward_studio(&[
        "experiment",
        "--track",
        "reinvent_base",
        "--designs",
        "paper",
        "--resume",
    ]);
    assert!(!bad.status.success());
    assert!(stderr(&bad).contains("--out"), "{}", stderr(&bad));
}

#[test]
fn two_shards_and_resume_give_one_machines_experiment_byte_for_byte() {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("experiment_shards");
    let _ = std::fs::remove_dir_all(&root);
    let run = |dir: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "experiment",
            "--track",
            "reinvent_base",
            "--designs",
            "paper,paper-unweighted",
            "--seeds",
            "3",
            "--iterations",
            "2",
            "--out",
            dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = reward_studio(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        (stdout(&out), stderr(&out))
    };
    let single = root.join("single");
    let (report, _) = run(&single, &[]);
    // Two machines: each trains its share (3 of the 6 runs) and writes no report.
    let mut shard_runs = Vec::new();
    for i in 0..2 {
        let dir = root.join(format!("shard{i}"));
        let shard = format!("{i}/2");
        let (said, log) = run(&dir, &["--shard", &shard]);
        assert!(said.contains("3 of the experiment's 6 runs"), "{said}");
        assert_eq!(log.matches(" seed ").count(), 3, "{log}");
        assert!(!dir.join("summary.txt").exists());
        for entry in std::fs::read_dir(dir.join("runs")).unwrap() {
            shard_runs.push(entry.unwrap().path());
        }
    }
    assert_eq!(
        shard_runs.len(),
        6,
        "the shards share the runs without overlap"
    );
    // Their union, resumed: every run kept, and every file as one machine wrote it.
    let merged = root.join("merged");
    std::fs::create_dir_all(merged.join("runs")).unwrap();
    for path in &shard_runs {
        std::fs::copy(path, merged.join("runs").join(path.file_name().unwrap())).unwrap();
    }
    let (resumed, log) = run(&merged, &["--resume"]);
    assert_eq!(log.matches(", kept]").count(), 6, "{log}");
    assert_eq!(resumed, report);
    let files = |dir: &std::path::Path| {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "runs")
            .collect();
        names.sort();
        names
    };
    let names = files(&single);
    assert!(names.contains(&"summary.txt".to_owned()), "{names:?}");
    assert!(
        names.contains(&"learning_curves.png".to_owned()),
        "{names:?}"
    );
    assert_eq!(files(&merged), names);
    for name in &names {
        assert!(
            std::fs::read(single.join(name)).unwrap() == std::fs::read(merged.join(name)).unwrap(),
            "{name} differs"
        );
    }
    for bad in ["2/2", "a/b", "1"] {
        let out = reward_studio(&[
            "experiment",
            "--track",
            "reinvent_base",
            "--designs",
            "paper",
            "--out",
            root.to_str().unwrap(),
            "--shard",
            bad,
        ]);
        assert!(!out.status.success(), "{bad}");
        assert!(stderr(&out).contains("--shard"), "{}", stderr(&out));
    }
}

/// The lines of a report's section: from the line after its title to the next blank line.
fn section<'a>(report: &'a str, title: &str) -> Vec<&'a str> {
    report
        .lines()
        .skip_while(|l| !l.starts_with(title))
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect()
}

#[test]
fn experiment_sweeps_a_knob_on_every_core_with_the_same_results_and_writes_its_figures() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("experiment_sweep");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // A design file named inside: the tables use its name, not its path.
    let design = dir.join("mine.json");
    let mut mine = reward_studio::reward::presets::preset("paper-unweighted").unwrap();
    mine.name = "my unweighted design".to_owned();
    std::fs::write(&design, mine.to_json()).unwrap();
    let run = |threads: &str, out: &str| {
        let out = reward_studio(&[
            "experiment",
            "--track",
            "reinvent_base",
            "--designs",
            &format!("paper,{}", design.display()),
            "--sweep",
            "steering.k_per_deg=0.01,0.3",
            "--seeds",
            "2",
            "--iterations",
            "2",
            "--threads",
            threads,
            "--out",
            dir.join(out).to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        stdout(&out)
    };
    let one = run("1", "one");
    let two = run("2", "two");
    let whole = section(&one, "Whole laps");
    let names: Vec<&str> = whole[1..]
        .iter()
        .map(|l| l.split("  ").next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "paper k_per_deg=0.01",
            "paper k_per_deg=0.3",
            "my unweighted design k_per_deg=0.01",
            "my unweighted design k_per_deg=0.3",
        ]
    );
    // Aligned: every row of a table as long as its header.
    let width = whole[0].chars().count();
    assert!(whole.iter().all(|l| l.chars().count() <= width), "{one}");
    assert!(!one.contains("mine.json"), "{one}");
    let read = |sub: &str, file: &str| std::fs::read(dir.join(sub).join(file)).unwrap();
    // Deterministic whatever the thread count.
    assert_eq!(one, two);
    for file in [
        "runs.csv",
        "differences.csv",
        "learning_curves_by_run.csv",
        "summary.txt",
    ] {
        assert_eq!(read("one", file), read("two", file), "{file}");
    }
    assert_eq!(String::from_utf8(read("one", "summary.txt")).unwrap(), one);
    let runs = String::from_utf8(read("one", "runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 4 * 2, "{runs}");
    let curves = String::from_utf8(read("one", "learning_curves_by_run.csv")).unwrap();
    assert_eq!(curves.lines().count(), 1 + 4 * 2 * 2, "{curves}");
    let diffs = String::from_utf8(read("one", "differences.csv")).unwrap();
    assert!(diffs.lines().any(|l| {
        l.starts_with("my unweighted design k_per_deg=0.3 − paper k_per_deg=0.3,curves_mean_abs")
    }));
    for png in ["learning_curves.png", "steering_against_knob.png"] {
        let bytes = read("one", png);
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
        assert!(bytes.len() > 10_000, "{png}: {} bytes", bytes.len());
    }
    let points = String::from_utf8(read("one", "steering_against_knob.csv")).unwrap();
    assert!(points.contains("my unweighted design,0.3,"), "{points}");
    // A knob that does not exist, or a value outside its range, is named.
    for (sweep, says) in [
        (
            "steering.k=1",
            "no knob \"steering.k\"; did you mean steering.weight, steering.k_per_deg",
        ),
        ("steering.k_per_deg=20", "outside its range 0–10 1/deg"),
    ] {
        let bad = reward_studio(&[
            "experiment",
            "--track",
            "reinvent_base",
            "--designs",
            "paper",
            "--sweep",
            sweep,
        ]);
        assert!(!bad.status.success());
        assert!(stderr(&bad).contains(says), "{}", stderr(&bad));
    }
}

#[test]
fn train_with_ppo_reads_deepracers_hyperparameters_and_names_bad_ones() {
    let policy = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ppo_policy.json");
    let hyperparameters = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/drfc-hyperparameters.json"
    );
    let base = [
        "train",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--algo",
        "ppo",
        "--max-steps",
        "60",
        "--iterations",
        "2",
        "--out",
        policy.to_str().unwrap(),
    ];
    let with = |extra: &[&str]| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        reward_studio(&args)
    };
    let out = with(&[
        "--hyperparameters",
        hyperparameters,
        "--num-episodes-between-training",
        "3",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let curve = stderr(&out);
    assert!(curve.starts_with("PPO"), "{curve}");
    assert_eq!(curve.lines().count(), 3, "{curve}");
    let trained = reward_studio::policy::Policy::from_json(
        "ppo_policy.json",
        &std::fs::read_to_string(&policy).unwrap(),
    )
    .unwrap();
    // PPO's default network: one hidden layer of 32.
    assert_eq!(trained.layers.len(), 2);
    assert_eq!(trained.layers[0].weights.len(), 32);

    let out = with(&["--lr", "0.5"]);
    fails_saying(&out, "PPO hyperparameters: lr 0.5 is outside (0, 0.01]");
    let bad = scratch("hyperparameters.json", r#"{"batch_size": 4}"#);
    let out = with(&["--hyperparameters", bad.to_str().unwrap()]);
    fails_saying(&out, "hyperparameters.json: batch_size 4 is outside 8–512");
    let out = reward_studio(&[
        "train",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--lr",
        "0.001",
        "--out",
        policy.to_str().unwrap(),
    ]);
    fails_saying(&out, "need --algo ppo");
}

#[test]
fn draw_writes_a_track_that_simulate_and_train_use_and_bad_points_are_named() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let npy = dir.join("drawn_cli.npy");
    let json = dir.join("drawn_cli.json");
    let points = ["0,0", "8,0", "10,4,1.1", "7,6", "4,4.5", "1,6"];
    for out in [&npy, &json] {
        let mut args = vec!["draw"];
        for p in &points {
            args.extend(["--point", p]);
        }
        args.extend(["--name", "Kidney", "--out", out.to_str().unwrap()]);
        let run = reward_studio(&args);
        assert!(run.status.success(), "{}", stderr(&run));
        assert!(
            stdout(&run).contains("counter-clockwise, 0 warning(s)"),
            "{}",
            stdout(&run)
        );
    }
    // Both files are the same track, and the app's loader reads them back identically.
    let from_npy =
        reward_studio::track::file::load("a.npy", &std::fs::read(&npy).unwrap()).unwrap();
    let from_json =
        reward_studio::track::file::load("a.json", &std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(from_npy.track, from_json.track);
    assert_eq!(from_json.name, "Kidney");
    // The drawn track is usable where a built-in one is: simulate laps it, train learns on it.
    let sim = reward_studio(&[
        "simulate",
        "--track",
        npy.to_str().unwrap(),
        "--preset",
        "paper",
        "--out",
        dir.join("drawn_sim.jsonl").to_str().unwrap(),
    ]);
    assert!(sim.status.success(), "{}", stderr(&sim));
    assert!(stderr(&sim).contains("lap complete"), "{}", stderr(&sim));
    let train = reward_studio(&[
        "train",
        "--track",
        json.to_str().unwrap(),
        "--preset",
        "paper",
        "--iterations",
        "2",
        "--out",
        dir.join("drawn_policy.json").to_str().unwrap(),
    ]);
    assert!(train.status.success(), "{}", stderr(&train));
    // A tight turn at speed is flagged; a malformed point is named.
    let tight = reward_studio(&[
        "draw",
        "--point",
        "0,0",
        "--point",
        "1,0",
        "--point",
        "1,1",
        "--point",
        "0,1",
        "--speed",
        "4",
        "--out",
        dir.join("tight.npy").to_str().unwrap(),
    ]);
    assert!(tight.status.success());
    assert!(
        stderr(&tight).contains("at 4.0 m/s the car turns no tighter than"),
        "{}",
        stderr(&tight)
    );
    let bad = reward_studio(&[
        "draw", "--point", "0,0", "--point", "1;0", "--point", "1,1", "--out", "x.npy",
    ]);
    assert!(!bad.status.success());
    assert!(
        stderr(&bad).contains("--point \"1;0\": expected X,Y or X,Y,WIDTH"),
        "{}",
        stderr(&bad)
    );
}

/// `raceline --track reinvent_base` with `extra` flags, at `--spacing 0.3` unless they set one
/// (coarse: the test profile is unoptimised).
fn raceline(extra: &[&str]) -> Output {
    let mut args = vec!["raceline", "--track", "reinvent_base"];
    if !extra.contains(&"--spacing") {
        args.extend(["--spacing", "0.3"]);
    }
    args.extend_from_slice(extra);
    reward_studio(&args)
}

/// A `model_metadata.json` with a continuous action space of speeds `low`–`high`, ±30°.
fn continuous_metadata(name: &str, low: f64, high: f64) -> PathBuf {
    scratch(
        name,
        &format!(
            r#"{{"action_space": {{"speed": {{"low": {low}, "high": {high}}},
            "steering_angle": {{"low": -30, "high": 30}}}},
            "action_space_type": "continuous", "version": "5"}}"#
        ),
    )
}

#[test]
fn raceline_compare_prints_every_methods_lap_and_keeps_the_fastest() {
    let out = raceline(&["--compare"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let row = text
        .lines()
        .find(|l| l.starts_with("| reinvent_base |"))
        .unwrap_or_else(|| panic!("no row in {text}"));
    // | track | centre | K1999 | curvature–length | kept (which) | kept / K1999 | kept / centre |
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let secs = |cell: &str| -> f64 { cell.split(' ').next().unwrap().parse().unwrap() };
    let (centre, k1999, family, kept) = (
        secs(cells[2]),
        secs(cells[3]),
        secs(cells[4]),
        secs(cells[5]),
    );
    assert_eq!(kept, k1999.min(family), "{row}");
    assert!(kept < centre, "{row}");
    let which = if kept == k1999 {
        "(K1999)"
    } else {
        "(curvature–length)"
    };
    assert!(cells[5].ends_with(which), "{row}");
    let ratio: f64 = cells[6].parse().unwrap();
    assert!((ratio - kept / k1999).abs() < 1e-3, "{row}");
    assert!(text.contains("kept / K1999 over 1 tracks: "), "{text}");
    // The line itself is not written beside a comparison.
    let both = raceline(&["--compare", "--out", "x.json"]);
    assert!(!both.status.success());
}

#[test]
fn raceline_writes_json_npy_and_csv_and_prints_the_lap() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let json_path = dir.join("line.json");
    let out = raceline(&["--out", json_path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for label in ["length ", "estimated lap ", "speed command ", "written "] {
        assert!(text.contains(label), "{label} missing from {text}");
    }
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(file["format"], "reward-studio-raceline");
    assert_eq!(file["version"], 1);
    assert_eq!(file["track"], "reinvent_base");
    let points = file["points"].as_array().unwrap();
    let speeds = file["speed_mps"].as_array().unwrap();
    assert_eq!(points.len(), speeds.len());
    assert_eq!(points[0], points[points.len() - 1], "the loop closes");
    let track = reward_studio::track::catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap();
    for p in points {
        let p = glam::DVec2::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        assert!(track.road_contains(p), "{p}");
    }
    let (lap, centre) = (
        file["lap_time_s"].as_f64().unwrap(),
        file["centre_lap_time_s"].as_f64().unwrap(),
    );
    assert!(lap < centre, "{lap} vs {centre}");
    // The printed numbers are the file's.
    assert!(text.contains(&format!("{lap:.2} s flying")), "{text}");
    let speed = |v: &serde_json::Value| v.as_f64().unwrap();
    let slowest = speeds.iter().map(speed).fold(f64::INFINITY, f64::min);
    let fastest = speeds.iter().map(speed).fold(0.0, f64::max);
    assert!(
        text.contains(&format!("{slowest:.2}–{fastest:.2} m/s")),
        "{text}"
    );
    assert!(fastest <= 4.0 && slowest > 0.1);

    let npy_path = dir.join("line.npy");
    let csv_path = dir.join("line.csv");
    for path in [&npy_path, &csv_path] {
        let out = raceline(&["--out", path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let matrix =
        reward_studio::util::npy::read_f64_matrix(&std::fs::read(&npy_path).unwrap()).unwrap();
    assert_eq!((matrix.rows, matrix.cols), (points.len(), 2));
    assert_eq!(matrix.row(1)[0], points[1][0].as_f64().unwrap());
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    assert_eq!(csv.lines().next(), Some("x_m,y_m,speed_mps"));
    assert_eq!(csv.lines().count(), points.len() + 1);
}

#[test]
fn raceline_takes_the_action_spaces_speeds_and_names_what_is_wrong() {
    // A continuous 0.5–1 m/s action space: the line cannot go faster than 1.018 m/s anywhere,
    // so its lap is about its length at that speed.
    let metadata = continuous_metadata("slow_metadata.json", 0.5, 1.0);
    let out = raceline(&[
        "--method",
        "min-curvature",
        "--action-space",
        metadata.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("minimum curvature"), "{text}");
    assert!(text.contains("–1.00 m/s"), "{text}");
    for (args, wanted) in [
        (vec!["--margin", "0.5"], "reinvent_base: no line fits: "),
        (
            vec!["--out", "line.txt"],
            "line.txt: write the line as .json, .npy or .csv",
        ),
        (
            vec!["--spacing", "2"],
            "spacing 2 m is outside [0.03, 0.5] m",
        ),
    ] {
        let out = raceline(&args);
        assert!(!out.status.success());
        assert!(stderr(&out).contains(wanted), "{}", stderr(&out));
    }
}

#[test]
fn action_space_from_the_raceline_writes_the_fitted_actions_and_checks_them() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("fitted_model_metadata.json");
    let fit = |extra: &[&str]| {
        let mut args = vec![
            "action-space",
            "--track",
            "reinvent_base",
            "--spacing",
            "0.3",
            "--from-raceline",
        ];
        args.extend_from_slice(extra);
        reward_studio(&args)
    };
    let out = fit(&["--actions", "9", "--out", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    let metadata = reward_studio::deepracer::action_space::ModelMetadata::from_json(
        "fitted",
        &std::fs::read_to_string(&path).unwrap(),
    )
    .unwrap();
    let reward_studio::deepracer::action_space::ActionSpace::Discrete { actions } =
        &metadata.action_space
    else {
        panic!("{:?}", metadata.action_space)
    };
    assert_eq!(actions.len(), 9);
    // The table lists the file's actions, in order, with shares of the steps adding to 100.
    let rows: Vec<Vec<&str>> = text
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|w| w.len() == 4 && w[0].parse::<usize>().is_ok())
        .collect();
    assert_eq!(rows.len(), 9, "{text}");
    let mut share_sum = 0.0;
    for (row, action) in rows.iter().zip(actions) {
        assert_eq!(row[1], format!("{:.1}°", action.steering_angle_deg));
        assert_eq!(row[2], format!("{:.2}", action.speed_mps));
        share_sum += row[3].trim_end_matches('%').parse::<f64>().unwrap();
    }
    assert!((share_sum - 100.0).abs() < 0.5, "{share_sum}");
    // The top speed straight ahead is one of them; the drive check laps.
    assert!(actions.iter().any(
        |a| a.steering_angle_deg == 0.0 && a.speed_mps == metadata.action_space.max_speed_mps()
    ));
    for label in ["driven lap ", "coverage ", "drive check ", "written "] {
        assert!(text.contains(label), "{label} missing from {text}");
    }
    assert!(text.contains("on the driven lap)"), "{text}");

    let out = fit(&["--continuous", "--out", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("coverage         100 % of the steps"),
        "{}",
        stdout(&out)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let metadata =
        reward_studio::deepracer::action_space::ModelMetadata::from_json("fitted", &text).unwrap();
    assert!(matches!(
        metadata.action_space,
        reward_studio::deepracer::action_space::ActionSpace::Continuous { .. }
    ));
    assert_eq!(metadata.action_space.validate(), Ok(()));

    fails_saying(
        &reward_studio(&["action-space", "--track", "reinvent_base"]),
        "say where the actions come from: --from-raceline",
    );
    fails_saying(
        &fit(&["--actions", "31"]),
        "reinvent_base: a discrete action space has 2–30 actions, not 31",
    );
}

#[test]
fn simulate_drives_the_racing_line_faster_than_pure_pursuit_on_the_centre_line() {
    let metadata = continuous_metadata("fast_metadata.json", 0.5, 4.0);
    let lap = |driver: &str| {
        let out = reward_studio(&[
            "simulate",
            "--preset",
            "paper",
            "--track",
            "reinvent_base",
            "--driver",
            driver,
            "--action-space",
            metadata.to_str().unwrap(),
            "--json",
            "--out",
            "/dev/null",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let summary = stderr(&out);
        let line = summary.lines().last().unwrap().to_owned();
        let value: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(
            value["metrics"]["status"], "lap_complete",
            "{driver}: {summary}"
        );
        (value["metrics"]["lap_time_secs"].as_f64().unwrap(), summary)
    };
    let (racing, summary) = lap("racing-line");
    let (centre, _) = lap("pure-pursuit");
    assert!(summary.starts_with("racing line: "), "{summary}");
    // 10.67 s against 11.47 s when this was written.
    assert!(racing < centre - 0.5, "{racing} vs {centre}");
    let out = reward_studio(&[
        "simulate",
        "--preset",
        "paper",
        "--track",
        "reinvent_base",
        "--driver",
        "racing",
    ]);
    assert!(
        stderr(&out).contains("use pure-pursuit, greedy, racing-line, replay:LOG or policy:FILE")
    );
}

#[test]
fn a_racing_line_design_exports_the_tracks_line_or_a_given_one() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    // Without a track the line is unknown: the error says what to give.
    let out = reward_studio(&["export", "--preset", "raceline", "--out", "-"]);
    fails_saying(&out, "give --track T or --raceline FILE");
    // With one: the line's points, in mm, are the `raceline` command's for the same action
    // space (the line depends on the speeds the car may use).
    let space = scratch(
        "fast_space.json",
        r#"{"action_space": {"speed": {"low": 0.5, "high": 4.0},
            "steering_angle": {"low": -30.0, "high": 30.0}}, "action_space_type": "continuous"}"#,
    );
    let space = space.to_str().unwrap();
    let line_json = dir.join("reinvent_line.json");
    let out = reward_studio(&[
        "raceline",
        "--track",
        "reinvent_base",
        "--action-space",
        space,
        "--out",
        line_json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let line: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&line_json).unwrap()).unwrap();
    let points = line["points"].as_array().unwrap();
    let out = reward_studio(&[
        "export",
        "--preset",
        "raceline",
        "--track",
        "reinvent_base",
        "--action-space",
        space,
        "--out",
        "-",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    assert!(
        text.contains("# Racing line of reinvent_base: "),
        "{}",
        &text[..300]
    );
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| l.starts_with("    (") && l.ends_with("),"))
        .map(|l| {
            l.trim_matches(|c| " (),".contains(c))
                .split(", ")
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(
        rows.len(),
        points.len() - 1,
        "the closing copy is not repeated"
    );
    for (row, point) in rows.iter().zip(points) {
        for k in 0..2 {
            let p = point[k].as_f64().unwrap();
            assert!((row[k] - p).abs() <= 0.0005 + 1e-12, "{row:?} vs {point}");
        }
    }
    // The same line given as a file embeds the same points; its speeds are the file's.
    let out = reward_studio(&[
        "export",
        "--preset",
        "raceline",
        "--raceline",
        line_json.to_str().unwrap(),
        "--out",
        "-",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let from_file = stdout(&out);
    assert!(
        from_file.contains("# Racing line of "),
        "{}",
        &from_file[..300]
    );
    let points_of = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| l.starts_with("    ("))
            .map(|l| l.rsplit_once(", ").unwrap().0.to_owned())
            .collect()
    };
    assert_eq!(points_of(&from_file), points_of(&text));
    // A line file that is not one: the error names it.
    let bad = scratch("not_a_line.txt", "hello");
    let out = reward_studio(&[
        "simulate",
        "--preset",
        "raceline",
        "--track",
        "reinvent_base",
        "--raceline",
        bad.to_str().unwrap(),
    ]);
    fails_saying(&out, "not_a_line.txt: not a racing line");
    // A margin no line fits: the reason, with the width.
    let tight = scratch(
        "tight.json",
        r#"{"version": 2, "line": {"margin_m": 0.5}, "line_distance": {"enabled": true}}"#,
    );
    let out = reward_studio(&[
        "simulate",
        "--design",
        tight.to_str().unwrap(),
        "--track",
        "reinvent_base",
    ]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("none fits") && err.contains("too narrow"),
        "{err}"
    );
}

/// The JSON lines of `simulate` on re:Invent 2018 paid by the paper's reward, with `extra`
/// flags, written to `file` in the test directory.
fn simulate_rows(file: &str, extra: &[&str]) -> Vec<serde_json::Value> {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(file);
    let mut args = vec!["simulate", "--track", "reinvent_base", "--preset", "paper"];
    args.extend_from_slice(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    let run = reward_studio(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn simulate_with_boxes_writes_the_object_keys_and_poses_and_ends_on_the_crash() {
    let rows = simulate_rows(
        "boxes.jsonl",
        &[
            "--race-type",
            "object-avoidance",
            "--obstacle-positions",
            "0.15,1;0.3,-1;0.45,1",
            "--no-object-planning",
        ],
    );
    let last = rows.last().unwrap();
    assert_eq!(last["status"], "crashed");
    assert_eq!(last["params"]["is_crashed"], true);
    assert!(
        rows[..rows.len() - 1]
            .iter()
            .all(|r| r["params"]["is_crashed"] == false)
    );
    let objects = last["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 3);
    // The poses are the boxes' as placed; objects_heading reports 0 for boxes all the same.
    for (i, object) in objects.iter().enumerate() {
        assert_eq!(object["x"], last["params"]["objects_location"][i][0]);
        assert_eq!(last["params"]["objects_heading"][i], 0.0);
    }
    assert_ne!(objects[1]["heading"], 0.0);
    assert_eq!(
        last["params"]["objects_left_of_center"],
        serde_json::json!([true, false, true])
    );
    // A lane of 1.0 stops the simulator's job: here it is an error naming the entry.
    let bad = reward_studio(&[
        "simulate",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--race-type",
        "object-avoidance",
        "--obstacle-positions",
        "0.15,1.0",
    ]);
    fails_saying(
        &bad,
        "--obstacle-positions: \"0.15,1.0\": the lane \"1.0\" is not an integer",
    );
}

#[test]
fn simulate_with_bots_writes_their_moving_poses_and_bot_mode_keys() {
    let rows = simulate_rows(
        "bots.jsonl",
        &[
            "--race-type",
            "head-to-bot",
            "--bots",
            "3",
            "--bot-speed",
            "0.3",
            "--lane-change",
            "--seed",
            "4",
        ],
    );
    assert!(rows.len() > 30);
    let at = |k: usize| &rows[k]["objects"];
    // Three bots, at 0.3 m/s; params report the speed and each bot's heading (bot mode).
    let objects = at(20).as_array().unwrap();
    assert_eq!(objects.len(), 3);
    for (i, o) in objects.iter().enumerate() {
        assert_eq!(o["kind"], "bot_car");
        assert_eq!(o["speed"], 0.3);
        assert_eq!(rows[20]["params"]["objects_speed"][i], 0.3);
        let heading = rows[20]["params"]["objects_heading"][i].as_f64().unwrap();
        assert!((heading - o["heading"].as_f64().unwrap()).abs() < 1e-12);
        assert_eq!(o["x"], rows[20]["params"]["objects_location"][i][0]);
    }
    // They move: 0.3 m/s of centre line is about 0.02 m a step.
    let dx = at(21)[0]["x"].as_f64().unwrap() - at(20)[0]["x"].as_f64().unwrap();
    let dy = at(21)[0]["y"].as_f64().unwrap() - at(20)[0]["y"].as_f64().unwrap();
    let step_m = dx.hypot(dy);
    assert!((0.005..0.04).contains(&step_m), "{step_m} m in a step");
    // Step 1 and step 2 see them at the reset (a step late, and they start on step 2).
    assert_eq!(at(0), at(1));
    assert_ne!(at(1), at(2));
    // A bad lane-change window is an error that names the flag.
    let bad = reward_studio(&[
        "simulate",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--race-type",
        "head-to-bot",
        "--lane-change-secs",
        "3",
    ]);
    fails_saying(&bad, "--lane-change-secs \"3\" is not LOWER,UPPER");
}

#[test]
fn race_prints_the_keys_a_target_reads_or_why_it_cannot() {
    let out = reward_studio(&[
        "race",
        "--for",
        "drfc",
        "--race-type",
        "object-avoidance",
        "--obstacle-positions",
        "0.15,1;0.3,-1;0.45,1",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for line in [
        "DR_RACE_TYPE=OBJECT_AVOIDANCE",
        "DR_OA_NUMBER_OF_OBSTACLES=3",
        "DR_OA_OBJECT_POSITIONS=\"0.15,1;0.3,-1;0.45,1\"",
        "DR_OA_MIN_DISTANCE_BETWEEN_OBSTACLES=2.0",
    ] {
        assert!(text.lines().any(|l| l == line), "{line} not in\n{text}");
    }
    let out = reward_studio(&["race", "--for", "droa", "--race-type", "head-to-bot"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("head-to-bot race needs DeepRacer for Cloud"));
    let out = reward_studio(&[
        "race",
        "--for",
        "droa",
        "--race-type",
        "object-avoidance",
        "--randomize-obstacles",
        "--obstacles",
        "4",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(
        json["objectAvoidanceConfig"],
        serde_json::json!({"numberOfObjects": 4})
    );
}

#[test]
fn audit_prints_the_behaviours_ranking_warnings_and_tau_as_json() {
    let out = reward_studio(&[
        "audit",
        "--track",
        "reinvent_base",
        "--preset",
        "centerline",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let behaviours = json["behaviours"].as_array().unwrap();
    assert!(behaviours.len() >= 10, "{behaviours:?}");
    for b in behaviours {
        for key in [
            "name",
            "return",
            "return_per_s",
            "discounted_return",
            "steps",
            "lapped",
            "lap_time_s",
        ] {
            assert!(b.get(key).is_some(), "{key} missing in {b}");
        }
    }
    assert_eq!(json["ranking"].as_array().unwrap().len(), behaviours.len());
    assert!(json["warnings"].is_array());
    assert!(json.get("fast_lap_tau").is_some());
    // Paid 1 a step near the centre, standing still at the start pays most.
    assert_eq!(json["ranking"][0], "standing still");
}

#[test]
fn audit_runs_on_every_preset_with_finite_figures() {
    for preset in reward_studio::reward::presets::PRESETS {
        let out = reward_studio(&[
            "audit",
            "--track",
            "reinvent_base",
            "--preset",
            preset.name,
            "--json",
        ]);
        assert!(out.status.success(), "{}: {}", preset.name, stderr(&out));
        let json: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        let behaviours = json["behaviours"].as_array().unwrap();
        assert!(behaviours.len() >= 10, "{}", preset.name);
        for b in behaviours {
            for key in [
                "return",
                "return_per_s",
                "return_per_m",
                "discounted_return",
            ] {
                assert!(
                    b[key].as_f64().is_some_and(f64::is_finite),
                    "{}: {b}",
                    preset.name
                );
            }
        }
    }
}
