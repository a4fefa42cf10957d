//! The command-line interface of the native binary (`reward-studio <subcommand>`).

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

/// clap's `ValueEnum` for a core enum (the core does not depend on clap): the variants and
/// the word for each on the command line.
macro_rules! value_enum {
    ($ty:ident { $($variant:ident => $word:literal),+ $(,)? }) => {
        impl clap::ValueEnum for $ty {
            fn value_variants<'a>() -> &'a [Self] {
                &[$($ty::$variant),+]
            }

            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(match self {
                    $($ty::$variant => $word),+
                }))
            }
        }
    };
}

mod analyze;
mod experiment;
mod export;
pub mod figure_png;
mod raceline;
mod reward;
mod train;

pub use reward::{DesignArg, RewardArg};

use crate::deepracer::action_space::ModelMetadata;
use crate::deepracer::simtrace::parse_log;
use crate::drivers::{DriverSpec, Greedy, SpeedChoice};
use crate::reward::Term;
use crate::reward::{FailureKind, RewardFailure, presets};
use crate::sim::Simulator;
use crate::sim::replay::replay;
use crate::track::Track;
use crate::track::catalog;
use crate::train::Algorithm;
use crate::train::ppo::LossType;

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
        /// A built-in track id (`reinvent_base`, `2022_april_open_cw`), or a path to a `.npy` or our `.json` track.
        #[arg(long)]
        track: String,
        #[command(flatten)]
        reward: RewardArg,
        /// A simtrace CSV or a robomaker/simulation log with SIM_TRACE_LOG lines.
        #[arg(long)]
        log: PathBuf,
        /// Where to write the JSON lines (`-` for standard output).
        #[arg(long, default_value = "-")]
        out: PathBuf,
    },
    /// Drive episodes in the simulator and write every step (params, reward, each component,
    /// the car) as JSON lines; a summary of each episode goes to standard error.
    Simulate(SimulateArgs),
    /// Write the paper's five figures, computed by the engine, as PNG and CSV into a folder.
    Figures {
        /// The folder (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// The track of the progress figure's pure-pursuit lap.
        #[arg(long, default_value = "reinvent_base")]
        track: String,
        /// The track of the curvature-weighting figure (default: the built-in track of highest
        /// mean curvature that pure pursuit laps).
        #[arg(long)]
        curvy_track: Option<String>,
    },
    /// Fit the car model to a real log: one-second open-loop predictions of the logged
    /// actions from the logged states, mean and 95th-percentile position error before (plain
    /// kinematic bicycle) and after the fit; `--check` logs are held out and only reported.
    Calibrate {
        /// The log to fit (the README uses the console evaluation CSV).
        #[arg(long)]
        log: PathBuf,
        /// Further logs to report the fitted model on.
        #[arg(long)]
        check: Vec<PathBuf>,
        /// The most objective evaluations of the search.
        #[arg(long, default_value_t = 600)]
        evaluations: usize,
    },
    /// Export a design as a `reward_function.py` for DeepRacer-on-AWS or DRfC (checked against
    /// the validator's rules before it is written), or check any reward file with `--check`.
    Export(export::ExportArgs),
    /// Rewrite a reward file so that the DeepRacer-on-AWS validator accepts it, where a tool
    /// can: unused imports (autoflake), blank lines and whitespace (autopep8). Prints the diff,
    /// writes the file, and names what is left for you (a disallowed import the code uses).
    Fix {
        /// The reward_function.py to fix.
        file: PathBuf,
        /// Where to write the fixed file (`-` for standard output).
        #[arg(long)]
        out: PathBuf,
    },
    /// Train a policy against the design's reward (`--algo cem`: the cross-entropy method, the
    /// fast preview; `--algo ppo`: clipped PPO with the console's hyperparameters); the learning
    /// curve goes to standard error, the policy to `--out`.
    Train(train::TrainArgs),
    /// The paper's experiment: train each design with N seeds, drive each trained policy from
    /// the 20 round-robin starts, and print completion, lap time, mean |Δsteering|,
    /// steering-rate RMS and cross-track RMS per design (mean ± sample standard deviation).
    Experiment(experiment::ExperimentArgs),
    /// Drive episodes with a saved policy and print their metrics.
    Evaluate(train::EvaluateArgs),
    /// List the built-in reward presets, one line each.
    Presets,
    /// Draw a track through control points (a closed centripetal Catmull-Rom spline, as the
    /// app's editor does) and write it as a DeepRacer route file (`.npy`) or our JSON track
    /// (`.json`), by the extension. The checks (crossings, turns too tight at --speed) go to
    /// standard error; the file is written unless the drawing is not a track.
    Draw(DrawArgs),
    /// The racing line of a track: the fastest line the car can hold within the road less a
    /// margin, its speed profile and estimated lap time; prints its length, lap time and speed
    /// range, and writes it as `.json`, `.npy` or `.csv`.
    Raceline(raceline::RacelineArgs),
    /// An action space fitted to the racing line: drive the line once, cluster the (steering,
    /// speed) commands the driver sends into N discrete actions (or continuous ranges), print
    /// them with the share of steps each serves, the coverage and a drive check within them,
    /// and write `model_metadata.json`.
    ActionSpace(raceline::ActionSpaceArgs),
    /// A whole run as downloaded (`.tar.gz`, `.tgz`, `.zip`, a folder, or single logs): the
    /// track it was driven on, its facts (race type, workers, action space, hyperparameters),
    /// the learning curve per iteration — re-scored by `--preset`, `--design` or `--python`
    /// when given — the episodes by start position and the evaluation's lap times.
    Analyze(analyze::AnalyzeArgs),
    /// Print a preset's design JSON (a starting point for `--design FILE`), or check a design
    /// file.
    Design {
        #[command(flatten)]
        design: DesignArg,
    },
}

