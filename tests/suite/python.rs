//! Python rewards natively: a user's `reward_function.py` run by the system's python3 as a
//! DeepRacer worker runs it — the community files of `../shared/rewards`, every preset's own
//! export read back as Python, module state, and each way a reward can fail a job.
#![cfg(not(target_arch = "wasm32"))]

use std::path::PathBuf;
use std::process::{Command, Output};
use std::rc::Rc;

use reward_studio::drivers::PurePursuit;
use reward_studio::export::{ExportLine, export_python_with_line};
use reward_studio::policy::{Policy, PolicyDriver};
use reward_studio::python::native::{PythonOptions, PythonProgram};
use reward_studio::reward::DesignOnTrack;
use reward_studio::reward::{FailureKind, PythonSource, RewardProgram, presets};
use reward_studio::sim::{Episode, Simulator, Status};
use reward_studio::track::catalog;

use crate::cross_target::POLICY_JSON;

fn shared(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(path)
}

fn program(name: &str, code: &str) -> Result<PythonProgram, reward_studio::reward::RewardFailure> {
    PythonProgram::load(PythonSource::new(name, code), &PythonOptions::default())
}

fn rewards_of(episode: &Episode) -> Vec<f64> {
    episode
        .steps
        .iter()
        .filter_map(|s| s.reward.as_ref().map(|b| b.total))
        .collect()
}

#[test]
fn module_globals_live_for_a_run_and_a_new_run_starts_afresh() {
    let counter = program(
        "counter.py",
        "calls = 0\n\n\ndef reward_function(params):\n    global calls\n    calls += 1\n    return calls\n",
    )
    .unwrap();
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.max_steps = 20;
    let mut run = counter.start().unwrap();
    let episodes = sim.run_episodes(&mut PurePursuit::default(), run.as_mut(), 0.0, 0.05, 2);
    // Steps 2…20 of each episode are called: 19 calls, counted on across the episodes; an int
    // result is float()-ed, as DeepRacer does.
    let counted: Vec<f64> = episodes.iter().flat_map(rewards_of).collect();
    assert_eq!(counted, (1..=38).map(f64::from).collect::<Vec<_>>());
    let mut fresh = counter.start().unwrap();
    let again = sim.run_episode(&mut PurePursuit::default(), fresh.as_mut(), 0.0);
    assert_eq!(rewards_of(&again)[..3], [1.0, 2.0, 3.0]);
    // The first run's module was not touched by the second.
    let next = sim.run_episode(&mut PurePursuit::default(), run.as_mut(), 0.0);
    assert_eq!(rewards_of(&next)[0], 39.0);
}

#[test]
fn every_preset_exported_and_read_back_as_python_pays_what_the_design_pays() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let policy = Policy::from_json("reinvent_paper_policy.json", POLICY_JSON).unwrap();
    let sim = Simulator::new(&track);
    let limits = reward_studio::drivers::racing_line::limits_of(&sim);
    for preset in presets::PRESETS {
        let design = presets::preset(preset.name).unwrap();
        let bound = DesignOnTrack::new(design.clone(), &track, &limits).unwrap();
        let line = bound.line.as_deref().map(|table| ExportLine {
            table,
            track: "reinvent_base",
        });
        assert_eq!(line.is_some(), preset.name == "raceline");
        let code = export_python_with_line(&design, line).unwrap();
        let python = program(&format!("{}.py", preset.name), &code).unwrap();
        for (driver, label) in [
            (
                Box::new(PurePursuit::default()) as Box<dyn reward_studio::sim::Driver>,
                "pure pursuit",
            ),
            (
                Box::new(PolicyDriver::new(&policy, &track)),
                "trained policy",
            ),
        ] {
            let mut driver = driver;
            let ours = sim.run_episode(driver.as_mut(), &mut bound.engine(), 0.0);
            let mut run = python.start().unwrap();
            let theirs = sim.run_episode(driver.as_mut(), run.as_mut(), 0.0);
            assert_eq!(ours.status, Status::LapComplete, "{} {label}", preset.name);
            assert_eq!(theirs.status, ours.status, "{} {label}", preset.name);
            let (a, b) = (rewards_of(&ours), rewards_of(&theirs));
            assert_eq!(a.len(), b.len());
            let worst = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs() / x.abs().max(1.0))
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-9,
                "{} {label}: differs by {worst:e}",
                preset.name
            );
        }
    }
}

