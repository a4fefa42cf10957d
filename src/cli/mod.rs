//! The command-line interface of the native binary (`reward-studio <subcommand>`).

use std::io::Write;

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

mod action_space;
mod analyze;
mod audit;
mod bundle;
mod calibrate;
mod draw;
mod evaluate;
mod experiment;
mod export;
pub mod figure_png;
mod figures;
mod fix;
mod inputs;
mod presets;
mod race;
mod raceline;
mod reward;
mod scenario;
mod score;
mod simulate;
mod tracks;
mod train;

pub use inputs::load_track_arg;
pub use reward::{DesignArg, RewardArg};
pub use train::TrainerArgs;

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
    Tracks(tracks::TracksArgs),
    /// Re-score a real log: rebuild every row's params from the track and the logged state,
    /// run the reward on it, and write one JSON object per row.
    Score(score::ScoreArgs),
    /// Drive episodes in the simulator and write every step (params, reward, each component,
    /// the car) as JSON lines; a summary of each episode goes to standard error.
    Simulate(simulate::SimulateArgs),
    /// Write the paper's five figures, computed by the engine, as PNG and CSV into a folder.
    Figures(figures::FiguresArgs),
    /// Fit the car model to a real log: one-second open-loop predictions of the logged
    /// actions from the logged states, mean and 95th-percentile position error before (plain
    /// kinematic bicycle) and after the fit; `--check` logs are held out and only reported.
    Calibrate(calibrate::CalibrateArgs),
    /// Export a design as a `reward_function.py` for DeepRacer-on-AWS or DRfC (checked against
    /// the validator's rules before it is written), or check any reward file with `--check`.
    Export(export::ExportArgs),
    /// Rewrite a reward file so that the DeepRacer-on-AWS validator accepts it, where a tool
    /// can: unused imports (autoflake), blank lines and whitespace (autopep8). Prints the diff,
    /// writes the file, and names what is left for you (a disallowed import the code uses).
    Fix(fix::FixArgs),
    /// Train a policy against the design's reward (`--algo cem`: the cross-entropy method, the
    /// fast preview; `--algo ppo`: clipped PPO with the console's hyperparameters); the learning
    /// curve goes to standard error, the policy to `--out`.
    Train(train::TrainArgs),
    /// The paper's experiment: train each design with N seeds, drive each trained policy from
    /// the 20 round-robin starts, and print completion, lap time, mean |Δsteering|,
    /// steering-rate RMS and cross-track RMS per design (mean ± sample standard deviation).
    Experiment(experiment::ExperimentArgs),
    /// Drive episodes with a saved policy and print their metrics.
    Evaluate(evaluate::EvaluateArgs),
    /// List the built-in reward presets, one line each.
    Presets,
    /// Draw a track through control points (a closed centripetal Catmull-Rom spline, as the
    /// app's editor does) and write it as a DeepRacer route file (`.npy`) or our JSON track
    /// (`.json`), by the extension. The checks (crossings, turns too tight at --speed) go to
    /// standard error; the file is written unless the drawing is not a track.
    Draw(draw::DrawArgs),
    /// The racing line of a track: the fastest line the car can hold within the road less a
    /// margin, its speed profile and estimated lap time; prints its length, lap time and speed
    /// range, and writes it as `.json`, `.npy` or `.csv`.
    Raceline(raceline::RacelineArgs),
    /// An action space fitted to the racing line: drive the line once, cluster the (steering,
    /// speed) commands the driver sends into N discrete actions (or continuous ranges), print
    /// them with the share of steps each serves, the coverage and a drive check within them,
    /// and write `model_metadata.json`.
    ActionSpace(action_space::ActionSpaceArgs),
    /// A whole run as downloaded (`.tar.gz`, `.tgz`, `.zip`, a folder, or single logs): the
    /// track it was driven on, its facts (race type, workers, action space, hyperparameters),
    /// the learning curve per iteration — re-scored by `--preset`, `--design` or `--python`
    /// when given — the episodes by start position and the evaluation's lap times.
    Analyze(analyze::AnalyzeArgs),
    /// The race the flags describe (`--race-type`, `--obstacles`, `--bots`, … as `simulate`
    /// takes them) in the keys a training target reads: `--for drfc` prints `run.env` lines
    /// (`DR_RACE_TYPE`, `DR_OA_*`, `DR_H2B_*`) in the units the simulator reads them in;
    /// `--for droa` prints DeepRacer-on-AWS's `raceType` and `objectAvoidanceConfig`, or why
    /// it cannot train the race (its limits: 1–6 boxes, 7–90 % of the lap, 13 % apart).
    Race(race::RaceArgs),
    /// What a reward pays for before any training: a battery of behaviours (the fast lap,
    /// the centre line at constant speeds, the crawl, weaving, the border lines, running off at
    /// 90 % and 50 %, standing still) driven from the start line and scored by the reward,
    /// ranked by discounted return, with a warning for each trap and Kendall's τ between lap
    /// time and discounted return.
    Audit(audit::AuditArgs),
    /// Hand a training to the real trainers: `--for drfc` writes a DeepRacer for Cloud
    /// experiment folder (run.env with every template key, system.env's DR_WORKERS and
    /// DR_EXPERIMENT_NAME, custom_files/ with reward_function.py, model_metadata.json and
    /// hyperparameters.json, a README with the commands); `--for droa` writes
    /// DeepRacer-on-AWS's CreateModel request body and the same files. A folder, or a `.zip`
    /// with `--out NAME.zip`; what a target cannot take is refused with its limit named.
    Bundle(bundle::BundleArgs),
    /// Print a preset's design JSON (a starting point for `--design FILE`), or check a design
    /// file.
    Design(DesignArg),
}

/// Run a subcommand, writing its output to `out`. Errors are returned as text for `main` to
/// print once.
pub fn run(command: &CliCommand, out: &mut dyn Write) -> Result<(), String> {
    match command {
        CliCommand::Tracks(args) => tracks::run(args, out),
        CliCommand::Score(args) => score::run(args, out),
        CliCommand::Simulate(args) => simulate::run(args, out),
        CliCommand::Figures(args) => figures::run(args, out),
        CliCommand::Calibrate(args) => calibrate::run(args, out),
        CliCommand::Export(args) => export::run(args, out),
        CliCommand::Fix(args) => fix::run(args, out),
        CliCommand::Train(args) => train::run(args, out),
        CliCommand::Experiment(args) => experiment::run(args, out),
        CliCommand::Evaluate(args) => evaluate::run(args, out),
        CliCommand::Presets => presets::run(out),
        CliCommand::Draw(args) => draw::run(args, out),
        CliCommand::Raceline(args) => raceline::run(args, out),
        CliCommand::Race(args) => race::run(args, out),
        CliCommand::Audit(args) => audit::run(args, out),
        CliCommand::Bundle(args) => bundle::run(args, out),
        CliCommand::ActionSpace(args) => action_space::run(args, out),
        CliCommand::Analyze(args) => analyze::run(args, out),
        CliCommand::Design(args) => presets::design(args, out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::Algorithm;
    use crate::train::ppo::LossType;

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
        assert_eq!(args.ppo.loss_type, Some(LossType::MeanSquaredError));
        let e = trainer(&["--algo", "sgd"]).unwrap_err().to_string();
        assert!(
            e.contains("'sgd'") && e.contains("cem") && e.contains("ppo"),
            "{e}"
        );
    }
}
