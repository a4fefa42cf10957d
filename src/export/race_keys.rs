//! What is on the track, in the keys the training targets read (`../shared/TARGETS.md` §1,
//! OBJECTS.md §2.2–2.4): DeepRacer for Cloud's `run.env` (`DR_RACE_TYPE`, `DR_OA_*`,
//! `DR_H2B_*`) and DeepRacer-on-AWS's `CreateModel` race (`raceType` and
//! `objectAvoidanceConfig`, within the limits its API enforces). Each key is written in the
//! unit the simulator reads it in, which is not always the one the targets' documents name.
//!
//! The keys were read from DeepRacer for Cloud's `defaults/template-run.env` and
//! `scripts/training/prepare-config.py`, and from DeepRacer-on-AWS's API model
//! (`source/libs/model/src/main/smithy/types/race.smithy`) and its validation
//! (`source/libs/lambda/src/api/utils/validation.ts`), as TARGETS.md gives them.
//!
//! ```
//! use reward_studio::deepracer::objects::{Obstacles, Scenario};
//! use reward_studio::export::race_keys::{droa_race, drfc_run_env, run_env_text};
//! let boxes = Scenario { obstacles: Some(Obstacles::default()), bots: None };
//! let text = run_env_text(&drfc_run_env(&boxes));
//! assert!(text.contains("DR_RACE_TYPE=OBJECT_AVOIDANCE\n"));
//! assert!(text.contains("DR_OA_OBJECT_POSITIONS=\"0.15,1;0.3,-1;0.45,1\"\n"));
//! let droa = droa_race(&boxes).unwrap();
//! assert_eq!(droa.json["objectAvoidanceConfig"]["numberOfObjects"], 3);
//! ```

use serde_json::{Value, json};

use crate::deepracer::objects::{Bots, FixedObstacle, ObstacleLayout, Obstacles, Scenario};

/// One line of `run.env`: the key, its value as the file writes it, and what it means.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvLine {
    pub key: &'static str,
    pub value: String,
    /// A comment for the file: the unit and what the simulator does with it.
    pub note: &'static str,
}

/// The `run.env` lines of `scenario`: the race type, and the keys of its boxes or its bots
/// (DeepRacer for Cloud reads the `DR_OA_*` keys only for object avoidance and the
/// `DR_H2B_*` keys only for head-to-bot, so the other kind's are left out).
pub fn drfc_run_env(scenario: &Scenario) -> Vec<EnvLine> {
    let mut lines = vec![EnvLine {
        key: "DR_RACE_TYPE",
        value: scenario.race_type().code().to_owned(),
        note: "TIME_TRIAL, OBJECT_AVOIDANCE or HEAD_TO_BOT",
    }];
    match (&scenario.bots, &scenario.obstacles) {
        (Some(bots), _) if bots.count > 0 => lines.extend(bot_lines(bots)),
        (_, Some(obstacles)) => lines.extend(obstacle_lines(obstacles)),
        _ => {}
    }
    lines
}

fn obstacle_lines(obstacles: &Obstacles) -> Vec<EnvLine> {
    let (count, positions, randomize) = match &obstacles.layout {
        ObstacleLayout::Fixed { positions } => (positions.len(), positions_text(positions), false),
        ObstacleLayout::Even => (obstacles.count, String::new(), false),
        ObstacleLayout::Random => (obstacles.count, String::new(), true),
    };
    vec![
        EnvLine {
            key: "DR_OA_NUMBER_OF_OBSTACLES",
            value: count.to_string(),
            note: "boxes (with positions, their number)",
        },
        EnvLine {
            key: "DR_OA_MIN_DISTANCE_BETWEEN_OBSTACLES",
            value: number(obstacles.min_gap_pct),
            note: "per cent of the centre line, not metres (DRfC's reference says metres); \
                   the simulator shrinks it at every reset",
        },
        EnvLine {
            key: "DR_OA_RANDOMIZE_OBSTACLE_LOCATIONS",
            value: if randomize { "True" } else { "False" }.to_owned(),
            note: "True: a new random layout every episode (False with no positions: evenly \
                   spaced); unset, DRfC defaults to True",
        },
        EnvLine {
            key: "DR_OA_IS_OBSTACLE_BOT_CAR",
            value: "False".to_owned(),
            note: "boxes, not parked cars",
        },
        EnvLine {
            key: "DR_OA_OBSTACLE_TYPE",
            value: "box_obstacle".to_owned(),
            note: "the box model: 0.4 × 0.3 m, a 0.5 × 0.4 m crash rectangle",
        },
        EnvLine {
            key: "DR_OA_OBJECT_POSITIONS",
            value: if positions.is_empty() {
                String::new()
            } else {
                format!("\"{positions}\"")
            },
            note: "fraction of the centre line from waypoint 0, lane (-1 outside, 1 inside); \
                   quoted, since run.env is shell",
        },
    ]
}

