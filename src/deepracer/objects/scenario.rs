//! What is on the track as the simulator's keys describe it (OBJECTS.md §2.1): an
//! object-avoidance scenario's obstacles (how many, their layout, the minimum gap, a seed for
//! random layouts), the bots beside them, and the race type they make.

use serde::{Deserialize, Serialize};

use crate::track::Track;
use crate::util::rng::SplitMix64;

use super::bots::Bots;
use super::keys::{Scene, TrackTables, boxes_on};
use super::lanes::Lane;
use super::layout::{self, FixedObstacle};

/// Where the obstacles go.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ObstacleLayout {
    /// `OBJECT_POSITIONS`: the entries in their order (the count is their number).
    Fixed { positions: Vec<FixedObstacle> },
    /// Neither positions nor `RANDOMIZE_OBSTACLE_LOCATIONS`: evenly spaced, alternating lanes
    /// from the inner one.
    Even,
    /// `RANDOMIZE_OBSTACLE_LOCATIONS`: a new layout every episode.
    Random,
}

/// The obstacles of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Obstacles {
    /// `NUMBER_OF_OBSTACLES` (a fixed layout counts its entries instead).
    pub count: usize,
    pub layout: ObstacleLayout,
    /// `MIN_DISTANCE_BETWEEN_OBSTACLES`: per cent of the centre line's length (not metres),
    /// the first box's distance in the even layout and the least gap of the random one.
    pub min_gap_pct: f64,
    /// The simulator's bug (OBJECTS.md §4.5): the gap is rescaled at every reset, so it shrinks
    /// episode by episode on every track shorter than 100 m. Episode `i` is laid out after
    /// `i + 1` rescalings, the fewest the simulator makes (it makes at least two before the
    /// first episode and about one per episode after). Off: every episode uses the first
    /// call's gap.
    pub shrinking_gap: bool,
    /// Seeds the random layouts: episode `i` draws from the seed and `i`, so a run repeats
    /// (the simulator's own generator is unseeded: its layouts cannot be repeated).
    pub seed: u64,
}

impl Default for Obstacles {
    /// DeepRacer-on-AWS's default for a new model: three boxes at 0.15 inside, 0.30 outside
    /// and 0.45 inside.
    fn default() -> Self {
        Self {
            count: 3,
            layout: ObstacleLayout::Fixed {
                positions: [
                    (0.15, Lane::Inner),
                    (0.30, Lane::Outer),
                    (0.45, Lane::Inner),
                ]
                .map(|(fraction, lane)| FixedObstacle { fraction, lane })
                .to_vec(),
            },
            min_gap_pct: 2.0,
            shrinking_gap: true,
            seed: 0,
        }
    }
}

impl Obstacles {
    /// The obstacles' centre-line distances and lanes in episode `episode` of a run on a
    /// track `length_m` long, in list order.
    pub fn positions(&self, length_m: f64, episode: u64) -> Vec<(f64, Lane)> {
        let calls = if self.shrinking_gap {
            u32::try_from(episode.saturating_add(1)).unwrap_or(u32::MAX)
        } else {
            1
        };
        let gap_m = layout::spacing_m(self.min_gap_pct, length_m, calls);
        match &self.layout {
            ObstacleLayout::Fixed { positions } => positions
                .iter()
                .map(|p| (p.fraction * length_m, p.lane))
                .collect(),
            ObstacleLayout::Even => layout::even(self.count, gap_m, length_m),
            ObstacleLayout::Random => {
                let mut rng = SplitMix64::new(
                    self.seed ^ episode.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15),
                );
                layout::random(self.count, gap_m, length_m, &mut rng)
            }
        }
    }

    /// The boxes of episode `episode` on `track`.
    pub fn scene(&self, track: &Track, episode: u64) -> Scene {
        self.scene_on(track, &TrackTables::new(track), episode)
    }

    /// [`Self::scene`] with the track's tables already built.
    pub fn scene_on(&self, track: &Track, tables: &TrackTables, episode: u64) -> Scene {
        let positions = self.positions(track.length_m(), episode);
        Scene::with_inner_side(
            track,
            boxes_on(track, &tables.lanes, &positions),
            None,
            &tables.inner_side,
        )
    }
}

/// DeepRacer's race types (the simulator only labels its video with the name: the objects
/// come from the counts, OBJECTS.md §1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RaceType {
    #[default]
    TimeTrial,
    ObjectAvoidance,
    HeadToBot,
}

impl RaceType {
    /// The name the simulator's `RACE_TYPE` and DRfC's `DR_RACE_TYPE` use.
    pub fn code(self) -> &'static str {
        match self {
            Self::TimeTrial => "TIME_TRIAL",
            Self::ObjectAvoidance => "OBJECT_AVOIDANCE",
            Self::HeadToBot => "HEAD_TO_BOT",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Self::TimeTrial => "Time trial",
            Self::ObjectAvoidance => "Object avoidance",
            Self::HeadToBot => "Head-to-bot",
        }
    }
}

