//! `reward-studio tracks`: the built-in tracks.

use std::io::Write;

use crate::track::catalog;

/// The arguments of `reward-studio tracks`.
#[derive(Debug, clap::Args)]
pub struct TracksArgs {
    /// Print JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `reward-studio tracks`: id, official name, direction, length, width and waypoints of each.
pub fn run(args: &TracksArgs, out: &mut dyn Write) -> Result<(), String> {
    list(args.json, out).map_err(|e| format!("could not write the output: {e}"))
}

fn list(json: bool, out: &mut dyn Write) -> std::io::Result<()> {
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
