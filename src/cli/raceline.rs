//! `reward-studio raceline`: the racing line of a track, written as JSON, `.npy` or CSV (its
//! flags, [`LineArgs`], are `action-space`'s too).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::deepracer::{MAX_SPEED_MPS, MIN_SPEED_MPS};
use crate::raceline::file::RacelineFile;
use crate::raceline::{self, CarLimits, LineMethod, LineSettings, Plan};
use crate::sim::car::CarModel;
use crate::track::Track;

use super::inputs::{load_track_arg, read_action_space};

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
    /// `min-time` (the fastest lap of the curvature–length family, or K1999's line where
    /// that is faster), `min-curvature`, or `k1999` (Coulom's smoothing alone).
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
    /// Print a Markdown table of the estimated flying laps of the centre line, K1999's line,
    /// the curvature–length family's and the line kept; `--track all` for every built-in
    /// track.
    #[arg(long, conflicts_with = "out")]
    pub compare: bool,
}

/// A line found: the track, the settings and limits it was found under, and the time it took.
pub(super) struct Found {
    pub(super) track: Track,
    settings: LineSettings,
    pub(super) limits: CarLimits,
    pub(super) plan: Plan,
    compute_ms: f64,
}

impl LineArgs {
    pub(super) fn find(&self) -> Result<Found, String> {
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
pub(super) fn row(label: &str, value: String) -> String {
    format!("{label:<16} {value}")
}

/// What every line's report starts with: the track and the line.
pub(super) fn line_rows(args: &LineArgs, found: &Found) -> Vec<String> {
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

pub(super) fn write_rows(out: &mut dyn Write, rows: Vec<String>) -> Result<(), String> {
    rows.into_iter()
        .try_for_each(|text| writeln!(out, "{text}"))
        .map_err(|e| format!("could not write: {e}"))
}

value_enum!(LineMethod { MinTime => "min-time", MinCurvature => "min-curvature", K1999 => "k1999" });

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
    if args.compare {
        return compare(&args.line, out);
    }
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
        row("found by", tried_label(plan)),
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

/// Which method's line was kept, and the others' laps.
fn tried_label(plan: &Plan) -> String {
    let kept = plan.line.method;
    let others: Vec<String> = plan
        .tried
        .iter()
        .filter(|(method, _)| *method != kept)
        .map(|(method, lap)| match lap {
            Ok(secs) => format!("{} {secs:.3} s", method.label()),
            Err(e) => format!("{}: {e}", method.label()),
        })
        .collect();
    if others.is_empty() {
        kept.label().to_owned()
    } else {
        format!("{} (also tried: {})", kept.label(), others.join(", "))
    }
}

/// `--compare`: one row a track of the laps each method makes, and a summary.
fn compare(args: &LineArgs, out: &mut dyn Write) -> Result<(), String> {
    let tracks: Vec<String> = if args.track == "all" {
        crate::track::catalog::entries()
            .iter()
            .map(|e| e.file_stem.to_owned())
            .collect()
    } else {
        vec![args.track.clone()]
    };
    let mut rows = vec![
        "| track | centre line | K1999 | curvature–length | kept | kept / K1999 | kept / centre |"
            .to_owned(),
        "|---|---|---|---|---|---|---|".to_owned(),
    ];
    let mut ratios = Vec::new();
    let mut k1999_kept = 0;
    for track in &tracks {
        let one = LineArgs {
            track: track.clone(),
            margin: args.margin,
            method: LineMethod::MinTime,
            spacing: args.spacing,
            action_space: args.action_space.clone(),
        };
        let found = match one.find() {
            Ok(found) => found,
            Err(e) => {
                rows.push(format!("| {track} | {e} | | | | | |"));
                continue;
            }
        };
        let plan = &found.plan;
        let lap = |method: LineMethod| match plan.tried_lap(method) {
            Some(Ok(secs)) => format!("{secs:.3} s"),
            Some(Err(e)) => format!("none ({e})"),
            None => "—".to_owned(),
        };
        let kept = plan.line.lap_time_secs();
        let ratio = match plan.tried_lap(LineMethod::K1999) {
            Some(Ok(k1999)) => Some(kept / k1999),
            _ => None,
        };
        ratios.extend(ratio);
        k1999_kept += usize::from(plan.line.method == LineMethod::K1999);
        rows.push(format!(
            "| {track} | {:.3} s | {} | {} | {kept:.3} s ({}) | {} | {:.3} |",
            plan.centre.lap_time_secs,
            lap(LineMethod::K1999),
            lap(LineMethod::MinTime),
            if plan.line.method == LineMethod::K1999 {
                "K1999"
            } else {
                "curvature–length"
            },
            ratio.map_or("—".to_owned(), |r| format!("{r:.4}")),
            kept / plan.centre.lap_time_secs,
        ));
    }
    if !ratios.is_empty() {
        ratios.sort_by(f64::total_cmp);
        rows.push(String::new());
        rows.push(format!(
            "kept / K1999 over {} tracks: best {:.4}, median {:.4}, worst {:.4}; K1999's line \
             kept on {k1999_kept} (where the curvature–length family's laps slower or fails)",
            ratios.len(),
            ratios[0],
            ratios[ratios.len() / 2],
            ratios[ratios.len() - 1],
        ));
    }
    write_rows(out, rows)
}