/// What is on the track besides the racecar: boxes, bots, both (a hand-written YAML can mix
/// them), or nothing (a time trial).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Scenario {
    pub obstacles: Option<Obstacles>,
    pub bots: Option<Bots>,
}

/// The simulator's keys of a scenario (OBJECTS.md §2.1), in the order a reader lists them.
pub const SIM_KEYS: [&str; 15] = [
    "NUMBER_OF_OBSTACLES",
    "OBJECT_POSITIONS",
    "MIN_DISTANCE_BETWEEN_OBSTACLES",
    "RANDOMIZE_OBSTACLE_LOCATIONS",
    "IS_OBSTACLE_BOT_CAR",
    "OBSTACLE_TYPE",
    "NUMBER_OF_BOT_CARS",
    "MIN_DISTANCE_BETWEEN_BOT_CARS",
    "RANDOMIZE_BOT_CAR_LOCATIONS",
    "BOT_CAR_SPEED",
    "IS_LANE_CHANGE",
    "LOWER_LANE_CHANGE_TIME",
    "UPPER_LANE_CHANGE_TIME",
    "LANE_CHANGE_DISTANCE",
    "PENALTY_SECONDS",
];

/// SIM's `str2bool`: only "true" and "false" (any case) are read as such; any other
/// non-empty string is returned as it is, and so counts as true ("0", "no", "False ").
///
/// ```
/// use reward_studio::deepracer::objects::scenario::str2bool;
/// assert!(!str2bool("False") && !str2bool("false") && str2bool("TRUE"));
/// assert!(str2bool("0") && str2bool("no") && !str2bool(""));
/// ```
pub fn str2bool(text: &str) -> bool {
    match text.to_ascii_lowercase().as_str() {
        "true" => true,
        "false" => false,
        other => !other.is_empty(),
    }
}

impl Scenario {
    /// The race type its objects make: bots make head-to-bot, boxes object avoidance.
    pub fn race_type(&self) -> RaceType {
        if self.bots.as_ref().is_some_and(|b| b.count > 0) {
            RaceType::HeadToBot
        } else if self.obstacles.is_some() {
            RaceType::ObjectAvoidance
        } else {
            RaceType::TimeTrial
        }
    }

    /// The scenario the simulator builds from its keys (`key` → the value as text, as a log
    /// or a YAML states it), with its conversions: obstacles when `NUMBER_OF_OBSTACLES` > 0
    /// or `OBJECT_POSITIONS` is not empty, bots when `NUMBER_OF_BOT_CARS` > 0, each missing
    /// key at its default. `OBJECT_POSITIONS` is the entries joined by ";". An entry or
    /// number the simulator could not read is an error naming the key.
    pub fn from_sim_keys(get: &dyn Fn(&str) -> Option<String>) -> Result<Self, String> {
        fn number<T: std::str::FromStr>(
            get: &dyn Fn(&str) -> Option<String>,
            key: &str,
            default: T,
        ) -> Result<T, String> {
            match get(key) {
                None => Ok(default),
                Some(text) => text
                    .trim()
                    .parse()
                    .map_err(|_| format!("{key}: {text:?} is not a number the simulator reads")),
            }
        }
        let flag = |key: &str| get(key).is_some_and(|v| str2bool(v.trim()));
        let positions: Vec<FixedObstacle> = match get("OBJECT_POSITIONS") {
            Some(text) => text
                .split(';')
                .filter(|entry| !entry.trim().is_empty())
                .map(|entry| {
                    FixedObstacle::parse(entry).map_err(|e| format!("OBJECT_POSITIONS: {e}"))
                })
                .collect::<Result<_, _>>()?,
            None => Vec::new(),
        };
        let count: usize = number(get, "NUMBER_OF_OBSTACLES", 0)?;
        let min_gap_pct: f64 = number(get, "MIN_DISTANCE_BETWEEN_OBSTACLES", 2.0)?;
        let obstacles = (count > 0 || !positions.is_empty()).then(|| Obstacles {
            count: if positions.is_empty() {
                count
            } else {
                positions.len()
            },
            layout: if !positions.is_empty() {
                ObstacleLayout::Fixed { positions }
            } else if flag("RANDOMIZE_OBSTACLE_LOCATIONS") {
                ObstacleLayout::Random
            } else {
                ObstacleLayout::Even
            },
            min_gap_pct,
            shrinking_gap: true,
            seed: 0,
        });
        let defaults = Bots::default();
        let bot_count: usize = number(get, "NUMBER_OF_BOT_CARS", 0)?;
        let bots = if bot_count > 0 {
            Some(Bots {
                count: bot_count,
                speed_mps: number(get, "BOT_CAR_SPEED", defaults.speed_mps)?,
                min_gap_m: number(get, "MIN_DISTANCE_BETWEEN_BOT_CARS", defaults.min_gap_m)?,
                randomize: flag("RANDOMIZE_BOT_CAR_LOCATIONS"),
                lane_change: flag("IS_LANE_CHANGE"),
                lane_change_secs: [
                    number(get, "LOWER_LANE_CHANGE_TIME", defaults.lane_change_secs[0])?,
                    number(get, "UPPER_LANE_CHANGE_TIME", defaults.lane_change_secs[1])?,
                ],
                lane_change_distance_m: number(
                    get,
                    "LANE_CHANGE_DISTANCE",
                    defaults.lane_change_distance_m,
                )?,
                penalty_secs: number(get, "PENALTY_SECONDS", defaults.penalty_secs)?,
                seed: 0,
            })
        } else {
            None
        };
        Ok(Self { obstacles, bots })
    }

