//! `reward-studio simulate`: drive episodes and write every step.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::inputs::{
    Output, load_track_arg, print_summaries, read_action_space, read_log, trace_line,
};
use crate::cli::reward::{self, RewardArg};
use crate::cli::scenario::ScenarioArgs;
use crate::deepracer::objects::{ObjectKind, Scene};
use crate::drivers::{DriverSpec, Greedy, SpeedChoice};
use crate::policy::{Policy, PolicyDriver};
use crate::sim::Simulator;

/// `--driver`: a driver the flags describe, or a log to replay.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DriverArg {
    PurePursuit,
    Greedy,
    /// Pure pursuit on the racing line at its speed profile.
    RacingLine,
    Replay(PathBuf),
    /// A policy file written by `train`.
    Policy(PathBuf),
}

fn parse_driver(text: &str) -> Result<DriverArg, String> {
    match text {
        "pure-pursuit" => Ok(DriverArg::PurePursuit),
        "greedy" => Ok(DriverArg::Greedy),
        "racing-line" => Ok(DriverArg::RacingLine),
        _ => match (text.strip_prefix("replay:"), text.strip_prefix("policy:")) {
            (Some(path), _) if !path.is_empty() => Ok(DriverArg::Replay(PathBuf::from(path))),
            (_, Some(path)) if !path.is_empty() => Ok(DriverArg::Policy(PathBuf::from(path))),
            _ => Err(format!(
                "{text:?} is not a driver: use pure-pursuit, greedy, racing-line, replay:LOG or \
                 policy:FILE"
            )),
        },
    }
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
    /// racing line at its speed profile, for the car and this action space), `greedy`,
    /// `replay:LOG` (the poses and actions of a simtrace CSV or simulation log, re-scored), or
    /// `policy:FILE` (a policy written by `train`, in its own action space).
    #[arg(long, default_value = "pure-pursuit", value_parser = parse_driver)]
    pub driver: DriverArg,
    /// Pure pursuit: the look-ahead distance (m; default 0.5, on the racing line 0.35).
    #[arg(long)]
    pub lookahead: Option<f64>,
    /// The greedy driver: how many steps ahead it sums the reward of each action (1–10).
    #[arg(long, default_value_t = Greedy::default().horizon_steps,
          value_parser = clap::value_parser!(u32).range(1..=10))]
    pub horizon: u32,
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
    /// Object avoidance: pure pursuit drives the centre line through the boxes instead of
    /// steering into the free lane round each (and so crashes into the first lane box).
    #[arg(long)]
    pub no_object_planning: bool,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print the episode summaries as JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Where to write the JSON lines (`-` for standard output).
    #[arg(long, default_value = "-")]
    pub out: PathBuf,
}

/// The objects of a step as the simulator holds their poses, for a trace line: a box heads
/// along its lane, a bot along its path, and a bot's speed is `BOT_CAR_SPEED`.
fn objects_json(scene: Option<&Scene>) -> serde_json::Value {
    let Some(scene) = scene else {
        return serde_json::Value::Array(Vec::new());
    };
    scene
        .objects()
        .iter()
        .map(|o| {
            let (kind, speed) = match o.kind {
                ObjectKind::Box => ("box", 0.0),
                ObjectKind::BotCar => ("bot_car", scene.bot_speed_mps().unwrap_or(0.0)),
            };
            serde_json::json!({
                "kind": kind,
                "x": o.pose.position_m.x,
                "y": o.pose.position_m.y,
                "heading": o.pose.yaw_rad,
                "speed": speed,
            })
        })
        .collect()
}

pub fn run(args: &SimulateArgs, stdout: &mut dyn Write) -> Result<(), String> {
    let SimulateArgs {
        track,
        reward,
        driver,
        lookahead,
        horizon,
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
        ..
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
    args.scenario.apply(&mut sim, *seed)?;
    if let Some(path) = action_space {
        sim.action_space = read_action_space(path)?;
    }
    let policy = match driver {
        DriverArg::Policy(path) => {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
            let policy = Policy::from_json(&name, &text).map_err(|e| e.to_string())?;
            if action_space.is_some() && sim.action_space != policy.action_head {
                return Err(format!(
                    "{name}: the policy acts in its own action space; leave out --action-space"
                ));
            }
            sim.action_space = policy.action_head.clone();
            Some(policy)
        }
        _ => None,
    };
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
            // A fixed layout is put back on the track; others cannot be (the logs hold no
            // object poses).
            let scene = crate::sim::replay::replay_scene(&track, &sim.scenario())
                .map_err(|why| format!("--driver replay: {why}; give --obstacle-positions"))?;
            crate::sim::replay::replay_episodes_in(
                &track,
                &read_log(log)?.rows,
                run.as_mut(),
                scene.as_ref(),
            )
        }
        DriverArg::Policy(_) => {
            let policy = policy.as_ref().expect("read above");
            let mut driver = PolicyDriver::new(policy, &track);
            sim.run_episodes(&mut driver, run.as_mut(), *start, advance, *episodes)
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
                    horizon_steps: *horizon,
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
                    avoid_objects: !args.no_object_planning,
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
            let mut line = trace_line(
                &step.params,
                step.reward.as_ref(),
                episode_index as i64,
                step.status.label(),
                Some(("car", car)),
            );
            line["objects"] = objects_json(step.scene.as_deref());
            output.line(&line)?;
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