fn bot_lines(bots: &Bots) -> Vec<EnvLine> {
    let flag = |on: bool| if on { "True" } else { "False" }.to_owned();
    vec![
        EnvLine {
            key: "DR_H2B_NUMBER_OF_BOT_CARS",
            value: bots.count.to_string(),
            note: "bot cars",
        },
        EnvLine {
            key: "DR_H2B_BOT_CAR_SPEED",
            value: number(bots.speed_mps),
            note: "m/s of centre line (slower over the ground on the inner lane)",
        },
        EnvLine {
            key: "DR_H2B_MIN_DISTANCE_BETWEEN_BOT_CARS",
            value: number(bots.min_gap_m),
            note: "metres of centre line (not the obstacles' per cent)",
        },
        EnvLine {
            key: "DR_H2B_RANDOMIZE_BOT_CAR_LOCATIONS",
            value: flag(bots.randomize),
            note: "True: a random start every episode",
        },
        EnvLine {
            key: "DR_H2B_IS_LANE_CHANGE",
            value: flag(bots.lane_change),
            note: "the bots change lanes",
        },
        EnvLine {
            key: "DR_H2B_LOWER_LANE_CHANGE_TIME",
            value: number(bots.lane_change_secs[0]),
            note: "s of cruise between lane changes, at least",
        },
        EnvLine {
            key: "DR_H2B_UPPER_LANE_CHANGE_TIME",
            value: number(bots.lane_change_secs[1]),
            note: "s of cruise between lane changes, at most",
        },
        EnvLine {
            key: "DR_H2B_LANE_CHANGE_DISTANCE",
            value: number(bots.lane_change_distance_m),
            note: "m of centre line a lane change covers (it takes that over the speed)",
        },
        EnvLine {
            key: "DR_H2B_BOT_CAR_PENALTY",
            value: number(bots.penalty_secs),
            note: "s every bot freezes after one runs into the car's back: no penalty on the car \
                   (unset, 2.0)",
        },
    ]
}

/// `run.env` text of `lines`: each key after its comment.
pub fn run_env_text(lines: &[EnvLine]) -> String {
    lines
        .iter()
        .map(|line| format!("# {}\n{}={}\n", line.note, line.key, line.value))
        .collect()
}

/// DeepRacer-on-AWS's `CreateModel` race: the members of `trainingConfig` a scenario sets,
/// and what it takes of the scenario with a change of meaning.
#[derive(Clone, Debug, PartialEq)]
pub struct DroaRace {
    /// `{"raceType": …}`, with `"objectAvoidanceConfig"` for object avoidance.
    pub json: Value,
    /// What DeepRacer-on-AWS will do differently from the preview (its random layout's gap,
    /// say).
    pub warnings: Vec<String>,
}

/// DeepRacer-on-AWS's limits on boxes (TARGETS.md §2, OBJECTS.md §2.3).
pub const DROA_MAX_OBJECTS: usize = 6;
pub const DROA_FIRST_FRACTION: f64 = 0.07;
pub const DROA_LAST_FRACTION: f64 = 0.90;
pub const DROA_LEAST_SPACING: f64 = 0.13;