/// How `train` and `experiment` train: the algorithm and its settings.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct TrainerArgs {
    /// The trainer: `cem` (the fast preview) or `ppo` (DeepRacer-like clipped PPO).
    #[arg(long, value_enum, default_value_t = Algorithm::Cem)]
    pub algo: Algorithm,
    /// Hidden layer sizes, comma-separated (empty: a linear policy; default: none for CEM, 32
    /// for PPO).
    #[arg(long)]
    pub hidden: Option<String>,
    /// The step cap of a training episode (default: 2.5 laps' worth at the top speed).
    #[arg(long)]
    pub max_steps: Option<u32>,
    /// PPO: a DeepRacer `hyperparameters.json` (batch_size, num_epochs, lr, beta_entropy,
    /// discount_factor, loss_type, num_episodes_between_training); the flags below override it.
    #[arg(long)]
    pub hyperparameters: Option<PathBuf>,
    /// PPO: gradient descent batch size (console default 64).
    #[arg(long)]
    pub batch_size: Option<usize>,
    /// PPO: number of epochs (console default 10).
    #[arg(long)]
    pub num_epochs: Option<usize>,
    /// PPO: learning rate (console default 0.0003).
    #[arg(long)]
    pub lr: Option<f64>,
    /// PPO: entropy β (console default 0.01).
    #[arg(long)]
    pub beta_entropy: Option<f64>,
    /// PPO: discount factor (console default 0.999).
    #[arg(long)]
    pub discount_factor: Option<f64>,
    /// PPO: `huber` (console default) or `mse`.
    #[arg(long, value_enum)]
    pub loss_type: Option<LossType>,
    /// PPO: experience episodes between policy updates (console default 20).
    #[arg(long)]
    pub num_episodes_between_training: Option<usize>,
}

/// `--driver`: a driver the flags describe, or a log to replay.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DriverArg {
    PurePursuit,
    Greedy,
    /// Pure pursuit on the racing line at its speed profile.
    RacingLine,
    Replay(PathBuf),
}

