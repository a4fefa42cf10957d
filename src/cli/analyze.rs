//! `reward-studio analyze`: a whole run as downloaded — its facts, the learning curve per
//! iteration (re-scored by a design or a Python reward when given), the episodes by start
//! position and the evaluation's lap times — as a table, JSON or CSV.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::analysis::run::{RunAnalysis, analyze, iterations_csv, number_or_dash as cell};
use crate::deepracer::action_space::ActionSpace;
use crate::deepracer::archive::{DEFAULT_UNPACK_LIMIT_BYTES, Unpacked, Unpacker, format_bytes};
use crate::deepracer::run::track_match::{self, MatchedBy, TrackMatch};
use crate::deepracer::run::{Phase, Run, RunReader};
use crate::sim::Simulator;
use crate::track::Track;

use super::reward::{LoadedReward, load_design, load_python, load_python_code};
use crate::analysis::preview::{PreviewComparison, RunSetup, compare, preview_run};
use crate::train::ppo::Hyperparameters;

#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// The run: a `.tar.gz`, `.tgz` or `.zip` as downloaded, a folder (read recursively), or
    /// single simtrace CSVs and logs; several may be given.
    #[arg(required = true, value_name = "PATH")]
    paths: Vec<PathBuf>,
    /// The track, instead of the one found from the logs: a built-in id or a track file.
    #[arg(long)]
    track: Option<String>,
    /// Re-score with a built-in preset.
    #[arg(long, group = "rescore")]
    preset: Option<String>,
    /// Re-score with a design JSON file.
    #[arg(long, group = "rescore")]
    design: Option<PathBuf>,
    /// Re-score with your own `reward_function.py`.
    #[arg(long, value_name = "FILE.py", group = "rescore")]
    python: Option<PathBuf>,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    json: bool,
    /// Write the per-iteration table as CSV to this file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// The most one archive or file may unpack to (`2GiB`, `512MiB`, `100kB`… or bytes);
    /// one that would unpack to more is refused. The default is 2 GiB (2147483648 bytes).
    #[arg(long, value_name = "SIZE", default_value_t = DEFAULT_UNPACK_LIMIT_BYTES, value_parser = parse_size)]
    max_unpacked: u64,
    /// Train the preview as the run was trained (its track, action space, race and
    /// hyperparameters; the run's reward_function.py, else --preset, --design or --python)
    /// with PPO in the simulator, as many iterations as the run has, and set its exploring
    /// episodes' completion and progress and its policy's lap beside the run's.
    #[arg(long)]
    compare_preview: bool,
    /// The preview's seeds (their means are compared).
    #[arg(long, default_value_t = 3, requires = "compare_preview")]
    preview_seeds: u64,
    /// The preview's iterations (default: as many as the run's).
    #[arg(long, requires = "compare_preview")]
    preview_iterations: Option<usize>,
}

/// The preview's side of `--compare-preview`: how it was trained, and the comparison.
struct Preview {
    reward: String,
    seeds: u64,
    iterations: usize,
    action_space: String,
    hyperparameters: Hyperparameters,
    notes: Vec<String>,
    comparison: PreviewComparison,
}

