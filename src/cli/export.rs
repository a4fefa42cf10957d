//! `reward-studio export`: write a design's `reward_function.py` (and `model_metadata.json`), or
//! check any reward file as the DeepRacer console's validator would.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::inputs::load_track_arg;
use super::reward::{load_design, reward_line};
use crate::deepracer::action_space::ActionSpace;
use crate::deepracer::action_space::ModelMetadata;
use crate::export::validator::validator_inputs;
use crate::export::{ExportLine, export_python, export_python_with_line, rules};
use crate::sim::car::CarModel;
use crate::track::Track;

/// The arguments of `reward-studio export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// A built-in preset.
    #[arg(long, conflicts_with_all = ["design", "check"])]
    pub preset: Option<String>,
    /// A design JSON file.
    #[arg(long, conflicts_with = "check")]
    pub design: Option<PathBuf>,
    /// Where to write the reward function (`-` for standard output).
    #[arg(long, default_value = "reward_function.py", conflicts_with = "check")]
    pub out: PathBuf,
    /// Also write the action space of this `model_metadata.json` (validated) here.
    #[arg(long, value_name = "FILE", requires = "action_space")]
    pub metadata_out: Option<PathBuf>,
    /// The `model_metadata.json` whose action space `--metadata-out` writes, and whose
    /// speed range the racing line's speeds are found for.
    #[arg(long, value_name = "FILE")]
    pub action_space: Option<PathBuf>,
    /// Check a reward file as the console's validator would: the static rules here, then
    /// flake8 and the validator's five test inputs in CPython when python3 is installed.
    #[arg(long, value_name = "FILE.py")]
    pub check: Option<PathBuf>,
    /// The track whose racing line a design's line terms embed (required for them); with
    /// `--check`, the track whose data the test inputs use (default reinvent_base).
    #[arg(long)]
    pub track: Option<String>,
    /// The line of the track driven in the other direction (as `simulate --reverse`).
    #[arg(long, requires = "track")]
    pub reverse: bool,
    /// The racing line to embed instead of the one found for `--track`: a
    /// `reward-studio raceline` .json, or an N×2 .npy or x,y .csv of points.
    #[arg(long, value_name = "FILE", conflicts_with = "check")]
    pub raceline: Option<PathBuf>,
}

pub fn run(args: &ExportArgs, out: &mut dyn Write) -> Result<(), String> {
    let ExportArgs {
        preset,
        design,
        out: out_path,
        metadata_out,
        action_space,
        check,
        track: track_arg,
        reverse,
        raceline,
    } = args;
    if let Some(file) = check {
        return check_file(file, track_arg.as_deref().unwrap_or("reinvent_base"), out);
    }
    let design = load_design(preset.as_deref(), design.as_deref(), None)?;
    let metadata = action_space
        .as_deref()
        .map(|source| {
            let name = source.display().to_string();
            let json = std::fs::read_to_string(source).map_err(|e| format!("{name}: {e}"))?;
            ModelMetadata::from_json(&name, &json).map_err(|e| e.to_string())
        })
        .transpose()?;
    let track = match track_arg.as_deref() {
        Some(arg) if design.uses_line() => Some(load_track_arg(arg)?),
        _ => None,
    };
    let action_space = metadata
        .as_ref()
        .map_or_else(ActionSpace::default, |m| m.action_space.clone());
    let text = design_python(
        &design,
        track.as_ref(),
        track_arg.as_deref(),
        *reverse,
        &action_space,
        raceline.as_deref(),
    )?;
    write_text(out_path, &text, out)?;
    if let (Some(meta_path), Some(metadata)) = (metadata_out, metadata) {
        write_text(meta_path, &metadata.to_json(), out)?;
    }
    Ok(())
}