fn parse_driver(text: &str) -> Result<DriverArg, String> {
    match text {
        "pure-pursuit" => Ok(DriverArg::PurePursuit),
        "greedy" => Ok(DriverArg::Greedy),
        "racing-line" => Ok(DriverArg::RacingLine),
        _ => match text.strip_prefix("replay:") {
            Some(path) if !path.is_empty() => Ok(DriverArg::Replay(PathBuf::from(path))),
            _ => Err(format!(
                "{text:?} is not a driver: use pure-pursuit, greedy, racing-line or replay:LOG"
            )),
        },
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
            reward,
            log,
            out: out_path,
        } => score(track, &reward.load()?, log, out_path, out),
        CliCommand::Simulate(args) => simulate(args, out),
        CliCommand::Figures {
            out: dir,
            track,
            curvy_track,
        } => figures(dir, track, curvy_track.as_deref(), out),
        CliCommand::Calibrate {
            log,
            check,
            evaluations,
        } => calibrate(log, check, *evaluations, out),
        CliCommand::Export(args) => export::run(args, out),
        CliCommand::Fix {
            file,
            out: out_path,
        } => export::fix(file, out_path, out),
        CliCommand::Train(args) => train::train(args, out),
        CliCommand::Evaluate(args) => train::evaluate(args, out),
        CliCommand::Experiment(args) => experiment::experiment(args, out),
        CliCommand::Draw(args) => draw(args, out),
        CliCommand::Raceline(args) => raceline::run(args, out),
        CliCommand::ActionSpace(args) => raceline::action_space(args, out),
        CliCommand::Analyze(args) => analyze::run(args, out),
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
    // A route file or our JSON track (a drawn one); the error names the file.
    crate::track::file::load(arg, &bytes)
        .map(|named| named.track)
        .map_err(|e| e.to_string())
}

/// The arguments of `reward-studio draw`.
#[derive(Debug, clap::Args)]
pub struct DrawArgs {
    /// A control point `X,Y` or `X,Y,WIDTH` in metres; three or more, in driving order (the
    /// first is the start line).
    #[arg(
        long = "point",
        required = true,
        value_name = "X,Y[,W]",
        allow_hyphen_values = true
    )]
    pub points: Vec<String>,
    /// Road width border to border where a point sets none (m).
    #[arg(long, default_value_t = 0.76)]
    pub width: f64,
    /// Waypoint spacing along the centre line (m).
    #[arg(long, default_value_t = 0.15)]
    pub spacing: f64,
    #[arg(long, default_value = "My track")]
    pub name: String,
    /// The speed of the tight-turn check (m/s).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// The file to write (`.npy` or `.json`).
    #[arg(long)]
    pub out: PathBuf,
}

/// `reward-studio draw`.
fn draw(args: &DrawArgs, out: &mut dyn Write) -> Result<(), String> {
    let DrawArgs {
        points,
        width,
        spacing,
        name,
        speed,
        out: path,
    } = args;
    let mut drawn = crate::track::drawn::DrawnTrack {
        name: name.clone(),
        width_m: *width,
        spacing_m: *spacing,
        ..Default::default()
    };
    for (i, text) in points.iter().enumerate() {
        let values: Result<Vec<f64>, _> = text.split(',').map(|v| v.trim().parse()).collect();
        match values.as_deref() {
            Ok([x, y]) => drawn.push(*x, *y),
            Ok([x, y, w]) => {
                drawn.push(*x, *y);
                drawn.controls[i].width_m = Some(*w);
            }
            _ => {
                return Err(format!(
                    "--point {text:?}: expected X,Y or X,Y,WIDTH in metres"
                ));
            }
        }
    }
    let checked = drawn.polylines().map_err(|e| e.to_string())?.checked(
        crate::sim::car::CarModel::default().max_curvature_per_m(*speed),
        *speed,
    );
    let track = checked.track.map_err(|e| format!("not drivable: {e}"))?;
    let warnings = checked.warnings;
    for warning in &warnings {
        eprintln!("warning: {warning}");
    }
    let is_json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let bytes = if is_json {
        crate::track::file::to_json(name, &track).into_bytes()
    } else {
        crate::track::file::to_npy(&track)
    };
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(
        out,
        "wrote {}: {}, {} warning(s)",
        path.display(),
        track.summary(),
        warnings.len()
    )
    .map_err(|e| format!("could not write: {e}"))
}