/// Train the preview as `run` was trained, and compare.
fn compare_preview(
    args: &AnalyzeArgs,
    run: &Run,
    track: &Track,
    analysis: &RunAnalysis,
    rescorer: Option<&LoadedReward>,
) -> Result<Preview, String> {
    let mut notes = Vec::new();
    let own;
    let reward = match (&run.reward_function, rescorer) {
        (Some((path, code)), _) => {
            own = load_python_code(path.clone(), code.clone())?;
            &own
        }
        (None, Some(given)) => given,
        (None, None) => {
            return Err(
                "the run holds no reward_function.py: give --preset, --design or --python for \
                 the preview's training"
                    .to_owned(),
            );
        }
    };
    if run.reward_function.is_some() && rescorer.is_some() {
        notes.push("the preview trains with the run's own reward_function.py".to_owned());
    }
    let setup = RunSetup::of(run, &analysis.iterations);
    notes.extend(setup.notes.iter().cloned());
    let sim = setup.simulator(track);
    let real = &setup.real;
    let iterations = args.preview_iterations.unwrap_or(real.len()).max(1);
    let program = reward.program_for(&sim)?;
    let mut runs = Vec::new();
    for seed in 0..args.preview_seeds.max(1) {
        let started = std::time::Instant::now();
        let preview = preview_run(&setup, &sim, program.clone(), iterations, seed)
            .map_err(|failure| super::reward::describe_failure(&reward.name, &failure))?;
        eprintln!(
            "reward-studio: preview seed {seed}: {iterations} iteration(s) in {:.1} s, lap {}",
            started.elapsed().as_secs_f64(),
            preview
                .lap_secs
                .map_or_else(|| "–".to_owned(), |t| format!("{t:.2} s"))
        );
        runs.push(preview);
    }
    Ok(Preview {
        reward: reward.name.clone(),
        seeds: args.preview_seeds.max(1),
        iterations,
        action_space: sim.action_space.summary(),
        hyperparameters: setup.hyperparameters.clone(),
        notes,
        comparison: compare(real, &analysis.evaluation, &runs),
    })
}

fn preview_json(preview: &Preview) -> Value {
    json!({
        "reward": preview.reward,
        "seeds": preview.seeds,
        "iterations": preview.iterations,
        "action_space": preview.action_space,
        "hyperparameters": preview.hyperparameters,
        "notes": preview.notes,
        "comparison": preview.comparison,
    })
}

fn preview_tables(preview: &Preview) -> String {
    let h = &preview.hyperparameters;
    let mut t = format!(
        "\npreview: PPO in the simulator, {} seed(s) × {} iteration(s), reward {}, {}, {} \
         episodes per iteration, batch {}, {} epochs, lr {}, discount {}\n",
        preview.seeds,
        preview.iterations,
        preview.reward,
        preview.action_space,
        h.num_episodes_between_training,
        h.batch_size,
        h.num_epochs,
        h.lr,
        h.discount_factor
    );
    for note in &preview.notes {
        t.push_str(&format!("note: {note}\n"));
    }
    t.push_str(
        "iteration  real episodes  real completion  real progress  preview completion  preview progress  (seeds' range)\n",
    );
    for i in &preview.comparison.iterations {
        t.push_str(&format!(
            "{:>9}  {:>13}  {:>13.0} %  {:>11.1} %  {:>18}  {:>16}  {}\n",
            i.iteration,
            i.real_episodes,
            i.real_completion_pct,
            i.real_progress_pct,
            i.preview_completion_pct
                .map_or_else(|| "–".to_owned(), |v| format!("{v:.0} %")),
            i.preview_progress_pct
                .map_or_else(|| "–".to_owned(), |v| format!("{v:.1} %")),
            i.preview_progress_range_pct
                .map_or_else(String::new, |(low, high)| format!("{low:.1}–{high:.1} %"))
        ));
    }
    let laps: Vec<String> = preview
        .comparison
        .preview_laps_secs
        .iter()
        .map(|t| t.map_or_else(|| "–".to_owned(), |t| format!("{t:.2} s")))
        .collect();
    t.push_str(&format!(
        "preview laps from the start line, by seed: {}\n",
        laps.join(", ")
    ));
    for finding in &preview.comparison.findings {
        t.push_str(&format!("- {finding}\n"));
    }
    t
}

/// `2GiB`, `512 MiB`, `1.5GB`, `4096`: a size in bytes (binary units for `KiB`…, decimal for
/// `kB`…).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let text = text.trim();
    let split = text
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(text.len());
    let (number, unit) = text.split_at(split);
    let scale: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "kb" => 1_000,
        "mb" => 1_000_000,
        "gb" => 1_000_000_000,
        "kib" => 1 << 10,
        "mib" => 1 << 20,
        "gib" => 1 << 30,
        other => {
            return Err(format!(
                "{other:?} is not a size unit (KiB, MiB, GiB, kB, MB, GB)"
            ));
        }
    };
    let value: f64 = number
        .parse()
        .map_err(|_| format!("{text:?} is not a size (for example 2GiB or 512MiB)"))?;
    let bytes = value * scale as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes <= u64::MAX as f64) {
        return Err(format!("{text:?} is not a size of at least one byte"));
    }
    Ok(bytes as u64)
}

