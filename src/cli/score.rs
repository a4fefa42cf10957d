//! `reward-studio score`: re-score a real log, row by row.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::inputs::{Output, load_track_arg, read_log, trace_line};
use crate::cli::reward::{self, RewardArg};
use crate::reward::{FailureKind, RewardFailure};
use crate::sim::Simulator;
use crate::sim::replay::replay;

/// The arguments of `reward-studio score`.
#[derive(Debug, clap::Args)]
pub struct ScoreArgs {
    /// A built-in track id (`reinvent_base`, `2022_april_open_cw`), or a path to a `.npy` or our `.json` track.
    #[arg(long)]
    pub track: String,
    #[command(flatten)]
    pub reward: RewardArg,
    /// A simtrace CSV or a robomaker/simulation log with SIM_TRACE_LOG lines.
    #[arg(long)]
    pub log: PathBuf,
    /// Where to write the JSON lines (`-` for standard output).
    #[arg(long, default_value = "-")]
    pub out: PathBuf,
}

/// `reward-studio score`: every row's params rebuilt, the reward called on each (not on
/// PREPARE rows), one JSON line per row.
pub fn run(args: &ScoreArgs, stdout: &mut dyn Write) -> Result<(), String> {
    let reward = args.reward.load()?;
    let track = load_track_arg(&args.track)?;
    let name = args.log.display();
    let log = read_log(&args.log)?;
    let mut output = Output::open(&args.out, stdout)?;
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
