//! `reward-studio export`: write a design's `reward_function.py` (and `model_metadata.json`), or
//! check any reward file as the DeepRacer console's validator would.

use std::io::Write;
use std::path::Path;
use std::process::Command;

use glam::DVec2;

use super::reward::load_design;
use super::{CliCommand, load_track_arg};
use crate::deepracer::action_space::ModelMetadata;
use crate::export::{export_python, rules};
use crate::track::Track;

pub fn run(command: &CliCommand, out: &mut dyn Write) -> Result<(), String> {
    let CliCommand::Export {
        preset,
        design,
        out: out_path,
        metadata_out,
        action_space,
        check,
        track,
    } = command
    else {
        unreachable!("export is called with its own command")
    };
    if let Some(file) = check {
        return check_file(file, track, out);
    }
    let design = load_design(preset.as_deref(), design.as_deref(), None)?;
    let text = export_python(&design).map_err(|e| e.to_string())?;
    write_text(out_path, &text, out)?;
    if let (Some(meta_path), Some(source)) = (metadata_out, action_space) {
        let name = source.display().to_string();
        let json = std::fs::read_to_string(source).map_err(|e| format!("{name}: {e}"))?;
        let metadata = ModelMetadata::from_json(&name, &json).map_err(|e| e.to_string())?;
        write_text(meta_path, &metadata.to_json(), out)?;
    }
    Ok(())
}

fn write_text(path: &Path, text: &str, stdout: &mut dyn Write) -> Result<(), String> {
    if path == Path::new("-") {
        stdout
            .write_all(text.as_bytes())
            .map_err(|e| format!("could not write: {e}"))
    } else {
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!("reward-studio: wrote {}", path.display());
        Ok(())
    }
}

/// The static rules, then flake8 and CPython when present; a report on `out`, an error if any
/// check failed.
fn check_file(file: &Path, track_arg: &str, out: &mut dyn Write) -> Result<(), String> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| format!("{name}: {e}"))?;
    let mut failures = 0;
    let mut say =
        |line: String| writeln!(out, "{line}").map_err(|e| format!("could not write: {e}"));
    let violations = rules::check(&text);
    if violations.is_empty() {
        say(format!(
            "{name}: static rules (size, forbidden words, imports, builtins): pass"
        ))?;
    }
    for v in &violations {
        failures += 1;
        say(format!("{name}: {v}"))?;
    }
    match python3_version() {
        None => {
            say("python3 is not installed: flake8 and the runtime tests were not run".to_owned())?
        }
        Some(version) => {
            match flake8(file) {
                Flake8::Missing => say(format!(
                    "flake8 is not installed for {version}: `pip install flake8==7.3.0` to run it"
                ))?,
                Flake8::Clean => say(format!(
                    "{name}: flake8 --select=E,F --ignore=E5,E226,E261: pass"
                ))?,
                Flake8::Problems(lines) => {
                    for line in lines {
                        failures += 1;
                        say(format!("flake8: {line}"))?;
                    }
                }
            }
            let track = load_track_arg(track_arg)?;
            for line in runtime_tests(file, &track)? {
                if line.starts_with("FAIL") {
                    failures += 1;
                }
                say(line)?;
            }
        }
    }
    if failures == 0 {
        say(format!("{name}: passes every check"))?;
        Ok(())
    } else {
        Err(format!("{name}: {failures} check(s) failed"))
    }
}

