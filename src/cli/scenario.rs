//! The race-type flags of `simulate`, `train`, `evaluate` and `race`: the scenario the
//! simulator drives in (OBJECTS.md gives the keys, defaults and units).

use crate::deepracer::objects::{Bots, FixedObstacle, ObstacleLayout, Obstacles, Scenario};
use crate::sim::Simulator;

/// The race type and its settings, as flags.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct ScenarioArgs {
    /// The race type: time-trial, object-avoidance (boxes on the track) or head-to-bot (bot
    /// cars on their lanes); OBJECTS.md.
    #[arg(long, value_enum, default_value_t = RaceTypeArg::TimeTrial)]
    pub race_type: RaceTypeArg,
    /// Object avoidance: NUMBER_OF_OBSTACLES, evenly spaced on alternating lanes unless
    /// --obstacle-positions or --randomize-obstacles says otherwise.
    #[arg(long, default_value_t = 3)]
    pub obstacles: usize,
    /// Object avoidance: OBJECT_POSITIONS, "fraction,lane;…" (a fraction of the centre line
    /// from waypoint 0; lane -1 the outer lane, 1 the inner), e.g. "0.15,1;0.3,-1;0.45,1".
    #[arg(long, value_name = "F,L;…", allow_hyphen_values = true)]
    pub obstacle_positions: Option<String>,
    /// Object avoidance: RANDOMIZE_OBSTACLE_LOCATIONS, a new layout every episode, drawn from
    /// --seed (the simulator's own is unseeded).
    #[arg(long, conflicts_with = "obstacle_positions")]
    pub randomize_obstacles: bool,
    /// Object avoidance: MIN_DISTANCE_BETWEEN_OBSTACLES, per cent of the centre line (not
    /// metres); the simulator shrinks it at every reset (OBJECTS.md §4.5).
    #[arg(long, default_value_t = 2.0)]
    pub obstacle_gap_pct: f64,
    /// Head-to-bot: NUMBER_OF_BOT_CARS, evenly spaced from --bot-gap on alternating lanes
    /// unless --randomize-bots.
    #[arg(long, default_value_t = 3)]
    pub bots: usize,
    /// Head-to-bot: BOT_CAR_SPEED, the rate of each bot's centre-line distance (m/s).
    #[arg(long, default_value_t = 0.2)]
    pub bot_speed: f64,
    /// Head-to-bot: MIN_DISTANCE_BETWEEN_BOT_CARS (metres of centre line).
    #[arg(long, default_value_t = 2.0)]
    pub bot_gap: f64,
    /// Head-to-bot: RANDOMIZE_BOT_CAR_LOCATIONS, a random start every episode, from --seed.
    #[arg(long)]
    pub randomize_bots: bool,
    /// Head-to-bot: IS_LANE_CHANGE, the bots change lanes.
    #[arg(long)]
    pub lane_change: bool,
    /// Head-to-bot: LOWER_LANE_CHANGE_TIME,UPPER_LANE_CHANGE_TIME, the cruise between lane
    /// changes (s).
    #[arg(long, value_name = "LOWER,UPPER", default_value = "3,5")]
    pub lane_change_secs: String,
    /// Head-to-bot: LANE_CHANGE_DISTANCE, the centre line a lane change covers (m).
    #[arg(long, default_value_t = 1.0)]
    pub lane_change_distance: f64,
    /// Head-to-bot: PENALTY_SECONDS, how long all bots freeze after one hits the car from
    /// behind (s).
    #[arg(long, default_value_t = 2.0)]
    pub bot_penalty: f64,
}

impl ScenarioArgs {
    /// Put the flags' boxes or bots on `sim`'s track; random layouts are drawn from `seed`.
    pub fn apply(&self, sim: &mut Simulator<'_>, seed: u64) -> Result<(), String> {
        let scenario = self.scenario(seed)?;
        sim.obstacles = scenario.obstacles;
        sim.bots = scenario.bots;
        Ok(())
    }

    /// What the flags put on the track; random layouts are drawn from `seed`.
    pub fn scenario(&self, seed: u64) -> Result<Scenario, String> {
        Ok(Scenario {
            obstacles: obstacles_of(self, seed)?,
            bots: bots_of(self, seed)?,
        })
    }
}

/// `--race-type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RaceTypeArg {
    TimeTrial,
    ObjectAvoidance,
    HeadToBot,
}

/// The obstacles the flags describe (object avoidance only).
fn obstacles_of(args: &ScenarioArgs, seed: u64) -> Result<Option<Obstacles>, String> {
    if args.race_type != RaceTypeArg::ObjectAvoidance {
        return Ok(None);
    }
    let layout = match &args.obstacle_positions {
        Some(text) => ObstacleLayout::Fixed {
            positions: text
                .split(';')
                .map(|entry| {
                    FixedObstacle::parse(entry).map_err(|e| format!("--obstacle-positions: {e}"))
                })
                .collect::<Result<_, _>>()?,
        },
        None if args.randomize_obstacles => ObstacleLayout::Random,
        None => ObstacleLayout::Even,
    };
    if !(args.obstacle_gap_pct.is_finite() && args.obstacle_gap_pct >= 0.0) {
        return Err(format!(
            "--obstacle-gap-pct {} is not a share of the centre line (0 or more per cent)",
            args.obstacle_gap_pct
        ));
    }
    Ok(Some(Obstacles {
        count: args.obstacles,
        layout,
        min_gap_pct: args.obstacle_gap_pct,
        shrinking_gap: true,
        seed,
    }))
}

/// The bots the flags describe (head-to-bot only).
fn bots_of(args: &ScenarioArgs, seed: u64) -> Result<Option<Bots>, String> {
    if args.race_type != RaceTypeArg::HeadToBot {
        return Ok(None);
    }
    let positive = |name: &str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(format!("--{name} {value} must be a positive number"))
        }
    };
    let lane_change_secs = match args
        .lane_change_secs
        .split(',')
        .map(|part| part.trim().parse::<f64>())
        .collect::<Result<Vec<_>, _>>()
    {
        Ok(pair) if pair.len() == 2 && pair.iter().all(|s| s.is_finite() && *s >= 0.0) => {
            [pair[0], pair[1]]
        }
        _ => {
            return Err(format!(
                "--lane-change-secs {:?} is not LOWER,UPPER in seconds (e.g. 3,5)",
                args.lane_change_secs
            ));
        }
    };
    Ok(Some(Bots {
        count: args.bots,
        speed_mps: positive("bot-speed", args.bot_speed)?,
        min_gap_m: positive("bot-gap", args.bot_gap)?,
        randomize: args.randomize_bots,
        lane_change: args.lane_change,
        lane_change_secs,
        lane_change_distance_m: positive("lane-change-distance", args.lane_change_distance)?,
        penalty_secs: if args.bot_penalty.is_finite() && args.bot_penalty >= 0.0 {
            args.bot_penalty
        } else {
            return Err(format!(
                "--bot-penalty {} must be 0 s or more",
                args.bot_penalty
            ));
        },
        seed,
    }))
}