#[test]
fn each_way_a_reward_fails_stops_the_run_at_that_step_with_its_reason() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let cases = [
        (
            "raises.py",
            "def reward_function(params):\n    if params['steps'] >= 9:\n        return 1.0 / 0\n    return 1.0\n",
            FailureKind::Raised,
            Some(3),
            "ZeroDivisionError: float division by zero",
        ),
        (
            "nan.py",
            "def reward_function(params):\n    return float('nan') if params['steps'] >= 9 else 1.0\n",
            FailureKind::NotFinite,
            None,
            "reward_function returned nan",
        ),
        (
            "inf.py",
            "def reward_function(params):\n    return -1e400 if params['steps'] >= 9 else 1.0\n",
            FailureKind::NotFinite,
            None,
            "reward_function returned -inf",
        ),
        (
            "none.py",
            "def reward_function(params):\n    if params['steps'] >= 9:\n        return None\n    return True\n",
            FailureKind::NotANumber,
            None,
            "reward_function returned None, which float() refuses",
        ),
        (
            "large.py",
            "def reward_function(params):\n    return 100001 if params['steps'] >= 9 else 1e5\n",
            FailureKind::OutOfRange,
            None,
            "reward_function returned 100001.0, beyond +-1e5",
        ),
    ];
    for (name, code, kind, line, message) in cases {
        let python = program(name, code).unwrap();
        let mut run = python.start().unwrap();
        let episode = sim.run_episode(&mut PurePursuit::default(), run.as_mut(), 0.0);
        assert_eq!(episode.status, Status::RewardError, "{name}");
        let failure = episode.failure.as_ref().unwrap();
        assert_eq!(failure.kind, kind, "{name}");
        assert_eq!(failure.line, line, "{name}");
        assert!(
            failure.message.starts_with(message),
            "{name}: {}",
            failure.message
        );
        // The failed call is the last step, with its params; the steps before were paid.
        assert_eq!(failure.steps(), Some(9.0), "{name}");
        let last = episode.steps.last().unwrap();
        assert_eq!(last.status, Status::RewardError);
        assert_eq!(last.params.steps, 9.0);
        assert!(last.reward.is_none());
        assert_eq!(rewards_of(&episode).len(), 7, "{name}: steps 2…8 paid");
    }
    let raised = program("raises.py", cases[0].1).unwrap();
    let failure = sim
        .run_episode(
            &mut PurePursuit::default(),
            raised.start().unwrap().as_mut(),
            0.0,
        )
        .failure
        .unwrap();
    assert!(
        failure
            .traceback
            .contains("File \"raises.py\", line 3, in reward_function")
    );
    assert!(
        !failure.traceback.contains("reward-studio worker"),
        "{}",
        failure.traceback
    );
}

#[test]
fn a_file_that_does_not_load_says_why_and_where() {
    let syntax = program("syntax.py", "def reward_function(params)\n    return 1.0\n")
        .err()
        .unwrap();
    assert_eq!(syntax.kind, FailureKind::Load);
    assert_eq!(syntax.line, Some(1));
    assert!(
        syntax.message.starts_with("SyntaxError"),
        "{}",
        syntax.message
    );
    let missing = program("nothing.py", "x = 1\n").err().unwrap();
    assert_eq!(
        missing.message,
        "nothing.py defines no reward_function(params)"
    );
    let import = program("imports.py", "import no_such_module_here\n")
        .err()
        .unwrap();
    assert_eq!(import.kind, FailureKind::Load);
    assert!(
        import.message.starts_with("ModuleNotFoundError"),
        "{}",
        import.message
    );
    let nowhere = PythonProgram::load(
        PythonSource::new("a.py", "def reward_function(params):\n    return 1.0\n"),
        &PythonOptions {
            interpreter: Some("/no/such/python3".into()),
            ..PythonOptions::default()
        },
    )
    .err()
    .unwrap();
    assert_eq!(nowhere.kind, FailureKind::Runtime);
    assert!(nowhere.message.contains("could not start /no/such/python3"));
}