/// The race of `scenario` as DeepRacer-on-AWS takes it, or every reason it cannot: it trains
/// no head-to-bot race, no evenly spaced layout, 1 to 6 boxes, and fixed positions from 7 %
/// to 90 % of the lap at least 13 % apart.
pub fn droa_race(scenario: &Scenario) -> Result<DroaRace, Vec<String>> {
    if scenario.bots.as_ref().is_some_and(|b| b.count > 0) {
        return Err(vec![
            "DeepRacer-on-AWS trains time trials and object avoidance only: a head-to-bot race \
             needs DeepRacer for Cloud"
                .to_owned(),
        ]);
    }
    let Some(obstacles) = &scenario.obstacles else {
        return Ok(DroaRace {
            json: json!({ "raceType": "TIME_TRIAL" }),
            warnings: Vec::new(),
        });
    };
    let mut problems = Vec::new();
    let mut warnings = Vec::new();
    let (count, positions) = match &obstacles.layout {
        ObstacleLayout::Fixed { positions } => (positions.len(), positions.clone()),
        ObstacleLayout::Random => {
            if obstacles.min_gap_pct != 2.0 {
                warnings.push(format!(
                    "DeepRacer-on-AWS does not set the random layout's gap: it is 2 % of the \
                     centre line there, not {} %",
                    number(obstacles.min_gap_pct)
                ));
            }
            (obstacles.count, Vec::new())
        }
        ObstacleLayout::Even => {
            problems.push(
                "DeepRacer-on-AWS has no evenly spaced layout: choose fixed positions or a \
                 random layout"
                    .to_owned(),
            );
            (obstacles.count, Vec::new())
        }
    };
    if !(1..=DROA_MAX_OBJECTS).contains(&count) {
        problems.push(format!(
            "DeepRacer-on-AWS takes 1 to {DROA_MAX_OBJECTS} boxes, not {count}"
        ));
    }
    let mut fractions: Vec<f64> = positions.iter().map(|p| p.fraction).collect();
    fractions.sort_by(f64::total_cmp);
    if let (Some(first), Some(last)) = (fractions.first(), fractions.last())
        && (*first < DROA_FIRST_FRACTION || *last > DROA_LAST_FRACTION)
    {
        problems.push(format!(
            "DeepRacer-on-AWS places boxes from {DROA_FIRST_FRACTION} to \
             {DROA_LAST_FRACTION} of the lap; these run from {} to {}",
            number(*first),
            number(*last)
        ));
    }
    if let Some(pair) = fractions
        .windows(2)
        .find(|pair| pair[1] - pair[0] < DROA_LEAST_SPACING - 1e-12)
    {
        problems.push(format!(
            "DeepRacer-on-AWS keeps boxes {DROA_LEAST_SPACING} of the lap apart at least; \
             {} and {} are {} apart",
            number(pair[0]),
            number(pair[1]),
            number(pair[1] - pair[0])
        ));
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    let object_positions: Vec<Value> = positions
        .iter()
        .map(|p| json!({ "laneNumber": p.lane.code(), "trackPercentage": p.fraction }))
        .collect();
    let mut config = json!({ "numberOfObjects": count });
    if !object_positions.is_empty() {
        config["objectPositions"] = Value::Array(object_positions);
    }
    Ok(DroaRace {
        json: json!({ "raceType": "OBJECT_AVOIDANCE", "objectAvoidanceConfig": config }),
        warnings,
    })
}

/// `OBJECT_POSITIONS` as DeepRacer for Cloud writes it: `fraction,lane` entries joined by `;`.
fn positions_text(positions: &[FixedObstacle]) -> String {
    positions
        .iter()
        .map(|p| format!("{},{}", number(p.fraction), p.lane.code()))
        .collect::<Vec<_>>()
        .join(";")
}

/// A number as the simulator's keys take it: the shortest text that reads back to it, with a
/// decimal point on a whole number of a float key ("2.0").
pub(crate) fn number(value: f64) -> String {
    let text = value.to_string();
    if text.contains(['.', 'e', 'E']) || !value.is_finite() {
        text
    } else {
        format!("{text}.0")
    }
}
