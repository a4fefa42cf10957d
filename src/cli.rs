//! The command-line interface of the native binary (`reward-studio <subcommand>`).

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::catalog;
use crate::replay::replay;
use crate::reward::engine::Term;
use crate::reward::{Design, RewardEngine, presets};
use crate::simtrace::parse_log;
use crate::track::Track;

/// Reward Studio: design a DeepRacer reward function and see it work.
///
/// With no subcommand, opens the desktop app.
#[derive(Debug, Parser)]
#[command(name = "reward-studio", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<CliCommand>,
}

#[derive(Debug, Subcommand)]
pub enum CliCommand {
    /// List the built-in tracks: id, official name, direction, length, width, waypoints.
    Tracks {
        /// Print JSON lines instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Re-score a real log: rebuild every row's params from the track and the logged state,
    /// run the reward on it, and write one JSON object per row.
    Score {
        /// A built-in track id (`reinvent_base`, `2022_april_open_cw`) or a path to a `.npy`.
        #[arg(long)]
        track: String,
        #[command(flatten)]
        design: DesignArg,
        /// A simtrace CSV or a robomaker/simulation log with SIM_TRACE_LOG lines.
        #[arg(long)]
        log: PathBuf,
        /// Where to write the JSON lines (`-` for standard output).
        #[arg(long, default_value = "-")]
        out: PathBuf,
    },
    /// List the built-in reward presets, one line each.
    Presets,
    /// Print a preset's design JSON (a starting point for `--design FILE`), or check a design
    /// file.
    Design {
        #[command(flatten)]
        design: DesignArg,
    },
}

/// A reward design: a built-in preset or a design JSON file.
#[derive(Debug, clap::Args)]
#[group(required = true, multiple = false)]
pub struct DesignArg {
    /// A built-in preset (`reward-studio presets` lists them).
    #[arg(long)]
    preset: Option<String>,
    /// A design JSON file (version 1).
    #[arg(long)]
    design: Option<PathBuf>,
}

impl DesignArg {
    /// The design, with errors naming the preset or the file.
    pub fn load(&self) -> Result<Design, String> {
        match (&self.preset, &self.design) {
            (Some(name), _) => presets::preset(name).ok_or_else(|| {
                let names: Vec<&str> = presets::PRESETS.iter().map(|p| p.name).collect();
                format!(
                    "unknown preset {name:?}; the presets are {}",
                    names.join(", ")
                )
            }),
            (None, Some(path)) => {
                let name = path.display().to_string();
                let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
                Design::from_json(&name, &text).map_err(|e| e.to_string())
            }
            (None, None) => Err("give --preset NAME or --design FILE".to_owned()),
        }
    }
}

/// Run a subcommand, writing its output to `out`. Errors are returned as text for `main` to
/// print once.
pub fn run(command: &CliCommand, out: &mut dyn Write) -> Result<(), String> {
    match command {
        CliCommand::Tracks { json } => {
            list_tracks(*json, out).map_err(|e| format!("could not write the output: {e}"))
        }
        CliCommand::Score {
            track,
            design,
            log,
            out: out_path,
        } => score(track, &design.load()?, log, out_path, out),
        CliCommand::Presets => list_presets(out).map_err(|e| format!("could not write: {e}")),
        CliCommand::Design { design } => {
            let design = design.load()?;
            writeln!(out, "{}", design.to_json()).map_err(|e| format!("could not write: {e}"))
        }
    }
}

/// A built-in track by id, or a route file by path. Errors name the file.
pub fn load_track_arg(arg: &str) -> Result<Track, String> {
    if let Some(entry) = catalog::find(arg) {
        return entry.load().map_err(|e| format!("{arg}: {e}"));
    }
    let path = Path::new(arg);
    if !path.exists() {
        return Err(format!(
            "{arg}: no built-in track has this id and no such file exists \
             (`reward-studio tracks` lists the ids)"
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("{arg}: {e}"))?;
    Track::from_npy(&bytes).map_err(|e| format!("{arg}: {e}"))
}

fn list_presets(out: &mut dyn Write) -> std::io::Result<()> {
    for preset in presets::PRESETS {
        writeln!(out, "{:<18} {}", preset.name, preset.summary)?;
    }
    Ok(())
}

fn score(
    track_arg: &str,
    design: &Design,
    log_path: &Path,
    out_path: &Path,
    stdout: &mut dyn Write,
) -> Result<(), String> {
    let track = load_track_arg(track_arg)?;
    let name = log_path.display();
    let text = std::fs::read_to_string(log_path).map_err(|e| format!("{name}: {e}"))?;
    let log = parse_log(&text).map_err(|e| format!("{name}: {e}"))?;
    for skipped in &log.skipped {
        eprintln!("reward-studio: {name}: {skipped} (skipped)");
    }
    let mut file;
    let out: &mut dyn Write = if out_path == Path::new("-") {
        stdout
    } else {
        file = std::io::BufWriter::new(
            std::fs::File::create(out_path).map_err(|e| format!("{}: {e}", out_path.display()))?,
        );
        &mut file
    };
    let write_err = |e: std::io::Error| format!("{}: {e}", out_path.display());
    // One engine for the whole log: one worker process, its state carried across episodes.
    let mut engine = RewardEngine::new(design.clone());
    for step in replay(&track, &log.rows) {
        let row = &log.rows[step.row];
        // The simulator never calls the reward on prepare (or pause) rows.
        let (reward, components, breakdown) = if row.is_prepare_or_pause() {
            (0.0, serde_json::json!({}), serde_json::Value::Null)
        } else {
            let b = engine.reward(&step.params);
            let components: serde_json::Map<String, serde_json::Value> = Term::ALL
                .iter()
                .filter(|t| b.term(**t).enabled)
                .map(|t| (t.key().to_owned(), b.term(*t).contribution.into()))
                .collect();
            (b.total, components.into(), serde_json::json!(b))
        };
        let line = serde_json::json!({
            "params": step.params,
            "reward": reward,
            "components": components,
            "breakdown": breakdown,
            "episode": row.episode,
            "status": row.status,
        });
        writeln!(out, "{line}").map_err(write_err)?;
    }
    out.flush().map_err(write_err)
}

fn list_tracks(json: bool, out: &mut dyn Write) -> std::io::Result<()> {
    if !json {
        writeln!(
            out,
            "{:<28} {:<44} {:<18} {:>9} {:>13} {:>5}",
            "id", "name", "direction", "length m", "width m", "N"
        )?;
    }
    for entry in catalog::entries() {
        let track = match entry.load() {
            Ok(track) => track,
            Err(e) => {
                writeln!(out, "{}: {e}", entry.file_stem)?;
                continue;
            }
        };
        let (w_lo, w_hi) = track.width_range_m();
        if json {
            let line = serde_json::json!({
                "id": entry.file_stem,
                "track_id": entry.track_id,
                "name": entry.name,
                "direction": entry.direction.label(),
                "length_m": track.length_m(),
                "width_min_m": w_lo,
                "width_max_m": w_hi,
                "waypoints": track.waypoints_m().len(),
            });
            writeln!(out, "{line}")?;
        } else {
            let width = track.width_label_m();
            writeln!(
                out,
                "{:<28} {:<44} {:<18} {:>9.3} {:>13} {:>5}",
                entry.file_stem,
                entry.name,
                entry.direction.label(),
                track.length_m(),
                width,
                track.waypoints_m().len()
            )?;
        }
    }
    Ok(())
}