#[test]
fn a_reward_that_never_returns_is_stopped_at_the_time_limit() {
    let options = PythonOptions {
        time_limit_secs: 0.3,
        ..PythonOptions::default()
    };
    let python = PythonProgram::load(
        PythonSource::new(
            "hang.py",
            "def reward_function(params):\n    while True:\n        pass\n",
        ),
        &options,
    )
    .unwrap();
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let started = std::time::Instant::now();
    let mut run = python.start().unwrap();
    let episode =
        Simulator::new(&track).run_episode(&mut PurePursuit::default(), run.as_mut(), 0.0);
    assert_eq!(episode.failure.unwrap().kind, FailureKind::TimedOut);
    // Stopped at all: never returning is the failure (the time is the machine's).
    assert!(started.elapsed().as_secs_f64() < 60.0);
    // The worker goes on serving: a new run of a good file in it works.
    let fine: Rc<dyn RewardProgram> = Rc::new(
        PythonProgram::load(
            PythonSource::new("fine.py", "def reward_function(params):\n    return 0.5\n"),
            &options,
        )
        .unwrap(),
    );
    assert_eq!(
        fine.start()
            .unwrap()
            .call(&episode.steps[1].params)
            .unwrap()
            .total,
        0.5
    );
}

/// The calls of one pure-pursuit lap of re:Invent 2018, recorded (3000 of them, repeated).
fn three_thousand_calls() -> Vec<reward_studio::deepracer::params::Params> {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut recorder = reward_studio::reward::host::Recorder::default();
    Simulator::new(&track).run_episode(&mut PurePursuit::default(), &mut recorder, 0.0);
    recorder.params.iter().cycle().take(3000).cloned().collect()
}

/// Runs `code`'s reward over 3000 calls in one batch: the failure and how long it took.
fn stopped_batch(
    code: &str,
    options: &PythonOptions,
) -> (reward_studio::reward::RewardFailure, f64) {
    let python = PythonProgram::load(PythonSource::new("stubborn.py", code), options).unwrap();
    let calls = three_thousand_calls();
    let params: Vec<_> = calls.iter().collect();
    let mut run = python.start_run().unwrap();
    let started = std::time::Instant::now();
    let (rewards, failure) = run.totals(&params);
    let secs = started.elapsed().as_secs_f64();
    assert!(rewards.len() < 10, "{} calls answered", rewards.len());
    // The program goes on: its next run gets a fresh python3.
    drop(run);
    assert!(python.start_run().is_ok());
    (failure.expect("stopped"), secs)
}

/// The parent's deadlines hold whatever the reward does with its alarm: it cancels it, it
/// swallows the timeout, or each call stays under the call limit and the batch goes on.
#[test]
fn a_reward_that_fights_its_alarm_is_stopped_at_the_parents_deadline() {
    let options = PythonOptions {
        time_limit_secs: 0.5,
        ..PythonOptions::default()
    };
    let disarms = "import signal\n\n\ndef reward_function(params):\n    \
                   signal.setitimer(signal.ITIMER_REAL, 0)\n    \
                   signal.signal(signal.SIGALRM, signal.SIG_IGN)\n    while True:\n        pass\n";
    let (failure, secs) = stopped_batch(disarms, &options);
    assert_eq!(failure.kind, FailureKind::TimedOut, "{failure}");
    assert!(
        failure.message.contains("did not stop at its alarm"),
        "{failure}"
    );
    // 0.5 s and the 1 s slack; not before it, and at all (never is the failure; how long
    // after is the machine's).
    eprintln!("a reward that disarms its alarm: stopped after {secs:.2} s");
    assert!((1.4..60.0).contains(&secs), "{secs} s");
    let swallows = "def reward_function(params):\n    while True:\n        try:\n            \
                    while True:\n                pass\n        except BaseException:\n            \
                    pass\n";
    let (failure, secs) = stopped_batch(swallows, &options);
    assert_eq!(failure.kind, FailureKind::TimedOut, "{failure}");
    eprintln!("a reward that swallows its timeout: stopped after {secs:.2} s");
    assert!((1.4..60.0).contains(&secs), "{secs} s");
    // 1.9 s a call, under the default 2 s limit: the batch's deadline stops it, here 3 s and
    // 1 ms a call (6 s for 3000 calls; the default, 5 s and 20 ms a call, is 65 s).
    let slow =
        "import time\n\n\ndef reward_function(params):\n    time.sleep(1.9)\n    return 1.0\n";
    let options = PythonOptions {
        batch_base_secs: 3.0,
        batch_secs_per_call: 0.001,
        ..PythonOptions::default()
    };
    let (failure, secs) = stopped_batch(slow, &options);
    assert_eq!(failure.kind, FailureKind::TimedOut, "{failure}");
    assert!(
        failure.message.contains("3000 calls ran past their 6 s"),
        "{failure}"
    );
    // Without the batch's deadline it would run 95 minutes.
    eprintln!("3000 calls of 1.9 s: stopped after {secs:.2} s");
    assert!((5.9..60.0).contains(&secs), "{secs} s");
}

