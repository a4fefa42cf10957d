//! The command-line interface of the native binary (`reward-studio <subcommand>`).

use std::io::Write;

use clap::{Parser, Subcommand};

use crate::catalog;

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
}

/// Run a subcommand, writing its output to `out`. Errors are returned as text for `main` to
/// print once.
pub fn run(command: &CliCommand, out: &mut dyn Write) -> Result<(), String> {
    match command {
        CliCommand::Tracks { json } => list_tracks(*json, out),
    }
    .map_err(|e| format!("could not write the output: {e}"))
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
            let width = if w_hi - w_lo < 0.0005 {
                format!("{w_lo:.3}")
            } else {
                format!("{w_lo:.3}–{w_hi:.3}")
            };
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