/// Read every path into one run, each unpacking to at most `limit_bytes`; errors name the
/// file.
pub fn read_run(paths: &[PathBuf], limit_bytes: u64) -> Result<Run, String> {
    let mut reader = RunReader::default();
    for path in paths {
        if path.is_dir() {
            let mut files = Vec::new();
            walk(path, &mut files).map_err(|e| format!("{}: {e}", path.display()))?;
            files.sort();
            for file in files {
                let inside = file.strip_prefix(path).unwrap_or(&file);
                add_file(&mut reader, &file, &inside.to_string_lossy(), limit_bytes)?;
            }
        } else {
            add_file(&mut reader, path, &path.to_string_lossy(), limit_bytes)?;
        }
    }
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    reader
        .finish()
        .map_err(|e| format!("{}: {e}", names.join(", ")))
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            walk(&path, out)?;
        } else {
            out.push(path);
        }
    }
    Ok(())
}

fn add_file(
    reader: &mut RunReader,
    file: &Path,
    name: &str,
    limit_bytes: u64,
) -> Result<(), String> {
    // A file larger than the limit would unpack to more than it: refused before it is read.
    let size = std::fs::metadata(file)
        .map_err(|e| format!("{}: {e}", file.display()))?
        .len();
    if size > limit_bytes {
        return Err(format!(
            "{}: {} bytes, more than the {} one file may unpack to (--max-unpacked)",
            file.display(),
            size,
            format_bytes(limit_bytes)
        ));
    }
    let bytes = std::fs::read(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut unpacker = Unpacker::with_limit(name, bytes, limit_bytes)
        .map_err(|e| e.to_string())?
        .keeping(RunReader::wants);
    loop {
        match unpacker.advance_under_name(u64::MAX) {
            Unpacked::Member(member) => reader.add(member),
            Unpacked::Skipped(path) => reader.add_skipped(path),
            Unpacked::Partial => {}
            Unpacked::Failed(e) => {
                eprintln!("reward-studio: {e} (the files before it are read)");
                reader.add_error(&e);
            }
            Unpacked::End => return Ok(()),
        }
    }
}

/// The track to replay on: `--track`, else the one the logs identify.
fn track_of(run: &Run, arg: Option<&str>) -> Result<(Track, Option<TrackMatch>), String> {
    if let Some(arg) = arg {
        return Ok((super::load_track_arg(arg)?, None));
    }
    let found =
        track_match::identify(&run.rows, run.facts.world_name.as_deref()).ok_or_else(|| {
            format!(
                "no built-in track fits this run (track_len {:.3} m{}): give --track",
                run.rows.first().map_or(0.0, |r| r.track_len_m),
                run.facts
                    .world_name
                    .as_ref()
                    .map_or(String::new(), |w| format!(", world {w}"))
            )
        })?;
    let track = found
        .entry
        .load()
        .map_err(|e| format!("{}: {e}", found.entry.file_stem))?;
    Ok((track, Some(found)))
}

fn rescorer(args: &AnalyzeArgs) -> Result<Option<LoadedReward>, String> {
    if let Some(path) = &args.python {
        return load_python(path).map(Some);
    }
    if args.preset.is_none() && args.design.is_none() {
        return Ok(None);
    }
    let design = load_design(args.preset.as_deref(), args.design.as_deref(), None)?;
    Ok(Some(LoadedReward::design(design.name.clone(), design)))
}

pub fn run(args: &AnalyzeArgs, out: &mut dyn Write) -> Result<(), String> {
    let run = read_run(&args.paths, args.max_unpacked)?;
    for (file, skipped) in &run.skipped {
        eprintln!("reward-studio: {file}: {skipped} (skipped)");
    }
    let (track, found) = track_of(&run, args.track.as_deref())?;
    let reward = rescorer(args)?;
    let program = match &reward {
        Some(r) => Some(r.program_for(&Simulator::new(&track))?),
        None => None,
    };
    let analysis = analyze(&run, &track, program);
    if let Some(failure) = &analysis.reward_failure {
        eprintln!(
            "reward-studio: the reward failed, so later episodes are not re-scored: {failure}"
        );
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, iterations_csv(&analysis))
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let track_name = found.as_ref().map_or_else(
        || args.track.clone().unwrap_or_default(),
        |f| f.entry.file_stem.to_owned(),
    );
    let preview = if args.compare_preview {
        Some(compare_preview(
            args,
            &run,
            &track,
            &analysis,
            reward.as_ref(),
        )?)
    } else {
        None
    };
    let write = |out: &mut dyn Write, text: String| {
        out.write_all(text.as_bytes())
            .map_err(|e| format!("could not write the output: {e}"))
    };
    if args.json {
        let mut value = to_json(
            &run,
            &analysis,
            &track_name,
            found.as_ref(),
            reward.as_ref(),
        );
        if let Some(preview) = &preview {
            value["preview"] = preview_json(preview);
        }
        write(out, format!("{value:#}\n"))
    } else {
        let mut text = tables(&run, &analysis, &track_name, found.as_ref());
        if let Some(preview) = &preview {
            text.push_str(&preview_tables(preview));
        }
        write(out, text)
    }
}

fn action_space_json(space: Option<&ActionSpace>) -> Value {
    space.map_or(Value::Null, |s| {
        serde_json::to_value(s).unwrap_or(Value::Null)
    })
}

/// The `--json` object.
pub fn to_json(
    run: &Run,
    analysis: &RunAnalysis,
    track: &str,
    found: Option<&TrackMatch>,
    reward: Option<&LoadedReward>,
) -> Value {
    let facts = &run.facts;
    json!({
        "track": track,
        "track_found_by": found.map(|f| match f.by {
            MatchedBy::Length => "track_len",
            MatchedBy::Positions => "positions",
        }),
        "track_note": found.and_then(TrackMatch::note),
        "logged_track_len": found.map(|f| f.logged_length_m),
        "world_name": facts.world_name,
        "race_type": facts.race_type,
        // What the simulator put on the track, from its keys in the logs (OBJECTS.md §2.1).
        "scenario": match facts.scenario() {
            Ok(scenario) => serde_json::to_value(&scenario).unwrap_or(Value::Null),
            Err(e) => json!({ "error": e }),
        },
        "scenario_keys": facts.scenario_keys,
        "algorithm": facts.algorithm,
        "started": facts.started,
        "workers": run.workers,
        "action_space": action_space_json(facts.action_space.as_ref()),
        "hyperparameters": facts.hyperparameters,
        "rescored_by": reward.map(|r| r.name.clone()),
        "reward_failure": analysis.reward_failure,
        "episodes": analysis.training().count(),
        "laps_complete": analysis.laps_complete(Phase::Training),
        "crashed_episodes": analysis.training().filter(|e| e.status == "crashed").count(),
        "objects_note": analysis.objects_note,
        "skipped_lines": run.skipped.len(),
        "files": run.files.iter().map(|f| json!({
            "path": f.path,
            "kind": f.kind.to_string(),
        })).collect::<Vec<_>>(),
        // serde_json writes a non-finite number as null: none reaches the JSON as NaN.
        "iterations": analysis.iterations,
        "starts": analysis.starts,
        "evaluation": analysis.evaluation,
    })
}

fn tables(run: &Run, analysis: &RunAnalysis, track: &str, found: Option<&TrackMatch>) -> String {
    let facts = &run.facts;
    let or_dash = |v: &Option<String>| v.clone().unwrap_or_else(|| "–".to_owned());
    let mut t = String::new();
    t.push_str(&format!(
        "track {track}{}\n",
        found.map_or(String::new(), |f| match f.by {
            MatchedBy::Length => " (by its track_len)".to_owned(),
            MatchedBy::Positions => format!(
                " (by the logged positions: {:.0} % on the road)",
                100.0 * f.on_road_share
            ),
        })
    ));
    if let Some(note) = found.and_then(TrackMatch::note) {
        t.push_str(&format!("note: {note}\n"));
    }
    t.push_str(&format!(
        "world {} · race {} · {} worker(s) · started {} · algorithm {}\n",
        or_dash(&facts.world_name),
        or_dash(&facts.race_type),
        run.workers,
        or_dash(&facts.started),
        or_dash(&facts.algorithm)
    ));
    t.push_str(&format!(
        "on the track: {}\n",
        match facts.scenario() {
            Ok(scenario) => scenario.summary(),
            Err(e) => format!("unreadable ({e})"),
        }
    ));
    if let Some(note) = &analysis.objects_note {
        t.push_str(&format!("objects: {note}\n"));
    }
    t.push_str(&format!(
        "action space: {}\n",
        facts
            .action_space
            .as_ref()
            .map_or_else(|| "–".to_owned(), ActionSpace::summary)
    ));
    if !facts.hyperparameters.is_empty() {
        let pairs: Vec<String> = facts
            .hyperparameters
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        t.push_str(&format!("hyperparameters: {}\n", pairs.join(", ")));
    }
    t.push_str(&format!(
        "training: {} episodes, {} laps complete, {} crashed; {} malformed line(s) skipped\n\n",
        analysis.training().count(),
        analysis.laps_complete(Phase::Training),
        analysis
            .training()
            .filter(|e| e.status == "crashed")
            .count(),
        run.skipped.len()
    ));
    t.push_str(
        "iteration  episodes  laps  crashes  completion  progress  reward (logged)  reward (re-scored)  best lap  mean lap  steps\n",
    );
    for r in &analysis.iterations {
        t.push_str(&format!(
            "{:>9}  {:>8}  {:>4}  {:>7}  {:>9.0} %  {:>6.1} %  {:>15.2}  {:>18}  {:>8}  {:>8}  {:>5}\n",
            r.iteration,
            r.episodes,
            r.laps_complete,
            r.crashes,
            100.0 * r.completion_rate,
            r.mean_progress,
            r.mean_reward_logged,
            cell(r.mean_reward_rescored, 2),
            cell(r.best_lap_secs, 2),
            cell(r.mean_lap_secs, 2),
            r.steps
        ));
    }
    if !analysis.starts.is_empty() {
        t.push_str("\nstart  episodes  laps  completion  progress  best lap\n");
        for r in &analysis.starts {
            t.push_str(&format!(
                "{:>4.0} %  {:>8}  {:>4}  {:>9.0} %  {:>6.1} %  {:>8}\n",
                r.start_pct,
                r.episodes,
                r.laps_complete,
                100.0 * r.completion_rate,
                r.mean_progress,
                cell(r.best_lap_secs, 2)
            ));
        }
    }
    if !analysis.evaluation.is_empty() {
        t.push_str(&format!(
            "\n{:>16}  {:>11}  {:>13}  {:<12}  {:>8}  {:>9}  {:>6}\n",
            "evaluation trial",
            "lap (steps)",
            "lap (metrics)",
            "status",
            "progress",
            "off track",
            "resets"
        ));
        for r in &analysis.evaluation {
            let count = |v: Option<u64>| v.map_or_else(|| "–".to_owned(), |n| n.to_string());
            t.push_str(&format!(
                "{:>16}  {:>11}  {:>13}  {:<12}  {:>6.1} %  {:>9}  {:>6}\n",
                r.trial,
                cell(r.lap_secs, 3),
                cell(r.metrics_lap_secs, 3),
                r.status,
                r.progress,
                count(r.off_track_count),
                count(r.reset_count)
            ));
        }
    }
    t
}