/// Killing the worker at a deadline kills what its reward started too (its process group).
#[cfg(target_os = "linux")]
#[test]
fn a_stopped_worker_takes_what_it_started_with_it() {
    let pid_file = std::env::temp_dir().join(format!("reward-studio-child-{}", std::process::id()));
    let code = format!(
        "import signal\nimport subprocess\n\n\ndef reward_function(params):\n    \
         child = subprocess.Popen(['sleep', '600'])\n    \
         open({:?}, 'w').write(str(child.pid))\n    \
         signal.setitimer(signal.ITIMER_REAL, 0)\n    while True:\n        pass\n",
        pid_file.to_str().unwrap()
    );
    let options = PythonOptions {
        time_limit_secs: 0.3,
        ..PythonOptions::default()
    };
    let (failure, _) = stopped_batch(&code, &options);
    assert_eq!(failure.kind, FailureKind::TimedOut);
    let pid = std::fs::read_to_string(&pid_file).unwrap();
    let _ = std::fs::remove_file(&pid_file);
    // Gone, or a zombie nobody reaps in a container: not sleeping on.
    std::thread::sleep(std::time::Duration::from_millis(200));
    let state = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let state = state
        .rsplit(')')
        .next()
        .unwrap_or("")
        .trim_start()
        .chars()
        .next();
    assert!(
        matches!(state, None | Some('Z')),
        "sleep {pid} is {state:?}"
    );
}

/// The worker sees none of our environment but the locale and the paths, runs isolated, and
/// works in a scratch folder that is also its home.
#[test]
fn the_worker_runs_isolated_in_a_scratch_folder_without_our_environment() {
    assert!(
        std::env::var_os("CARGO_MANIFEST_DIR").is_some(),
        "cargo sets it for tests"
    );
    let code = format!(
        "import os\nimport sys\n\n\ndef reward_function(params):\n    problems = []\n    \
         if 'CARGO_MANIFEST_DIR' in os.environ or 'CARGO' in os.environ:\n        \
         problems.append('our environment')\n    \
         if not sys.flags.isolated:\n        problems.append('not isolated')\n    \
         if os.getcwd() != os.environ.get('HOME'):\n        problems.append('home is not cwd')\n    \
         if os.getcwd().startswith({:?}):\n        problems.append('in our folder')\n    \
         if 'reward-studio-python-' not in os.getcwd():\n        problems.append(os.getcwd())\n    \
         if problems:\n        raise ValueError(problems)\n    return 1.0\n",
        env!("CARGO_MANIFEST_DIR")
    );
    let python = program("where.py", &code).unwrap();
    let params = three_thousand_calls();
    let mut run = python.start_run().unwrap();
    let (rewards, failure) = run.totals(&[&params[0]]);
    assert!(failure.is_none(), "{}", failure.unwrap().message);
    assert_eq!(rewards, [1.0]);
}

#[test]
fn cem_learns_a_lap_from_a_python_reward() {
    use reward_studio::train::{TrainSettings, Trainer};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let code = std::fs::read_to_string(shared("rewards/drfc-default.py")).unwrap();
    let python: Rc<dyn RewardProgram> = Rc::new(program("drfc-default.py", &code).unwrap());
    let sim = Simulator::new(&track);
    let mut trainer = Trainer::new(&sim, python, TrainSettings::default());
    // Stops at the first iteration with a lap (drfc-default.py laps in the second or third).
    let lapped = (0..6).any(|_| trainer.iterate(&sim).unwrap().laps >= 1);
    assert!(lapped, "no lap in 6 iterations");
}