/// The arguments of `reward-studio simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// A built-in track id, or a path to a `.npy` route file or our `.json` track.
    #[arg(long)]
    pub track: String,
    #[command(flatten)]
    pub reward: RewardArg,
    /// Who drives: `pure-pursuit` (on the centre line), `racing-line` (pure pursuit on the
    /// racing line at its speed profile, for the car and this action space), `greedy`, or
    /// `replay:LOG` (the poses and actions of a simtrace CSV or simulation log, re-scored).
    #[arg(long, default_value = "pure-pursuit", value_parser = parse_driver)]
    pub driver: DriverArg,
    /// Pure pursuit: the look-ahead distance (m; default 0.5, on the racing line 0.3).
    #[arg(long)]
    pub lookahead: Option<f64>,
    /// The racing-line driver: the share of the car's grip it corners at (0.05–1).
    #[arg(long, default_value_t = crate::raceline::DEFAULT_GRIP_SHARE)]
    pub grip_share: f64,
    /// Pure pursuit: a constant speed (m/s) instead of the curvature speed plan.
    #[arg(long)]
    pub speed: Option<f64>,
    /// Pure pursuit's speed plan: the lateral acceleration allowed (m/s²).
    #[arg(long, default_value_t = 2.0)]
    pub lateral_accel: f64,
    /// A `model_metadata.json` with the action space (default: continuous, 0.5–1 m/s,
    /// ±30°, as in the paper).
    #[arg(long)]
    pub action_space: Option<PathBuf>,
    /// Episodes to run (one reward process: state carries over).
    #[arg(long, default_value_t = 1)]
    pub episodes: usize,
    /// The first start, as a fraction of the lap.
    #[arg(long, default_value_t = 0.0)]
    pub start: f64,
    /// Advance the start by 0.05 of the lap each episode, as DeepRacer training does.
    #[arg(long)]
    pub round_robin: bool,
    /// Drive the track in the other direction (`is_reversed`).
    #[arg(long)]
    pub reverse: bool,
    /// The step cap of an episode.
    #[arg(long, default_value_t = crate::sim::DEFAULT_MAX_STEPS)]
    pub max_steps: u32,
    /// Actuator noise: σ of the executed steering around the command (degrees).
    #[arg(long, default_value_t = 0.0)]
    pub steering_noise: f64,
    /// Seeds the noise (runs are deterministic for a seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the episode summaries as JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Where to write the JSON lines (`-` for standard output).
    #[arg(long, default_value = "-")]
    pub out: PathBuf,
}

