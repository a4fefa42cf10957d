//! `reward-studio figures`: the paper's five figures, drawn by the engine.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::inputs::{display_name, load_track_arg};
use crate::track::Track;
use crate::track::catalog;

/// The arguments of `reward-studio figures`.
#[derive(Debug, clap::Args)]
pub struct FiguresArgs {
    /// The folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The track of the progress figure's pure-pursuit lap.
    #[arg(long, default_value = "reinvent_base")]
    pub track: String,
    /// The track of the curvature-weighting figure (default: the built-in track of highest
    /// mean curvature that pure pursuit laps).
    #[arg(long)]
    pub curvy_track: Option<String>,
}

/// `reward-studio figures`: the five figures as PNG and CSV into `args.out`.
pub fn run(args: &FiguresArgs, out: &mut dyn Write) -> Result<(), String> {
    let (dir, track_arg, curvy_arg) = (&args.out, &args.track[..], args.curvy_track.as_deref());
    use crate::analysis::figures::{self as f, FigureSettings};
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let settings = FigureSettings::default();
    let track = load_track_arg(track_arg)?;
    let lap = f::pure_pursuit_lap(&track);
    let (curvy_name, curvy_lap) = match curvy_arg {
        Some(arg) => (arg.to_owned(), f::pure_pursuit_lap(&load_track_arg(arg)?)),
        None => most_curved_lapped_track()?,
    };
    let figures = [
        f::velocity_alpha(&settings),
        f::velocity_scatter(&settings),
        f::progress_regularisation(&settings, &display_name(track_arg), &lap),
        f::steering_smooth_abrupt(&settings),
        f::steering_curvature_weighting(&settings, &curvy_name, &curvy_lap),
    ];
    for figure in &figures {
        crate::cli::figure_png::write(figure, dir)?;
        writeln!(out, "{}", dir.join(format!("{}.png", figure.id)).display())
            .map_err(|e| format!("could not write: {e}"))?;
    }
    Ok(())
}

/// The built-in track with the highest mean |κ| whose pure-pursuit lap completes.
fn most_curved_lapped_track() -> Result<(String, crate::sim::Episode), String> {
    let mut ranked: Vec<(f64, &catalog::Entry, Track)> = catalog::entries()
        .iter()
        .filter_map(|e| {
            e.load()
                .ok()
                .map(|t| (crate::analysis::figures::mean_abs_curvature(&t), e, t))
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, entry, track) in &ranked {
        let lap = crate::analysis::figures::pure_pursuit_lap(track);
        if lap.status == crate::sim::Status::LapComplete {
            return Ok((entry.display_name(), lap));
        }
    }
    Err("no built-in track could be lapped by pure pursuit".to_owned())
}