/// A design's `reward_function.py`; its racing-line terms embed the line of `track` (named
/// by `track_arg`, driven the other way when `reverse`) found for `action_space`'s speeds, or
/// of the `raceline` file.
pub(super) fn design_python(
    design: &crate::reward::Design,
    track: Option<&Track>,
    track_arg: Option<&str>,
    reverse: bool,
    action_space: &ActionSpace,
    raceline: Option<&Path>,
) -> Result<String, String> {
    if !design.uses_line() {
        if raceline.is_some() {
            eprintln!("reward-studio: the design has no racing-line term; --raceline is not used");
        }
        return export_python(design).map_err(|e| e.to_string());
    }
    let track = track.map(|t| if reverse { t.reversed() } else { t.clone() });
    let limits =
        CarModel::default().limits(action_space.min_speed_mps(), action_space.max_speed_mps());
    let table = reward_line(design, track.as_ref(), &limits, raceline)?;
    let label = match raceline {
        Some(file) => file.display().to_string(),
        None => track_arg_label(track_arg, reverse),
    };
    let line = ExportLine {
        table: &table,
        track: &label,
    };
    export_python_with_line(design, Some(line)).map_err(|e| e.to_string())
}

/// The track as the exported header names it: a built-in id, or a file's name without its
/// folders (as the app names a dropped file).
fn track_arg_label(track: Option<&str>, reverse: bool) -> String {
    let track = match track {
        None => "the track",
        Some(id) if crate::track::catalog::find(id).is_some() => id,
        Some(path) => Path::new(path)
            .file_name()
            .and_then(|name| name.to_str())
            .unwrap_or(path),
    };
    crate::export::track_label(track, reverse)
}

pub(super) fn write_text(path: &Path, text: &str, stdout: &mut dyn Write) -> Result<(), String> {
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
pub(super) fn check_file(file: &Path, track_arg: &str, out: &mut dyn Write) -> Result<(), String> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| format!("{name}: {e}"))?;
    let mut failures = 0;
    let mut warnings = 0;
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
            for line in runtime_tests(file, &text, &track)? {
                if line.starts_with("FAIL") {
                    failures += 1;
                }
                say(line)?;
            }
            let findings = object_findings(file, &text)?;
            warnings = findings.len();
            for finding in findings {
                say(format!("{name}: object keys: {finding}"))?;
            }
        }
    }
    if failures == 0 && warnings > 0 {
        say(format!(
            "{name}: passes the validator's checks, with {warnings} object-key warning(s) above"
        ))?;
        Ok(())
    } else if failures == 0 {
        say(format!("{name}: passes every check"))?;
        Ok(())
    } else {
        Err(format!("{name}: {failures} check(s) failed"))
    }
}

/// The object-key checker's findings on `file` (OBJECTS.md §6–11), read and run on the
/// standard layout in a python3 of its own.
fn object_findings(file: &Path, code: &str) -> Result<Vec<crate::python::ObjectFinding>, String> {
    let name = file.display().to_string();
    let source = crate::reward::PythonSource::new(name.clone(), code.to_owned());
    let layout = crate::export::object_layout::standard_layout()?;
    let request = crate::python::object_keys_request(&source, Some(layout));
    let mut reply =
        ask_worker(&request).map_err(|f| format!("{name}: the object-key checker: {f}"))?;
    match reply.failure() {
        Some(failure) => Err(format!("{name}: {failure}")),
        None => Ok(reply.findings),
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

/// One request to a worker in a python3 of its own, with no limit on a call's time (the
/// validator's tests time their calls themselves).
fn ask_worker(request: &str) -> Result<crate::python::Reply, crate::reward::RewardFailure> {
    let options = crate::python::native::PythonOptions {
        time_limit_secs: 0.0,
        ..Default::default()
    };
    crate::python::native::request_once(request, &options)
}

/// The validator's runtime tests on `file`'s text `code` in a python3 of its own (the worker's
/// `validate`, as the app runs it): one line per test.
fn runtime_tests(file: &Path, code: &str, track: &Track) -> Result<Vec<String>, String> {
    let name = file.display().to_string();
    let source = crate::reward::PythonSource::new(name.clone(), code.to_owned());
    let request = crate::python::validate_request(&source, &validator_inputs(track));
    let mut reply = ask_worker(&request).map_err(|f| format!("{name}: {f}"))?;
    match reply.failure() {
        Some(failure) => Ok(vec![format!(
            "FAIL the test harness itself failed: {failure}"
        )]),
        None => Ok(reply.results),
    }
}