    /// One line for a person: what is on the track.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if let Some(o) = &self.obstacles {
            let layout = match &o.layout {
                ObstacleLayout::Fixed { positions } => format!(
                    "at {}",
                    positions
                        .iter()
                        .map(|p| format!(
                            "{:.2} {}",
                            p.fraction,
                            match p.lane {
                                Lane::Inner => "inside",
                                Lane::Outer => "outside",
                            }
                        ))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                ObstacleLayout::Even => format!("evenly spaced from {} %", o.min_gap_pct),
                ObstacleLayout::Random => format!("random, {} % apart at least", o.min_gap_pct),
            };
            parts.push(format!("{} box(es) {layout}", o.count));
        }
        if let Some(b) = &self.bots {
            parts.push(format!(
                "{} bot(s) at {} m/s{}",
                b.count,
                b.speed_mps,
                if b.lane_change {
                    format!(
                        ", changing lanes every {}–{} s over {} m",
                        b.lane_change_secs[0], b.lane_change_secs[1], b.lane_change_distance_m
                    )
                } else {
                    String::new()
                }
            ));
        }
        if parts.is_empty() {
            "nothing on the track".to_owned()
        } else {
            parts.join("; ")
        }
    }
}

/// A race as a user sets it up: its type, and the settings of both kinds of object, kept
/// while the other type is chosen. [`Race::scenario`] is what goes on the track.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Race {
    pub race_type: RaceType,
    pub obstacles: Obstacles,
    pub bots: Bots,
}

/// The most objects of each kind a race may hold (DeepRacer-on-AWS allows 6 boxes; DRfC
/// takes any number, and the track runs out of room long before this).
pub const MAX_OBJECTS: usize = 20;

impl Race {
    /// What its type puts on the track.
    pub fn scenario(&self) -> Scenario {
        Scenario {
            obstacles: (self.race_type == RaceType::ObjectAvoidance)
                .then(|| self.obstacles.clone()),
            bots: (self.race_type == RaceType::HeadToBot).then(|| self.bots.clone()),
        }
    }

    /// The race a scenario is (the settings it lacks at their defaults).
    pub fn of(scenario: &Scenario) -> Self {
        Self {
            race_type: scenario.race_type(),
            obstacles: scenario.obstacles.clone().unwrap_or_default(),
            bots: scenario.bots.clone().unwrap_or_default(),
        }
    }

    /// Whether every setting is one the simulator can run: `Err((field, why))` names the first
    /// that is not.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let fail = |field: &str, why: String| Err((field.to_owned(), why));
        let o = &self.obstacles;
        if o.count > MAX_OBJECTS {
            return fail(
                "obstacles.count",
                format!("{} boxes: at most {MAX_OBJECTS}", o.count),
            );
        }
        if let ObstacleLayout::Fixed { positions } = &o.layout {
            if positions.len() > MAX_OBJECTS {
                return fail(
                    "obstacles.layout.positions",
                    format!("{} boxes: at most {MAX_OBJECTS}", positions.len()),
                );
            }
            if let Some(p) = positions
                .iter()
                .find(|p| !(0.0..=1.0).contains(&p.fraction))
            {
                return fail(
                    "obstacles.layout.positions",
                    format!("{} is not a fraction of the lap (0 to 1)", p.fraction),
                );
            }
        }
        if !(o.min_gap_pct.is_finite() && o.min_gap_pct >= 0.0) {
            return fail(
                "obstacles.min_gap_pct",
                format!("{} is not 0 % or more", o.min_gap_pct),
            );
        }
        let b = &self.bots;
        if b.count > MAX_OBJECTS {
            return fail(
                "bots.count",
                format!("{} bots: at most {MAX_OBJECTS}", b.count),
            );
        }
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                fail(field, format!("{v} is not a positive number"))
            }
        };
        positive("bots.speed_mps", b.speed_mps)?;
        positive("bots.min_gap_m", b.min_gap_m)?;
        positive("bots.lane_change_distance_m", b.lane_change_distance_m)?;
        let [lower, upper] = b.lane_change_secs;
        if !(lower.is_finite() && upper.is_finite() && 0.0 <= lower && lower <= upper) {
            return fail(
                "bots.lane_change_secs",
                format!("[{lower}, {upper}] is not a window of seconds, the lower first"),
            );
        }
        if !(b.penalty_secs.is_finite() && b.penalty_secs >= 0.0) {
            return fail(
                "bots.penalty_secs",
                format!("{} is not 0 s or more", b.penalty_secs),
            );
        }
        Ok(())
    }
}