fn simulate(args: &SimulateArgs, stdout: &mut dyn Write) -> Result<(), String> {
    let SimulateArgs {
        track,
        reward,
        driver,
        lookahead,
        grip_share,
        speed,
        lateral_accel,
        action_space,
        episodes,
        start,
        round_robin,
        reverse,
        max_steps,
        steering_noise,
        seed,
        json,
        out,
    } = args;
    let track_arg = track;
    let mut track = load_track_arg(track)?;
    if *reverse {
        track = track.reversed();
    }
    let reward = reward.load()?;
    if *driver == DriverArg::Greedy && reward.python_file().is_some() {
        return Err(format!(
            "{}: the greedy driver looks ahead with copies of the reward's state, and a Python \
             module's state cannot be copied; drive with pure-pursuit or replay:LOG",
            reward.name
        ));
    }
    let mut sim = Simulator::new(&track);
    sim.is_reversed = *reverse;
    sim.max_steps = *max_steps;
    sim.steering_noise_deg = *steering_noise;
    sim.seed = *seed;
    if let Some(path) = action_space {
        sim.action_space = read_action_space(path)?;
    }
    let mut run = reward
        .program_for(&sim)?
        .start()
        .map_err(|f| reward::describe_failure(&reward.name, &f))?;
    let advance = if *round_robin {
        crate::sim::replay::ROUND_ROBIN_ADVANCE
    } else {
        0.0
    };
    let runs = match driver {
        DriverArg::Replay(log) => {
            crate::sim::replay::replay_episodes(&track, &read_log(log)?.rows, run.as_mut())
        }
        DriverArg::RacingLine => {
            let line = crate::drivers::racing_line::line_of(&sim)
                .map_err(|e| format!("{track_arg}: {e}"))?;
            let driven =
                line.profile_at_grip(&crate::drivers::racing_line::limits_of(&sim), *grip_share);
            eprintln!(
                "racing line: {:.2} m, estimated lap {:.2} s from rest at the car's grip, \
                 {:.2} s at the {:.0} % the driver corners at",
                line.length_m(),
                line.profile.lap_from_rest_secs,
                driven.lap_from_rest_secs,
                grip_share * 100.0
            );
            let spec = DriverSpec::RacingLine {
                lookahead_m: lookahead.unwrap_or(crate::drivers::racing_line::DEFAULT_LOOKAHEAD_M),
                grip_share: *grip_share,
            };
            let mut driver = spec.build(&sim, Some(&line));
            sim.run_episodes(driver.as_mut(), run.as_mut(), *start, advance, *episodes)
        }
        DriverArg::PurePursuit | DriverArg::Greedy => {
            let spec = if *driver == DriverArg::Greedy {
                DriverSpec::Greedy {
                    horizon_steps: Greedy::default().horizon_steps,
                }
            } else {
                DriverSpec::PurePursuit {
                    lookahead_m: lookahead.unwrap_or(0.5),
                    speed: match speed {
                        Some(speed_mps) => SpeedChoice::Constant {
                            speed_mps: *speed_mps,
                        },
                        None => SpeedChoice::Curvature {
                            max_lateral_accel_mps2: *lateral_accel,
                        },
                    },
                }
            };
            let mut driver = spec.build(&sim, None);
            sim.run_episodes(driver.as_mut(), run.as_mut(), *start, advance, *episodes)
        }
    };
    let mut output = Output::open(out, stdout)?;
    for (episode_index, episode) in runs.iter().enumerate() {
        // The steps before a failed call; the failure itself is the error below.
        for step in episode
            .steps
            .iter()
            .take_while(|s| s.status != crate::sim::Status::RewardError)
        {
            let car = serde_json::json!({
                "x_m": step.car.pose.position_m.x,
                "y_m": step.car.pose.position_m.y,
                "yaw_rad": step.car.pose.yaw_rad,
                "speed_mps": step.car.speed_mps,
                "steering_rad": step.car.steering_rad,
                "time_secs": step.time_secs,
            });
            output.line(&trace_line(
                &step.params,
                step.reward.as_ref(),
                episode_index as i64,
                step.status.label(),
                Some(("car", car)),
            ))?;
        }
    }
    output.finish()?;
    print_summaries(&runs, *json);
    match runs
        .iter()
        .enumerate()
        .find_map(|(k, e)| Some((k, e.failure.as_ref()?)))
    {
        Some((episode, failure)) => Err(format!(
            "episode {episode}: {}",
            reward::describe_failure(&reward.name, failure)
        )),
        None => Ok(()),
    }
}

/// The action space of a `model_metadata.json`; errors name the file.
pub(crate) fn read_action_space(
    path: &Path,
) -> Result<crate::deepracer::action_space::ActionSpace, String> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    Ok(ModelMetadata::from_json(&name, &text)
        .map_err(|e| e.to_string())?
        .action_space)
}

/// Episode summaries on standard error (the trace may be on standard output).
fn print_summaries(episodes: &[crate::sim::Episode], json: bool) {
    if !json {
        eprintln!(
            "{:>3} {:>5} {:<13} {:>5} {:>7} {:>7} {:>9} {:>8} {:>7} {:>11}",
            "ep",
            "start",
            "status",
            "steps",
            "lap s",
            "prog %",
            "|Δsteer|°",
            "xtrack m",
            "speed",
            "reward"
        );
    }
    for (i, episode) in episodes.iter().enumerate() {
        let m = episode.metrics();
        if json {
            let line = serde_json::json!({
                "episode": i,
                "start_fraction": episode.start_fraction,
                "metrics": m,
            });
            eprintln!("{line}");
        } else {
            let lap = m
                .lap_time_secs
                .map_or_else(|| "-".to_owned(), |t| format!("{t:.2}"));
            eprintln!(
                "{i:>3} {:>5.2} {:<13} {:>5} {lap:>7} {:>7.1} {:>9.2} {:>8.3} {:>7.2} {:>11.3}",
                episode.start_fraction,
                m.status.label(),
                m.steps,
                m.completion_pct,
                m.mean_abs_steering_change_deg,
                m.cross_track_rms_m,
                m.mean_speed_mps,
                m.total_reward
            );
        }
    }
}

