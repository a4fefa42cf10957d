//! `reward-studio action-space --from-raceline`: the action space the racing line's driver
//! needs.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::raceline::{LineArgs, line_rows, row, write_rows};
use crate::deepracer::action_fit::{COVER_SPEED_MPS, COVER_STEERING_DEG};
use crate::deepracer::action_space::{Action, ActionSpace, ModelMetadata};
use crate::drivers::racing_line::{ActionFit, LineActions, line_action_space};
use crate::raceline;
use crate::sim::{EpisodeSummary, Simulator, Status};

/// `reward-studio action-space`'s flags.
#[derive(Debug, clap::Args)]
pub struct ActionSpaceArgs {
    #[command(flatten)]
    pub line: LineArgs,
    /// Fit the action space to the commands the racing-line driver sends over a lap (the
    /// only source so far; say it, so that others can come).
    #[arg(long)]
    pub from_raceline: bool,
    /// The number of discrete actions (2–30).
    #[arg(long, default_value_t = 15, conflicts_with = "continuous")]
    pub actions: usize,
    /// Fit continuous ranges holding every command instead of discrete actions.
    #[arg(long)]
    pub continuous: bool,
    /// The share of the car's grip the driver corners at (0.05–1).
    #[arg(long, default_value_t = raceline::DEFAULT_GRIP_SHARE)]
    pub grip_share: f64,
    /// Write the action space as a `model_metadata.json`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `reward-studio action-space --from-raceline`: the fit, its coverage and drive check.
pub fn run(args: &ActionSpaceArgs, out: &mut dyn Write) -> Result<(), String> {
    if !args.from_raceline {
        return Err(
            "say where the actions come from: --from-raceline (the racing-line driver's \
             commands over a lap)"
                .to_owned(),
        );
    }
    let found = args.line.find()?;
    let sim = Simulator::new(&found.track);
    let fit = ActionFit::new(args.continuous, args.actions);
    let fitted = line_action_space(&sim, &found.plan.line, &found.limits, args.grip_share, fit)
        .map_err(|e| format!("{}: {e}", args.line.track))?;
    let mut lines = line_rows(&args.line, &found);
    lines.extend(fitted_rows(&fitted));
    if let Some(path) = &args.out {
        std::fs::write(path, ModelMetadata::new(fitted.space.clone()).to_json())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        lines.push(row("written", path.display().to_string()));
    }
    write_rows(out, lines)?;
    if fitted.fitted_lap.status != Status::LapComplete {
        eprintln!(
            "warning: within this action space the racing-line driver does not lap ({} at \
             {:.0} %); more actions follow the line closer",
            fitted.fitted_lap.status.label(),
            fitted.fitted_lap.completion_pct
        );
    }
    Ok(())
}

/// The report of a fitted action space: the lap it came from, the actions with the share
/// of steps each serves, the coverage and the drive check.
fn fitted_rows(fitted: &LineActions) -> Vec<String> {
    let lap = |summary: &EpisodeSummary| match summary.lap_time_secs() {
        Some(secs) => format!("{} steps, {secs:.2} s", summary.steps),
        None => format!(
            "{} at {:.0} % after {} steps",
            summary.status.label(),
            summary.completion_pct,
            summary.steps
        ),
    };
    let span = |f: fn(&Action) -> f64| {
        let values = fitted.commands.iter().map(f);
        let low = values.clone().fold(f64::INFINITY, f64::min);
        (low, values.fold(f64::NEG_INFINITY, f64::max))
    };
    let (steer_low, steer_high) = span(|a| a.steering_angle_deg);
    let (speed_low, speed_high) = span(|a| a.speed_mps);
    let mut lines = vec![row(
        "driven lap",
        format!(
            "{} (steering {steer_low:.1}…{steer_high:.1}°, speed {speed_low:.2}–{speed_high:.2} m/s)",
            lap(&fitted.free_lap)
        ),
    )];
    match &fitted.space {
        ActionSpace::Discrete { actions } => {
            lines.push(row(
                "action space",
                format!("{} discrete actions", actions.len()),
            ));
            lines.push(format!(
                "{:>4} {:>10} {:>8} {:>8}",
                "#", "steering", "speed", "steps"
            ));
            let total = fitted.commands.len().max(1) as f64;
            for (i, (action, used)) in actions.iter().zip(&fitted.usage).enumerate() {
                lines.push(format!(
                    "{i:>4} {:>9.1}° {:>8.2} {:>7.1}%",
                    action.steering_angle_deg,
                    action.speed_mps,
                    100.0 * *used as f64 / total
                ));
            }
        }
        ActionSpace::Continuous {
            speed_mps,
            steering_angle_deg,
        } => lines.push(row(
            "action space",
            format!(
                "continuous, steering {}…{}°, speed {}–{} m/s",
                steering_angle_deg.low, steering_angle_deg.high, speed_mps.low, speed_mps.high
            ),
        )),
    }
    let c = &fitted.coverage;
    lines.push(row(
        "coverage",
        format!(
            "{:.0} % of the steps within {COVER_STEERING_DEG}° and {COVER_SPEED_MPS} m/s of an \
             action (mean error {:.1}° and {:.2} m/s, worst {:.1}° and {:.2} m/s)",
            100.0 * c.share(),
            c.mean_steering_error_deg,
            c.mean_speed_error_mps,
            c.max_steering_error_deg,
            c.max_speed_error_mps
        ),
    ));
    let check = match (
        fitted.fitted_lap.lap_time_secs(),
        fitted.free_lap.lap_time_secs(),
    ) {
        (Some(fitted_secs), Some(free_secs)) => format!(
            "{} ({:+.1} % on the driven lap)",
            lap(&fitted.fitted_lap),
            100.0 * (fitted_secs / free_secs - 1.0)
        ),
        _ => lap(&fitted.fitted_lap),
    };
    lines.push(row("drive check", check));
    lines
}