fn reward_studio(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reward-studio"))
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn score_and_simulate_exit_non_zero_at_a_failing_call_after_the_rows_before_it() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let file = dir.join("fails_at_40.py");
    std::fs::write(
        &file,
        "def reward_function(params):\n    if params['steps'] >= 40:\n        raise ValueError('too far')\n    return 1.0\n",
    )
    .unwrap();
    let file = file.to_str().unwrap();
    let trace = dir.join("fails_at_40.jsonl");
    let out = reward_studio(&[
        "simulate",
        "--track",
        "reinvent_base",
        "--python",
        file,
        "--out",
        trace.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "raised an exception at line 3 on the call with steps = 40: ValueError: too far"
        ),
        "{err}"
    );
    assert!(
        err.contains("params of that call: {\"all_wheels_on_track\""),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&trace).unwrap().lines().count(), 39);

    let log = shared("logs/console-evaluation-simtrace-0-iteration.csv");
    let out = reward_studio(&[
        "score",
        "--track",
        "reinvent_base",
        "--python",
        file,
        "--log",
        log.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line "), "{err}");
    assert!(err.contains("(episode 0, steps 40)"), "{err}");
    // Rows 1…39 of episode 0 (steps 1…39) were written before it.
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 39);
}

#[test]
fn the_class_based_community_reward_keeps_its_object_between_calls() {
    // deepracer-analysis's sample keeps a `Reward` object at module level; wrapped so that each
    // call returns what the object remembered from the call before it.
    let mut code = std::fs::read_to_string(shared("rewards/deepracer-analysis-sample.py")).unwrap();
    code.push_str(
        "\n\n_sample = reward_function\n\n\ndef reward_function(params):\n    before = reward_object.previous_steps\n    _sample(params)\n    return -1.0 if before is None else before\n",
    );
    let python = program("deepracer-analysis-sample.py", &code).unwrap();
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.max_steps = 12;
    let mut run = python.start().unwrap();
    let episodes = sim.run_episodes(&mut PurePursuit::default(), run.as_mut(), 0.0, 0.05, 2);
    let remembered: Vec<f64> = episodes.iter().flat_map(rewards_of).collect();
    // Nothing before the first call; then the previous call's steps, across the episode
    // boundary too (the second episode's first call remembers the first's last, 12).
    let mut expected = vec![-1.0];
    expected.extend((2..12).map(f64::from));
    expected.extend([12.0]);
    expected.extend((2..12).map(f64::from));
    assert_eq!(remembered, expected);
}