fn figures(
    dir: &Path,
    track_arg: &str,
    curvy_arg: Option<&str>,
    out: &mut dyn Write,
) -> Result<(), String> {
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

/// A track argument's official name when it is a built-in id.
fn display_name(track_arg: &str) -> String {
    catalog::find(track_arg).map_or_else(|| track_arg.to_owned(), |e| e.display_name())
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

fn read_log(path: &Path) -> Result<crate::deepracer::simtrace::Log, String> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let log = parse_log(&text).map_err(|e| format!("{name}: {e}"))?;
    for skipped in &log.skipped {
        eprintln!("reward-studio: {name}: {skipped} (skipped)");
    }
    Ok(log)
}

fn calibrate(
    log_path: &Path,
    check: &[PathBuf],
    evaluations: usize,
    out: &mut dyn Write,
) -> Result<(), String> {
    use crate::sim::calibration::{
        HORIZON_STEPS, error_stats, fit, kinematic_model, prediction_errors, windows_from_log,
    };
    let windows = windows_from_log(&read_log(log_path)?.rows, HORIZON_STEPS);
    if windows.is_empty() {
        return Err(format!(
            "{}: no stretch of {HORIZON_STEPS} plain steps to fit on",
            log_path.display()
        ));
    }
    let result = fit(&windows, &crate::sim::calibration::fit_start(), evaluations);
    let mut report = vec![serde_json::json!({
        "log": log_path.display().to_string(),
        "role": "fit",
        "kinematic": result.before,
        "fitted": result.after,
        "default_model": error_stats(&prediction_errors(&crate::sim::car::CarModel::default(), &windows)),
    })];
    for path in check {
        let windows = windows_from_log(&read_log(path)?.rows, HORIZON_STEPS);
        report.push(serde_json::json!({
            "log": path.display().to_string(),
            "role": "held out",
            "kinematic": error_stats(&prediction_errors(&kinematic_model(), &windows)),
            "fitted": error_stats(&prediction_errors(&result.model, &windows)),
            "default_model": error_stats(&prediction_errors(&crate::sim::car::CarModel::default(), &windows)),
        }));
    }
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "horizon_steps": HORIZON_STEPS,
        "evaluations": result.evaluations,
        "model": result.model,
        "logs": report,
    }))
    .expect("plain data serialises");
    writeln!(out, "{text}").map_err(|e| format!("could not write: {e}"))
}

fn list_presets(out: &mut dyn Write) -> std::io::Result<()> {
    for preset in presets::PRESETS {
        writeln!(out, "{:<18} {}", preset.name, preset.summary)?;
    }
    Ok(())
}

fn score(
    track_arg: &str,
    reward: &reward::LoadedReward,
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
    let mut output = Output::open(out_path, stdout)?;
    // One run for the whole log: one worker process, its state carried across episodes.
    let mut run = reward
        .program_for(&Simulator::new(&track))?
        .start()
        .map_err(|f| reward::describe_failure(&reward.name, &f))?;
    let replayed = replay(&track, &log.rows);
    // The calls go in chunks (one request each to a Python worker), then the rows are written.
    for chunk in replayed.chunks(SCORE_CHUNK) {
        let called: Vec<&crate::deepracer::params::Params> = chunk
            .iter()
            .filter(|step| !log.rows[step.row].is_prepare_or_pause())
            .map(|step| &step.params)
            .collect();
        let (rewards, failure) = run.call_many(&called);
        let mut rewards = rewards.into_iter();
        for step in chunk {
            let row = &log.rows[step.row];
            // The simulator never calls the reward on prepare (or pause) rows.
            let breakdown = if row.is_prepare_or_pause() {
                None
            } else {
                match rewards.next() {
                    Some(breakdown) => Some(breakdown),
                    None => {
                        output.finish()?;
                        let failure = failure.unwrap_or_else(|| {
                            RewardFailure::new(FailureKind::Runtime, "no reward came back")
                        });
                        return Err(format!(
                            "{name}: line {} (episode {}, steps {}): {}",
                            row.line,
                            row.episode,
                            row.steps,
                            reward::describe_failure(&reward.name, &failure)
                        ));
                    }
                }
            };
            output.line(&trace_line(
                &step.params,
                breakdown.as_ref(),
                row.episode,
                &row.status,
                None,
            ))?;
        }
    }
    output.finish()
}