fn python3_version() -> Option<String> {
    let out = Command::new("python3").arg("--version").output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

enum Flake8 {
    Missing,
    Clean,
    Problems(Vec<String>),
}

fn flake8(file: &Path) -> Flake8 {
    let available = Command::new("python3")
        .args(["-m", "flake8", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !available {
        return Flake8::Missing;
    }
    match Command::new("python3")
        .args(["-m", "flake8", "--select=E,F", "--ignore=E5,E226,E261"])
        .arg(file)
        .output()
    {
        Ok(o) if o.status.success() => Flake8::Clean,
        Ok(o) => Flake8::Problems(
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .map(str::to_owned)
                .collect(),
        ),
        Err(e) => Flake8::Problems(vec![format!("could not run flake8: {e}")]),
    }
}

/// The validator's five inputs (DEEPRACER.md §7) for `track`, as JSON: waypoints are the
/// inner border (the harness makes them a numpy array when numpy is installed).
pub fn validator_inputs(track: &Track) -> serde_json::Value {
    let inner = track.inner_border_m();
    let outer = track.outer_border_m();
    let centre = track.waypoints_m();
    let n = inner.len();
    let width = outer[0].distance(inner[0]);
    let inner_length: f64 = inner.windows(2).map(|w| w[0].distance(w[1])).sum();
    let unit = (outer[0] - centre[0]).normalize_or_zero();
    let xy = |p: DVec2| [p.x, p.y];
    let cases = [
        (
            "valid",
            xy((centre[0] + inner[0]) * 0.5),
            true,
            0.0,
            0.0,
            0,
            1,
            0.5,
            6.0,
            [0, 1],
        ),
        (
            "start",
            xy(inner[0]),
            true,
            0.0,
            0.0,
            0,
            1,
            0.1,
            0.2,
            [0, 1],
        ),
        (
            "progress",
            xy(inner[n / 2]),
            true,
            0.0,
            359.9,
            50,
            100,
            1.0,
            6.0,
            [3, 4],
        ),
        (
            "off-track",
            xy(centre[0] + unit * width),
            false,
            width,
            359.9,
            0,
            1,
            1.0,
            15.0,
            [0, 1],
        ),
        (
            "finish",
            xy(inner[n - 1]),
            true,
            0.0,
            359.9,
            100,
            10000,
            5.0,
            0.0,
            [n - 2, n - 1],
        ),
    ];
    // The validator's six fixed objects, as its source rounds them (not π).
    #[expect(clippy::approx_constant, reason = "the validator's value, 3.14, not π")]
    let objects = [
        (4.51, 1.33, true, 2.72, 1.95),
        (6.54, 1.41, true, 2.37, 4.14),
        (4.75, 3.14, false, -1.93, 8.00),
        (3.10, 4.13, true, -1.36, 10.02),
        (0.71, 4.22, false, 0.00, 12.57),
        (1.60, 1.71, true, 0.56, 15.09),
    ];
    let list: Vec<serde_json::Value> = cases
        .iter()
        .map(
            |(label, p, on, dfc, heading, progress, steps, speed, steer, closest)| {
                serde_json::json!({
                    "label": label,
                    "params": {
                        "x": p[0], "y": p[1],
                        "all_wheels_on_track": on, "is_offtrack": !on,
                        "distance_from_center": dfc,
                        "heading": heading,
                        "progress": progress,
                        "steps": steps,
                        "speed": speed,
                        "steering_angle": steer,
                        "closest_waypoints": closest,
                        "track_width": width,
                        "track_length": inner_length,
                        "is_left_of_center": true,
                        "is_reversed": true,
                        "is_crashed": false,
                        "object_in_camera": true,
                        "closest_objects": [0, 1],
                        "objects_location": objects.iter().map(|o| [o.0, o.1]).collect::<Vec<_>>(),
                        "objects_left_of_center": objects.iter().map(|o| o.2).collect::<Vec<_>>(),
                        "objects_heading": objects.iter().map(|o| o.3).collect::<Vec<_>>(),
                        "objects_distance": objects.iter().map(|o| o.4).collect::<Vec<_>>(),
                        "objects_speed": [0.2, 0.2, 0.2, 0.2, 0.2, 0.2],
                    }
                })
            },
        )
        .collect();
    serde_json::json!({
        "waypoints": inner.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        "cases": list,
    })
}

/// The validator's runtime tests in CPython: one parameter; no import at call time; each input
/// on a freshly imported module, returning a float in [−1e5, 1e5] within 5 s.
const HARNESS: &str = r#"
import builtins, importlib.util, inspect, json, math, sys, time
path, inputs = sys.argv[1], json.loads(sys.stdin.read())
try:
    import numpy
    waypoints = numpy.array(inputs["waypoints"], dtype=float)
    kind = "a numpy array"
except ImportError:
    waypoints = [tuple(w) for w in inputs["waypoints"]]
    kind = "a list of tuples (numpy is not installed)"
def fresh():
    spec = importlib.util.spec_from_file_location("customer_reward_function", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
try:
    module = fresh()
except Exception as e:
    print("FAIL import: %s: %s" % (type(e).__name__, e)); sys.exit(0)
fn = getattr(module, "reward_function", None)
if fn is None:
    print("FAIL no reward_function"); sys.exit(0)
if len(inspect.signature(fn).parameters) != 1:
    print("FAIL reward_function must take exactly one parameter")
def case_params(case):
    p = dict(case["params"])
    p["waypoints"] = waypoints
    return p
real_import = builtins.__import__
def no_import(*a, **k):
    raise ImportError("Import should be put at the top of file")
builtins.__import__ = no_import
try:
    fn(case_params(inputs["cases"][0]))
    print("pass: no import at call time")
except ImportError as e:
    print("FAIL import at call time: %s" % e)
except Exception:
    pass
finally:
    builtins.__import__ = real_import
for case in inputs["cases"]:
    label = case["label"]
    try:
        f = fresh().reward_function
        start = time.time()
        r = f(case_params(case))
        secs = time.time() - start
    except Exception as e:
        print("FAIL %s input: raised %s: %s" % (label, type(e).__name__, e)); continue
    if not isinstance(r, float):
        print("FAIL %s input: returned %s, not a float" % (label, type(r).__name__))
    elif math.isnan(r) or math.isinf(r) or abs(r) > 1e5:
        print("FAIL %s input: returned %r, outside [-1e5, 1e5]" % (label, r))
    elif secs > 5.0:
        print("FAIL %s input: took %.2f s (the limit is 5 s)" % (label, secs))
    else:
        print("pass: %s input -> %r (%.1f ms)" % (label, r, secs * 1000))
print("waypoints were given as %s" % kind)
"#;

fn runtime_tests(file: &Path, track: &Track) -> Result<Vec<String>, String> {
    let inputs = validator_inputs(track).to_string();
    let mut child = Command::new("python3")
        .arg("-c")
        .arg(HARNESS)
        .arg(file)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("could not run python3: {e}"))?;
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(inputs.as_bytes())
        .map_err(|e| format!("could not feed python3: {e}"))?;
    let output = child
        .wait_with_output()
        .map_err(|e| format!("python3: {e}"))?;
    let mut lines: Vec<String> = String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(str::to_owned)
        .collect();
    if !output.status.success() {
        lines.push(format!(
            "FAIL the test harness itself failed: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    Ok(lines)
}

/// `reward-studio fix`: rewrite a reward file where a tool can fix what the validator refuses
/// (unused imports with autoflake, blank lines and whitespace with autopep8), print the diff,
/// write it, and name what is left for a person to fix.
pub fn fix(file: &Path, out_path: &Path, out: &mut dyn Write) -> Result<(), String> {
    use crate::python::native::{self, PythonOptions};
    use crate::util::diff::diff_lines;
    let name = file.display().to_string();
    let code = std::fs::read_to_string(file).map_err(|e| format!("{name}: {e}"))?;
    let options = PythonOptions::default();
    let source = crate::reward::PythonSource::new(name.clone(), code.clone());
    let fixed = native::fix(&source, &options).map_err(|f| format!("{name}: {f}"))?;
    let w = |e: std::io::Error| format!("could not write: {e}");
    let changes: Vec<_> = diff_lines(&code, &fixed)
        .into_iter()
        .filter(|c| c.is_change())
        .collect();
    for change in &changes {
        writeln!(out, "{}", change.unified()).map_err(w)?;
    }
    writeln!(out, "{name}: {} line(s) changed", changes.len()).map_err(w)?;
    write_text(out_path, &fixed, out)?;
    let fixed_source = crate::reward::PythonSource::new(out_path.display().to_string(), fixed);
    let mut left: Vec<String> = rules::check(&fixed_source.code)
        .iter()
        .map(ToString::to_string)
        .collect();
    left.extend(
        native::lint(&fixed_source, &options)
            .map_err(|f| format!("{name}: {f}"))?
            .iter()
            .map(|p| format!("flake8: {p}")),
    );
    if left.is_empty() {
        writeln!(
            out,
            "{}: passes flake8 with the validator's flags and its static rules",
            out_path.display()
        )
        .map_err(w)?;
        return Ok(());
    }
    for problem in &left {
        writeln!(out, "not fixed automatically: {problem}").map_err(w)?;
    }
    Err(format!(
        "{}: {} problem(s) need a hand (the rest was fixed)",
        out_path.display(),
        left.len()
    ))
}
