//! `reward-studio raceline`: the racing line of a track, written as JSON, `.npy` or CSV; and
//! `reward-studio action-space --from-raceline`: the action space its driver needs.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::deepracer::action_fit::{COVER_SPEED_MPS, COVER_STEERING_DEG};
use crate::deepracer::action_space::{Action, ActionSpace, ModelMetadata};
use crate::deepracer::{MAX_SPEED_MPS, MIN_SPEED_MPS};
use crate::drivers::racing_line::{ActionFit, LineActions, line_action_space};
use crate::raceline::file::RacelineFile;
use crate::raceline::{self, CarLimits, LineMethod, LineSettings, Plan};
use crate::sim::car::CarModel;
use crate::sim::{EpisodeSummary, Simulator, Status};
use crate::track::Track;

use super::{load_track_arg, read_action_space};

/// The racing line's flags: which track, and the line on it.
#[derive(Debug, clap::Args)]
pub struct LineArgs {
    /// A built-in track id, or a path to a `.npy` route file or our `.json` track.
    #[arg(long)]
    pub track: String,
    /// Kept from both borders (m); the default keeps all four wheels on the road at any
    /// heading (the wheel centres' circle round the car's centre, 0.1155 m).
    #[arg(long)]
    pub margin: Option<f64>,
    /// `min-time` (the fastest lap of the curvature–length family) or `min-curvature`.
    #[arg(long, value_enum, default_value = "min-time")]
    pub method: LineMethod,
    /// Distance between the line's points (m).
    #[arg(long, default_value_t = raceline::DEFAULT_SPACING_M)]
    pub spacing: f64,
    /// A `model_metadata.json` whose action space sets the top and the lowest speed command
    /// (default: DeepRacer's 0.1–4 m/s).
    #[arg(long)]
    pub action_space: Option<PathBuf>,
}

/// `reward-studio raceline`'s flags.
#[derive(Debug, clap::Args)]
pub struct RacelineArgs {
    #[command(flatten)]
    pub line: LineArgs,
    /// Write the line: `.json`, `.npy` (N×2 points) or `.csv` (x_m, y_m, speed_mps).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A line found: the track, the settings and limits it was found under, and the time it took.
struct Found {
    track: Track,
    settings: LineSettings,
    limits: CarLimits,
    plan: Plan,
    compute_ms: f64,
}

impl LineArgs {
    fn find(&self) -> Result<Found, String> {
        let track = load_track_arg(&self.track)?;
        let limits = car_limits(self.action_space.as_deref())?;
        let settings = LineSettings {
            margin_m: self.margin.unwrap_or_else(raceline::default_margin_m),
            spacing_m: self.spacing,
            method: self.method,
        };
        let started = web_time::Instant::now();
        let plan = raceline::plan(&track, &settings, &limits)
            .map_err(|e| format!("{}: {e}", self.track))?;
        Ok(Found {
            compute_ms: started.elapsed().as_secs_f64() * 1e3,
            track,
            settings,
            limits,
            plan,
        })
    }
}

/// A label column, then the value.
fn row(label: &str, value: String) -> String {
    format!("{label:<16} {value}")
}

/// What every line's report starts with: the track and the line.
fn line_rows(args: &LineArgs, found: &Found) -> Vec<String> {
    vec![
        row("track", args.track.clone()),
        row(
            "line",
            format!(
                "{} ({} points, {:.3} m from the borders)",
                found.settings.method.label(),
                found.plan.line.points_m.len(),
                found.settings.margin_m
            ),
        ),
    ]
}

fn write_rows(out: &mut dyn Write, rows: Vec<String>) -> Result<(), String> {
    rows.into_iter()
        .try_for_each(|text| writeln!(out, "{text}"))
        .map_err(|e| format!("could not write: {e}"))
}

value_enum!(LineMethod { MinTime => "min-time", MinCurvature => "min-curvature" });

/// The car limits for a command range: an action space's, or DeepRacer's whole range.
pub fn car_limits(action_space: Option<&Path>) -> Result<CarLimits, String> {
    let (floor, top) = match action_space {
        Some(path) => {
            let space = read_action_space(path)?;
            (space.min_speed_mps(), space.max_speed_mps())
        }
        None => (MIN_SPEED_MPS, MAX_SPEED_MPS),
    };
    Ok(CarModel::default().limits(floor, top))
}

pub fn run(args: &RacelineArgs, out: &mut dyn Write) -> Result<(), String> {
    let found = args.line.find()?;
    let Found {
        track,
        plan,
        limits,
        ..
    } = &found;
    let file = RacelineFile::of_plan(&args.line.track, plan, limits);
    let (slowest, fastest) = file.speed_range_mps();
    let mut lines = line_rows(&args.line, &found);
    lines.extend([
        row(
            "length",
            format!(
                "{:.2} m (centre line {:.2} m)",
                plan.line.length_m(),
                track.length_m()
            ),
        ),
        row(
            "estimated lap",
            format!(
                "{:.2} s flying, {:.2} s from rest (centre line {:.2} s flying)",
                plan.line.lap_time_secs(),
                plan.line.profile.lap_from_rest_secs,
                plan.centre.lap_time_secs
            ),
        ),
        row("speed command", format!("{slowest:.2}–{fastest:.2} m/s")),
        row("computed in", format!("{:.0} ms", found.compute_ms)),
    ]);
    if let Some(path) = &args.out {
        let bytes = match path.extension().and_then(|e| e.to_str()) {
            Some("json") => file.to_json().into_bytes(),
            Some("npy") => file.to_npy(),
            Some("csv") => file.to_csv().into_bytes(),
            _ => {
                return Err(format!(
                    "{}: write the line as .json, .npy or .csv",
                    path.display()
                ));
            }
        };
        std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        lines.push(row("written", path.display().to_string()));
    }
    write_rows(out, lines)
}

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

pub fn action_space(args: &ActionSpaceArgs, out: &mut dyn Write) -> Result<(), String> {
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