/// Rows of a log scored per request to the reward's worker.
const SCORE_CHUNK: usize = 512;

/// One step of a trace as a JSON line: the params, the reward (0.0 where the reward function
/// is not called), each enabled term's contribution, the full breakdown, episode and status.
fn trace_line(
    params: &crate::deepracer::params::Params,
    breakdown: Option<&crate::reward::Breakdown>,
    episode: i64,
    status: &str,
    extra: Option<(&str, serde_json::Value)>,
) -> serde_json::Value {
    let components: serde_json::Map<String, serde_json::Value> = breakdown
        .map(|b| {
            Term::ALL
                .iter()
                .filter(|t| b.term(**t).enabled)
                .map(|t| (t.key().to_owned(), b.term(*t).contribution.into()))
                .collect()
        })
        .unwrap_or_default();
    let mut line = serde_json::json!({
        "params": params,
        "reward": breakdown.map_or(0.0, |b| b.total),
        "components": components,
        "breakdown": breakdown,
        "episode": episode,
        "status": status,
    });
    if let Some((key, value)) = extra {
        line[key] = value;
    }
    line
}

/// Standard output or a file, with write errors that name the file.
struct Output<'a> {
    name: String,
    writer: Box<dyn Write + 'a>,
}

impl<'a> Output<'a> {
    fn open(path: &Path, stdout: &'a mut dyn Write) -> Result<Self, String> {
        let name = path.display().to_string();
        let writer: Box<dyn Write + 'a> = if path == Path::new("-") {
            Box::new(stdout)
        } else {
            Box::new(std::io::BufWriter::new(
                std::fs::File::create(path).map_err(|e| format!("{name}: {e}"))?,
            ))
        };
        Ok(Self { name, writer })
    }

    fn line(&mut self, value: &serde_json::Value) -> Result<(), String> {
        writeln!(self.writer, "{value}").map_err(|e| format!("{}: {e}", self.name))
    }

    fn finish(mut self) -> Result<(), String> {
        self.writer
            .flush()
            .map_err(|e| format!("{}: {e}", self.name))
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn trainer(args: &[&str]) -> Result<TrainerArgs, clap::Error> {
        let mut all = vec![
            "reward-studio",
            "train",
            "--track",
            "reinvent_base",
            "--preset",
            "paper",
            "--out",
            "p.json",
        ];
        all.extend_from_slice(args);
        match Cli::try_parse_from(all)?.command {
            Some(CliCommand::Train(args)) => Ok(args.trainer),
            other => panic!("not train: {other:?}"),
        }
    }

    #[test]
    fn the_trainer_and_the_loss_are_parsed_into_their_enums() {
        assert_eq!(trainer(&[]).unwrap().algo, Algorithm::Cem);
        assert_eq!(trainer(&["--algo", "ppo"]).unwrap().algo, Algorithm::Ppo);
        let args = trainer(&["--algo", "ppo", "--loss-type", "mse"]).unwrap();
        assert_eq!(args.loss_type, Some(LossType::MeanSquaredError));
        let e = trainer(&["--algo", "sgd"]).unwrap_err().to_string();
        assert!(
            e.contains("'sgd'") && e.contains("cem") && e.contains("ppo"),
            "{e}"
        );
    }
}