#[test]
fn fix_makes_the_community_files_pass_flake8_names_what_it_cannot_and_keeps_what_they_pay() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let mut fixed_files = Vec::new();
    for (file, fixable) in [
        ("akielbowicz-RatesModel-K1.py", true),
        ("akielbowicz-RatesModel-L1.py", true),
        ("deepracer-utils-sample.py", true),
        ("drfc-default.py", true),
        ("deepracer-analysis-sample.py", false),
        ("drfc-debug.py", false),
    ] {
        let original = shared(&format!("rewards/{file}"));
        let fixed = dir.join(format!("fixed-{file}"));
        let out = reward_studio(&[
            "fix",
            original.to_str().unwrap(),
            "--out",
            fixed.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.success(), fixable, "{file}: {stdout}");
        if !fixable {
            // Both import `time` and use it: the validator's allow-list refuses it, and no
            // tool can take it out without changing what the file does.
            assert!(stdout.contains("not fixed automatically: line"), "{stdout}");
            assert!(stdout.contains("imports \"time\""), "{stdout}");
        }
        // The fixed file pays what the original pays, call for call.
        let lap = |path: &std::path::Path| {
            let trace = dir.join("lap.jsonl");
            let run = reward_studio(&[
                "simulate",
                "--track",
                "reinvent_base",
                "--python",
                path.to_str().unwrap(),
                "--out",
                trace.to_str().unwrap(),
            ]);
            assert!(
                run.status.success(),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
            std::fs::read_to_string(&trace)
                .unwrap()
                .lines()
                .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["reward"].clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(lap(&fixed), lap(&original), "{file}");
        fixed_files.push(fixed);
    }
    // flake8 itself, with the validator's flags, passes every fixed file (one run: its
    // messages name the file).
    let flake8 = Command::new("python3")
        .args(["-m", "flake8", "--select=E,F", "--ignore=E5,E226,E261"])
        .args(&fixed_files)
        .output()
        .unwrap();
    assert!(
        flake8.status.success(),
        "{}",
        String::from_utf8_lossy(&flake8.stdout)
    );
}

#[test]
fn experiment_and_evaluate_take_python_files_beside_presets() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let reward = shared("rewards/drfc-default.py");
    let reward = reward.to_str().unwrap();
    let out = reward_studio(&[
        "experiment",
        "--track",
        "reinvent_base",
        "--designs",
        &format!("centerline,{reward}"),
        "--seeds",
        "1",
        "--iterations",
        "2",
    ]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        table.lines().any(|l| l.starts_with("centerline")),
        "{table}"
    );
    assert!(
        table.lines().any(|l| l.contains("drfc-default.py")),
        "{table}"
    );
    // A sweep sets a design's knobs: the design runs once per value, the Python file as it is
    // (and is compared with nothing: no design of the first shares its empty point).
    let swept = reward_studio(&[
        "experiment",
        "--track",
        "reinvent_base",
        "--designs",
        &format!("centerline,{reward}"),
        "--sweep",
        "centerline.weight=1,2",
        "--seeds",
        "1",
        "--iterations",
        "1",
    ]);
    assert!(
        swept.status.success(),
        "{}",
        String::from_utf8_lossy(&swept.stderr)
    );
    let table = String::from_utf8_lossy(&swept.stdout);
    let designs: Vec<&str> = table
        .lines()
        .skip_while(|l| !l.starts_with("Whole laps"))
        .skip(2)
        .take_while(|l| !l.is_empty())
        .map(|l| l.split("  ").next().unwrap())
        .collect();
    assert_eq!(
        designs,
        [
            "centerline weight=1",
            "centerline weight=2",
            "drfc-default.py"
        ]
    );
    assert!(
        String::from_utf8_lossy(&swept.stderr).contains("a Python file has no design knobs"),
        "{}",
        String::from_utf8_lossy(&swept.stderr)
    );
    let policy = dir.join("python-policy.json");
    let trained = reward_studio(&[
        "train",
        "--track",
        "reinvent_base",
        "--python",
        reward,
        "--iterations",
        "2",
        "--out",
        policy.to_str().unwrap(),
    ]);
    assert!(
        trained.status.success(),
        "{}",
        String::from_utf8_lossy(&trained.stderr)
    );
    let evaluated = reward_studio(&[
        "evaluate",
        "--track",
        "reinvent_base",
        "--policy",
        policy.to_str().unwrap(),
        "--python",
        reward,
        "--episodes",
        "2",
        "--json",
    ]);
    assert!(
        evaluated.status.success(),
        "{}",
        String::from_utf8_lossy(&evaluated.stderr)
    );
    let summaries: Vec<serde_json::Value> = String::from_utf8_lossy(&evaluated.stderr)
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    assert_eq!(summaries.len(), 2);
    // drfc-default pays at most 1 a call: the total is at most the calls.
    for s in &summaries {
        let steps = s["metrics"]["steps"].as_f64().unwrap();
        let total = s["metrics"]["total_reward"].as_f64().unwrap();
        assert!(total > 0.0 && total <= steps, "{s}");
    }
}

#[test]
fn ppo_trains_against_a_python_reward_as_against_the_same_design() {
    use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
    // The centerline preset exported: the same reward as a design and as a Python file.
    let design = presets::preset("centerline").unwrap();
    let python: Rc<dyn RewardProgram> = Rc::new(
        program(
            "centerline.py",
            &reward_studio::export::export_python(&design).unwrap(),
        )
        .unwrap(),
    );
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let mut settings = PpoSettings {
        max_steps: Some(100),
        ..PpoSettings::default()
    };
    settings.hyperparameters.num_episodes_between_training = 3;
    settings.hyperparameters.num_epochs = 2;
    let mut by_design = PpoTrainer::new(&sim, design, settings.clone());
    let mut by_python = PpoTrainer::new(&sim, python, settings);
    for _ in 0..2 {
        let (a, b) = (
            by_design.iterate(&sim).unwrap(),
            by_python.iterate(&sim).unwrap(),
        );
        assert_eq!((a.laps, a.steps), (b.laps, b.steps));
        assert!((a.mean_return - b.mean_return).abs() <= 1e-9 * a.mean_return.abs().max(1.0));
    }
}
