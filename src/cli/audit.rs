//! `reward-studio audit`: what a reward pays for before any training (the behaviour battery
//! of [`crate::analysis::audit`]), as a table or JSON.

use std::io::Write;
use std::path::PathBuf;

use crate::analysis::audit::{AuditSettings, audit};
use crate::analysis::landscape::{self, LandscapeSettings};
use crate::cli::inputs::{load_track_arg, read_action_space};
use crate::cli::reward::{self, RewardArg};
use crate::sim::Simulator;

/// The arguments of `reward-studio audit`.
#[derive(Debug, clap::Args)]
pub struct AuditArgs {
    /// A built-in track id, or a path to a `.npy` route file or our `.json` track.
    #[arg(long)]
    pub track: String,
    #[command(flatten)]
    pub reward: RewardArg,
    /// A `model_metadata.json` with the action space (its speed range bounds the battery's
    /// speeds; default: continuous, 0.5–1 m/s, ±30°).
    #[arg(long)]
    pub action_space: Option<PathBuf>,
    /// γ of the discounted return the behaviours are ranked by (PPO's discount factor).
    #[arg(long, default_value_t = AuditSettings::default().gamma)]
    pub gamma: f64,
    /// Print the audit as JSON (`behaviours`, `ranking`, `warnings`, `fast_lap_tau`).
    #[arg(long)]
    pub json: bool,
    /// Also write the landscape (what one step pays over the track) to this JSON-lines file:
    /// per probe its station, share of the half width, the step before's params, its own
    /// params and what it pays.
    #[arg(long, value_name = "FILE")]
    pub landscape: Option<PathBuf>,
    /// The landscape's speed (m/s; default: the action space's top speed).
    #[arg(long, value_name = "MPS")]
    pub landscape_speed: Option<f64>,
    /// The landscape's heading against the centre line (degrees, + = left).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub heading_offset: f64,
}

pub fn run(args: &AuditArgs, out: &mut dyn Write) -> Result<(), String> {
    if !(args.gamma > 0.0 && args.gamma <= 1.0) {
        return Err(format!("--gamma {} must be in (0, 1]", args.gamma));
    }
    let track = load_track_arg(&args.track)?;
    let reward = args.reward.load()?;
    let mut sim = Simulator::new(&track);
    if let Some(path) = &args.action_space {
        sim.action_space = read_action_space(path)?;
    }
    let settings = AuditSettings {
        gamma: args.gamma,
        ..AuditSettings::default()
    };
    let program = reward.program_for(&sim)?;
    let report = audit(&sim, program.as_ref(), None, &settings)
        .map_err(|f| reward::describe_failure(&reward.name, &f))?;
    if let Some(path) = &args.landscape {
        write_landscape(args, &sim, program.as_ref(), &reward.name, path)?;
    }
    let text = if args.json {
        let mut text =
            serde_json::to_string_pretty(&report).map_err(|e| format!("the audit as JSON: {e}"))?;
        text.push('\n');
        text
    } else {
        let mut text = format!(
            "{:<34} {:>10} {:>9} {:>9} {:>11} {:>6} {:>7}\n",
            "behaviour", "return", "per s", "per m", "discounted", "steps", "lap s"
        );
        for name in &report.ranking {
            let Some(b) = report.behaviours.iter().find(|b| &b.name == name) else {
                continue;
            };
            let lap = b.lap_time_s.map_or_else(
                || format!("{:?}", b.status).to_lowercase(),
                |t| format!("{t:.2}"),
            );
            text.push_str(&format!(
                "{:<34} {:>10.3} {:>9.3} {:>9.3} {:>11.3} {:>6} {:>7}\n",
                b.name, b.total, b.return_per_s, b.return_per_m, b.discounted_return, b.steps, lap
            ));
        }
        match report.fast_lap_tau {
            Some(tau) => text.push_str(&format!(
                "Kendall's τ, lap time against discounted return over the laps: {tau:+.2} \
                 (negative: faster laps pay more)\n"
            )),
            None => text.push_str("fewer than two behaviours lapped: no τ\n"),
        }
        for warning in &report.warnings {
            text.push_str(&format!("warning: {warning}\n"));
        }
        text
    };
    out.write_all(text.as_bytes())
        .map_err(|e| format!("could not write the audit: {e}"))
}

/// The landscape of `program` on `sim`, as JSON lines in `path`.
fn write_landscape(
    args: &AuditArgs,
    sim: &Simulator<'_>,
    program: &dyn crate::reward::RewardProgram,
    name: &str,
    path: &std::path::Path,
) -> Result<(), String> {
    let speed_mps = args
        .landscape_speed
        .unwrap_or_else(|| sim.action_space.max_speed_mps());
    if !(speed_mps.is_finite() && speed_mps > 0.0 && args.heading_offset.is_finite()) {
        return Err(format!(
            "--landscape-speed {speed_mps} must be above 0 and --heading-offset finite"
        ));
    }
    let settings = LandscapeSettings {
        speed_mps,
        heading_offset_deg: args.heading_offset,
        ..LandscapeSettings::default()
    };
    let grid = landscape::landscape_grid(sim, &settings);
    let values =
        landscape::pay(program, &grid.probes).map_err(|f| reward::describe_failure(name, &f))?;
    let mut text = String::new();
    for (i, s_m) in grid.stations_m.iter().enumerate() {
        for (j, share) in grid.shares.iter().enumerate() {
            let k = grid.index(i, j);
            let probe = &grid.probes[k];
            let line = serde_json::json!({
                "station_m": s_m,
                "share": share,
                "before": probe.before,
                "params": probe.at,
                "reward": values[k],
            });
            text.push_str(&line.to_string());
            text.push('\n');
        }
    }
    std::fs::write(path, text).map_err(|e| format!("could not write {}: {e}", path.display()))
}
