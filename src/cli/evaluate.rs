//! `reward-studio evaluate`: drive episodes with a saved policy.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::inputs::{load_track_arg, print_summaries};
use crate::cli::reward::{describe_failure, load_named, load_python};
use crate::cli::scenario::ScenarioArgs;
use crate::policy::Policy;
use crate::sim::Simulator;

/// The arguments of `reward-studio evaluate`.
#[derive(Debug, clap::Args)]
pub struct EvaluateArgs {
    /// A built-in track id, or a path to a `.npy` route file or our `.json` track.
    #[arg(long)]
    pub track: String,
    /// A policy JSON written by `train`.
    #[arg(long)]
    pub policy: PathBuf,
    /// Episodes, from starts evenly spread over the lap.
    #[arg(long, default_value_t = 4)]
    pub episodes: usize,
    /// The design whose reward is reported (default: the paper preset).
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// Report the reward of your own `reward_function.py` instead.
    #[arg(long, value_name = "FILE.py", conflicts_with = "preset")]
    pub python: Option<PathBuf>,
    /// The step cap of an episode.
    #[arg(long, default_value_t = crate::sim::DEFAULT_MAX_STEPS)]
    pub max_steps: u32,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Seeds random layouts of boxes or bots.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// NUMBER_OF_RESETS: as DeepRacer's evaluation, a crash into a box pauses the car for
    /// --collision-penalty and restarts it --reset-behind metres behind the box on the other
    /// lane, this many times an episode (0: a crash ends it, as in training). An off-track
    /// still ends the episode.
    #[arg(long, default_value_t = 0)]
    pub resets: u32,
    /// COLLISION_PENALTY: the pause after a crash, with --resets (s; DRfC 5, DeepRacer-on-AWS's
    /// race form 1).
    #[arg(long, default_value_t = 5.0)]
    pub collision_penalty: f64,
    /// RESET_BEHIND_DIST: how far behind the box the car restarts, with --resets (m).
    #[arg(long, default_value_t = 1.0)]
    pub reset_behind: f64,
    /// Print the summaries as JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `reward-studio evaluate`: drive a saved policy and print its episodes' summaries.
pub fn run(args: &EvaluateArgs, _out: &mut dyn Write) -> Result<(), String> {
    let EvaluateArgs {
        track,
        policy,
        episodes,
        preset,
        python,
        max_steps,
        scenario,
        seed,
        resets,
        collision_penalty,
        reset_behind,
        json,
    } = args;
    for (flag, value) in [
        ("--collision-penalty", *collision_penalty),
        ("--reset-behind", *reset_behind),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(format!("{flag} {value} must be 0 or more"));
        }
    }
    let track = load_track_arg(track)?;
    let name = policy.display().to_string();
    let text = std::fs::read_to_string(policy).map_err(|e| format!("{name}: {e}"))?;
    let policy = Policy::from_json(&name, &text).map_err(|e| e.to_string())?;
    let reward = match python {
        Some(path) => load_python(path)?,
        None => load_named(preset)?,
    };
    let mut sim = Simulator::new(&track);
    sim.action_space = policy.action_head.clone();
    sim.max_steps = *max_steps;
    scenario.apply(&mut sim, *seed)?;
    sim.crash_resets = (*resets > 0).then_some(crate::sim::CrashResets {
        resets: *resets,
        penalty_secs: *collision_penalty,
        behind_m: *reset_behind,
    });
    let runs = crate::train::experiment::evaluate(
        &sim,
        &policy,
        reward.program_for(&sim)?.as_ref(),
        (*episodes).max(1),
    )
    .map_err(|failure| describe_failure(&reward.name, &failure))?;
    print_summaries(&runs, *json);
    Ok(())
}
