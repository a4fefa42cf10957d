//! Action spaces and `model_metadata.json` (DEEPRACER.md §8): discrete lists and continuous
//! ranges with the console's validation limits, DeepRacer's mapping of a policy output onto
//! them, and reading and writing the file with errors that name the file and the field.
//!
//! ```
//! use reward_studio::deepracer::action_space::{ActionSpace, ModelMetadata};
//! let grid = ActionSpace::discrete_grid(30.0, 5, 1.0, 2);
//! let ActionSpace::Discrete { actions } = &grid else { unreachable!() };
//! assert_eq!(actions.len(), 10);
//! assert_eq!((actions[0].steering_angle_deg, actions[0].speed_mps), (-30.0, 0.5));
//! assert_eq!((actions[9].steering_angle_deg, actions[9].speed_mps), (30.0, 1.0));
//!
//! let json = ModelMetadata::new(grid.clone()).to_json();
//! assert_eq!(ModelMetadata::from_json("m.json", &json).unwrap().action_space, grid);
//! ```

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::deepracer::{MAX_SPEED_MPS, MAX_STEERING_DEG, MIN_SPEED_MPS};

/// One commanded action: what `params["steering_angle"]` and `params["speed"]` report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Action {
    pub steering_angle_deg: f64,
    pub speed_mps: f64,
}

/// The scales that make a degree of steering and a metre per second of speed comparable:
/// the whole steering range (60°) and the whole speed range (3.9 m/s) count the same.
pub const STEERING_SCALE_DEG: f64 = 60.0;
pub const SPEED_SCALE_MPS: f64 = 3.9;

impl Action {
    /// The squared distance to `other` with both axes over their whole range
    /// ([`STEERING_SCALE_DEG`], [`SPEED_SCALE_MPS`]); infinite when either is NaN.
    ///
    /// ```
    /// use reward_studio::deepracer::action_space::Action;
    /// let a = Action { steering_angle_deg: 0.0, speed_mps: 1.0 };
    /// let b = Action { steering_angle_deg: 30.0, speed_mps: 1.0 };
    /// assert_eq!(a.scaled_distance2(b), 0.25);
    /// ```
    pub fn scaled_distance2(&self, other: Action) -> f64 {
        let ds = (self.steering_angle_deg - other.steering_angle_deg) / STEERING_SCALE_DEG;
        let dv = (self.speed_mps - other.speed_mps) / SPEED_SCALE_MPS;
        let d2 = ds * ds + dv * dv;
        if d2.is_nan() { f64::INFINITY } else { d2 }
    }
}

/// A closed range `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub low: f64,
    pub high: f64,
}

impl Interval {
    /// PPO's mapping of a network output a ∈ [−1, 1]: low + (a + 1)·(high − low)/2.
    pub fn from_unit(&self, a: f64) -> f64 {
        let a = if a.is_finite() {
            a.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        self.low + (a + 1.0) * (self.high - self.low) / 2.0
    }

    pub fn clamp(&self, x: f64) -> f64 {
        if x.is_finite() {
            x.clamp(self.low, self.high)
        } else {
            0.5 * (self.low + self.high)
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ActionSpace {
    Discrete {
        actions: Vec<Action>,
    },
    Continuous {
        speed_mps: Interval,
        steering_angle_deg: Interval,
    },
}

pub use ActionSpace::{Continuous, Discrete};

impl Default for ActionSpace {
    /// The paper's experiment: continuous, speed 0.5–1 m/s, steering ±30°.
    fn default() -> Self {
        Continuous {
            speed_mps: Interval {
                low: 0.5,
                high: 1.0,
            },
            steering_angle_deg: Interval {
                low: -30.0,
                high: 30.0,
            },
        }
    }
}

/// The console's discrete limits.
pub const MIN_DISCRETE_ACTIONS: usize = 2;
pub const MAX_DISCRETE_ACTIONS: usize = 30;

impl ActionSpace {
    /// One line for people: `discrete, 21 actions` or `continuous, 0.5–1 m/s, -30–30°`.
    ///
    /// ```
    /// use reward_studio::deepracer::action_space::ActionSpace;
    /// assert_eq!(ActionSpace::default().summary(), "continuous, 0.5–1 m/s, -30–30°");
    /// ```
    pub fn summary(&self) -> String {
        match self {
            Discrete { actions } => format!("discrete, {} actions", actions.len()),
            Continuous {
                speed_mps,
                steering_angle_deg,
            } => format!(
                "continuous, {}–{} m/s, {}–{}°",
                speed_mps.low, speed_mps.high, steering_angle_deg.low, steering_angle_deg.high
            ),
        }
    }

    /// The console's generator: `n_steer` evenly spaced angles on [−max, max] × speeds
    /// `max_speed·i/n_speed` (i = 1…n_speed), steering-major.
    pub fn discrete_grid(
        max_steering_deg: f64,
        n_steer: usize,
        max_speed_mps: f64,
        n_speed: usize,
    ) -> Self {
        let mut actions = Vec::with_capacity(n_steer * n_speed);
        for i in 0..n_steer {
            let steering = if n_steer == 1 {
                0.0
            } else {
                -max_steering_deg + 2.0 * max_steering_deg * i as f64 / (n_steer - 1) as f64
            };
            for j in 1..=n_speed {
                actions.push(Action {
                    steering_angle_deg: steering,
                    speed_mps: max_speed_mps * j as f64 / n_speed as f64,
                });
            }
        }
        Discrete { actions }
    }

    /// The index of the discrete action nearest `wanted` ([`Action::scaled_distance2`], the
    /// first of equals); `None` for a continuous space.
    pub fn nearest_index(&self, wanted: Action) -> Option<usize> {
        let Discrete { actions } = self else {
            return None;
        };
        // Each cost once (`min_by` worked out both sides of every comparison). Costs are never
        // NaN or −0, so `<` orders them as `total_cmp` does, and a strict `<` keeps the first.
        let mut best: Option<(usize, f64)> = None;
        for (i, action) in actions.iter().enumerate() {
            let cost = action.scaled_distance2(wanted);
            if best.is_none_or(|(_, least)| cost < least) {
                best = Some((i, cost));
            }
        }
        best.map(|(i, _)| i)
    }

    /// The action closest to `wanted`: the nearest discrete action
    /// ([`Action::scaled_distance2`]), or `wanted` clipped into the ranges.
    pub fn nearest(&self, wanted: Action) -> Action {
        match self {
            Discrete { actions } => self.nearest_index(wanted).map_or(wanted, |i| actions[i]),
            Continuous {
                speed_mps,
                steering_angle_deg,
            } => Action {
                steering_angle_deg: steering_angle_deg.clamp(wanted.steering_angle_deg),
                speed_mps: speed_mps.clamp(wanted.speed_mps),
            },
        }
    }

    /// Candidate actions for a search (the greedy driver): the discrete list, or a grid of
    /// `steering_count × speed_count` over the continuous ranges.
    pub fn candidates(&self, steering_count: usize, speed_count: usize) -> Vec<Action> {
        match self {
            Discrete { actions } => actions.clone(),
            Continuous {
                speed_mps,
                steering_angle_deg,
            } => {
                let at = |range: &Interval, i: usize, n: usize| {
                    if n <= 1 {
                        0.5 * (range.low + range.high)
                    } else {
                        range.low + (range.high - range.low) * i as f64 / (n - 1) as f64
                    }
                };
                let mut out = Vec::with_capacity(steering_count * speed_count);
                for i in 0..steering_count.max(1) {
                    for j in 0..speed_count.max(1) {
                        out.push(Action {
                            steering_angle_deg: at(steering_angle_deg, i, steering_count),
                            speed_mps: at(speed_mps, j, speed_count),
                        });
                    }
                }
                out
            }
        }
    }

    /// A continuous space over speeds `low_mps … high_mps` and steering ±`steering_deg`.
    ///
    /// ```
    /// use reward_studio::deepracer::action_space::ActionSpace;
    /// let space = ActionSpace::continuous(0.5, 4.0, 30.0);
    /// assert_eq!((space.min_speed_mps(), space.max_speed_mps()), (0.5, 4.0));
    /// ```
    pub fn continuous(low_mps: f64, high_mps: f64, steering_deg: f64) -> Self {
        Continuous {
            speed_mps: Interval {
                low: low_mps,
                high: high_mps,
            },
            steering_angle_deg: Interval {
                low: -steering_deg,
                high: steering_deg,
            },
        }
    }

    /// The slowest speed any action commands.
    pub fn min_speed_mps(&self) -> f64 {
        match self {
            Discrete { actions } => actions
                .iter()
                .map(|a| a.speed_mps)
                .fold(f64::INFINITY, f64::min),
            Continuous { speed_mps, .. } => speed_mps.low,
        }
    }

    /// The fastest speed any action commands.
    pub fn max_speed_mps(&self) -> f64 {
        match self {
            Discrete { actions } => actions.iter().map(|a| a.speed_mps).fold(0.0, f64::max),
            Continuous { speed_mps, .. } => speed_mps.high,
        }
    }

    /// The console's limits (DEEPRACER.md §8); the first violation, naming the field.
    pub fn validate(&self) -> Result<(), ActionSpaceProblem> {
        let within = |field: String, value: f64, min: f64, max: f64| {
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(ActionSpaceProblem::OutOfRange {
                    field,
                    value,
                    min,
                    max,
                })
            }
        };
        let ordered = |field: &'static str, range: &Interval| {
            if range.low < range.high {
                Ok(())
            } else {
                Err(ActionSpaceProblem::LowNotBelowHigh {
                    field,
                    low: range.low,
                    high: range.high,
                })
            }
        };
        match self {
            Discrete { actions } => {
                if !(MIN_DISCRETE_ACTIONS..=MAX_DISCRETE_ACTIONS).contains(&actions.len()) {
                    return Err(ActionSpaceProblem::ActionCount {
                        count: actions.len(),
                    });
                }
                for (i, a) in actions.iter().enumerate() {
                    within(
                        format!("action_space[{i}].speed"),
                        a.speed_mps,
                        MIN_SPEED_MPS,
                        MAX_SPEED_MPS,
                    )?;
                    within(
                        format!("action_space[{i}].steering_angle"),
                        a.steering_angle_deg,
                        -MAX_STEERING_DEG,
                        MAX_STEERING_DEG,
                    )?;
                }
                Ok(())
            }
            Continuous {
                speed_mps,
                steering_angle_deg,
            } => {
                within("action_space.speed.low".into(), speed_mps.low, 0.5, 4.0)?;
                within("action_space.speed.high".into(), speed_mps.high, 0.1, 4.0)?;
                within(
                    "action_space.steering_angle.low".into(),
                    steering_angle_deg.low,
                    -30.0,
                    0.0,
                )?;
                within(
                    "action_space.steering_angle.high".into(),
                    steering_angle_deg.high,
                    0.0,
                    30.0,
                )?;
                ordered("action_space.speed", speed_mps)?;
                ordered("action_space.steering_angle", steering_angle_deg)
            }
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainingAlgorithm {
    ClippedPpo,
    Sac,
}

impl TrainingAlgorithm {
    /// As `model_metadata.json` spells it.
    pub fn label(self) -> &'static str {
        match self {
            Self::ClippedPpo => "clipped_ppo",
            Self::Sac => "sac",
        }
    }
}

/// `model_metadata.json`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelMetadata {
    pub action_space: ActionSpace,
    pub sensor: Vec<String>,
    pub neural_network: String,
    pub training_algorithm: TrainingAlgorithm,
    pub version: String,
    pub lidar_config: Option<serde_json::Value>,
}

/// Why an action space is not one the console accepts.
#[derive(Clone, Debug, PartialEq)]
pub enum ActionSpaceProblem {
    /// A discrete space with too few or too many actions.
    ActionCount { count: usize },
    /// A value outside the console's limits.
    OutOfRange {
        field: String,
        value: f64,
        min: f64,
        max: f64,
    },
    /// A continuous range whose low end is not below its high end.
    LowNotBelowHigh {
        field: &'static str,
        low: f64,
        high: f64,
    },
}

impl fmt::Display for ActionSpaceProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ActionCount { count } => write!(
                f,
                "a discrete action space has {MIN_DISCRETE_ACTIONS}–{MAX_DISCRETE_ACTIONS} \
                 actions, this one has {count}"
            ),
            Self::OutOfRange {
                field,
                value,
                min,
                max,
            } => write!(f, "{field} = {value} is outside [{min}, {max}]"),
            Self::LowNotBelowHigh { field, low, high } => {
                write!(f, "{field}: low {low} is not below high {high}")
            }
        }
    }
}

impl std::error::Error for ActionSpaceProblem {}

/// What is wrong with a `model_metadata.json`, and which file.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelMetadataError {
    pub file: String,
    pub problem: String,
}

impl fmt::Display for ModelMetadataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.file, self.problem)
    }
}

impl std::error::Error for ModelMetadataError {}

/// The file's shape, as DeepRacer writes it.
#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawMetadata {
    action_space: serde_json::Value,
    action_space_type: Option<String>,
    sensor: Option<Vec<String>>,
    neural_network: Option<String>,
    training_algorithm: Option<TrainingAlgorithm>,
    version: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lidar_config: Option<serde_json::Value>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawDiscreteAction {
    steering_angle: f64,
    speed: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    index: Option<usize>,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawContinuous {
    speed: Interval,
    steering_angle: Interval,
}

impl ModelMetadata {
    /// The console's defaults around an action space.
    pub fn new(action_space: ActionSpace) -> Self {
        Self {
            action_space,
            sensor: vec!["FRONT_FACING_CAMERA".to_owned()],
            neural_network: "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW".to_owned(),
            training_algorithm: TrainingAlgorithm::ClippedPpo,
            version: "5".to_owned(),
            lidar_config: None,
        }
    }

    pub fn from_json(file: &str, text: &str) -> Result<Self, ModelMetadataError> {
        let err = |problem: String| ModelMetadataError {
            file: file.to_owned(),
            problem,
        };
        let raw: RawMetadata = serde_json::from_str(text)
            .map_err(|e| err(format!("not a valid model_metadata.json: {e}")))?;
        let kind = match raw.action_space_type.as_deref() {
            Some(kind) => kind.to_owned(),
            // Old files have no type: a list is discrete.
            None if raw.action_space.is_array() => "discrete".to_owned(),
            None => "continuous".to_owned(),
        };
        let action_space = match kind.as_str() {
            "discrete" => {
                let list: Vec<RawDiscreteAction> = serde_json::from_value(raw.action_space)
                    .map_err(|e| err(format!("action_space: {e} (expected a list of actions)")))?;
                if let Some((i, a)) = list
                    .iter()
                    .enumerate()
                    .find(|(i, a)| a.index.is_some_and(|index| index != *i))
                {
                    return Err(err(format!(
                        "action_space[{i}].index is {}, expected {i}",
                        a.index.unwrap_or_default()
                    )));
                }
                Discrete {
                    actions: list
                        .iter()
                        .map(|a| Action {
                            steering_angle_deg: a.steering_angle,
                            speed_mps: a.speed,
                        })
                        .collect(),
                }
            }
            "continuous" => {
                let ranges: RawContinuous =
                    serde_json::from_value(raw.action_space).map_err(|e| {
                        err(format!(
                            "action_space: {e} (expected {{\"speed\": {{\"low\", \"high\"}}, \
                         \"steering_angle\": {{\"low\", \"high\"}}}})"
                        ))
                    })?;
                Continuous {
                    speed_mps: ranges.speed,
                    steering_angle_deg: ranges.steering_angle,
                }
            }
            other => {
                return Err(err(format!(
                    "action_space_type is {other:?}, expected \"discrete\" or \"continuous\""
                )));
            }
        };
        action_space.validate().map_err(|e| err(e.to_string()))?;
        let training_algorithm = raw
            .training_algorithm
            .unwrap_or(TrainingAlgorithm::ClippedPpo);
        if training_algorithm == TrainingAlgorithm::Sac && matches!(action_space, Discrete { .. }) {
            return Err(err(
                "training_algorithm \"sac\" needs a continuous action space".to_owned(),
            ));
        }
        let version = match raw.version {
            None => "5".to_owned(),
            Some(serde_json::Value::String(s)) => s,
            Some(serde_json::Value::Number(n)) => n.to_string(),
            Some(other) => return Err(err(format!("version is {other}, expected a string"))),
        };
        let defaults = Self::new(action_space.clone());
        Ok(Self {
            action_space,
            sensor: raw.sensor.unwrap_or(defaults.sensor),
            neural_network: raw.neural_network.unwrap_or(defaults.neural_network),
            training_algorithm,
            version,
            lidar_config: raw.lidar_config,
        })
    }

    /// The file as the console writes it (discrete actions carry their index).
    pub fn to_json(&self) -> String {
        self.json_with_indices(true)
    }

    /// The file as DeepRacer for Cloud's defaults write it: discrete actions without their
    /// index (the simulator numbers them by their place in the list).
    pub fn to_json_without_indices(&self) -> String {
        self.json_with_indices(false)
    }

    fn json_with_indices(&self, indices: bool) -> String {
        let (action_space, kind) = match &self.action_space {
            Discrete { actions } => (
                serde_json::to_value(
                    actions
                        .iter()
                        .enumerate()
                        .map(|(i, a)| RawDiscreteAction {
                            steering_angle: a.steering_angle_deg,
                            speed: a.speed_mps,
                            index: indices.then_some(i),
                        })
                        .collect::<Vec<_>>(),
                ),
                "discrete",
            ),
            Continuous {
                speed_mps,
                steering_angle_deg,
            } => (
                serde_json::to_value(RawContinuous {
                    speed: *speed_mps,
                    steering_angle: *steering_angle_deg,
                }),
                "continuous",
            ),
        };
        let raw = RawMetadata {
            action_space: action_space.expect("plain numbers serialise"),
            action_space_type: Some(kind.to_owned()),
            sensor: Some(self.sensor.clone()),
            neural_network: Some(self.neural_network.clone()),
            training_algorithm: Some(self.training_algorithm),
            version: Some(serde_json::Value::String(self.version.clone())),
            lidar_config: self.lidar_config.clone(),
        };
        serde_json::to_string_pretty(&raw).expect("metadata serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_mapping_and_clipping() {
        let Continuous { speed_mps, .. } = ActionSpace::default() else {
            unreachable!()
        };
        assert_eq!(speed_mps.from_unit(-1.0), 0.5);
        assert_eq!(speed_mps.from_unit(0.0), 0.75);
        assert_eq!(speed_mps.from_unit(7.0), 1.0);
        let a = ActionSpace::default().nearest(Action {
            steering_angle_deg: 45.0,
            speed_mps: 0.2,
        });
        assert_eq!((a.steering_angle_deg, a.speed_mps), (30.0, 0.5));
    }

    #[test]
    fn nearest_discrete_action() {
        let grid = ActionSpace::discrete_grid(30.0, 5, 1.0, 2);
        let a = grid.nearest(Action {
            steering_angle_deg: 12.0,
            speed_mps: 0.9,
        });
        assert_eq!((a.steering_angle_deg, a.speed_mps), (15.0, 1.0));
    }

    /// The nearest action is the first of the least costs, as `min_by` with `total_cmp` gave
    /// it: wanted actions on and between the grid's (ties), outside it, and NaN or infinite.
    #[test]
    fn the_nearest_index_is_the_first_least_cost() {
        let grid = ActionSpace::discrete_grid(30.0, 7, 2.0, 2);
        let Discrete { actions } = &grid else {
            unreachable!()
        };
        let by_min_by = |wanted: Action| {
            let cost = |a: &Action| a.scaled_distance2(wanted);
            actions
                .iter()
                .enumerate()
                .min_by(|a, b| cost(a.1).total_cmp(&cost(b.1)))
                .map(|(i, _)| i)
        };
        let mut count = 0;
        let values = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0];
        for i in -8..=8 {
            for j in -2..=12 {
                // Steps of 5° and 0.25 m/s: the grid's own actions and the midpoints between.
                let mut wanted = vec![Action {
                    steering_angle_deg: 5.0 * f64::from(i),
                    speed_mps: 0.25 * f64::from(j),
                }];
                for v in values {
                    wanted.push(Action {
                        steering_angle_deg: v,
                        speed_mps: 0.25 * f64::from(j),
                    });
                    wanted.push(Action {
                        steering_angle_deg: 5.0 * f64::from(i),
                        speed_mps: v,
                    });
                }
                for w in wanted {
                    assert_eq!(grid.nearest_index(w), by_min_by(w), "{w:?}");
                    count += 1;
                }
            }
        }
        assert_eq!(count, 17 * 15 * 9);
        // Ties: 15° lies halfway between the grid's 10° and 20°; the first wins.
        let halfway = Action {
            steering_angle_deg: 15.0,
            speed_mps: 1.0,
        };
        assert_eq!(grid.nearest(halfway).steering_angle_deg, 10.0);
        assert_eq!(ActionSpace::default().nearest_index(halfway), None);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let e = |text: &str| {
            ModelMetadata::from_json("mm.json", text)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e(
                r#"{"action_space": [{"steering_angle": 0, "speed": 5}, {"steering_angle": 0, "speed": 1}], "action_space_type": "discrete"}"#
            ),
            "mm.json: action_space[0].speed = 5 is outside [0.1, 4]"
        );
        assert!(e(r#"{"action_space": [{"steering_angle": 0, "speed": 1}]}"#).contains("has 1"));
        assert_eq!(
            e(
                r#"{"action_space": {"speed": {"low": 2, "high": 1}, "steering_angle": {"low": -10, "high": 10}}, "action_space_type": "continuous"}"#
            ),
            "mm.json: action_space.speed: low 2 is not below high 1"
        );
        assert!(e(r#"{"action_space": [], "action_space_type": "hybrid"}"#).contains("\"hybrid\""));
        assert!(e(r#"{"action_space": [], "colour": 1}"#).contains("unknown field `colour`"));
        assert!(e(r#"{"action_space": [{"steering_angle": 0, "speed": 1}, {"steering_angle": 0, "speed": 2}], "training_algorithm": "sac"}"#).contains("continuous"));
    }

    #[test]
    fn the_real_drfc_file_loads_and_round_trips() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/logs/drfc-model_metadata.json"
        );
        let text = std::fs::read_to_string(path).expect("../shared/logs");
        let m = ModelMetadata::from_json("drfc-model_metadata.json", &text).unwrap();
        let Discrete { actions } = &m.action_space else {
            panic!("discrete")
        };
        assert_eq!(actions.len(), 14);
        assert_eq!(
            actions[13],
            Action {
                steering_angle_deg: 30.0,
                speed_mps: 2.0
            }
        );
        assert_eq!(m.version, "4");
        assert_eq!(ModelMetadata::from_json("again", &m.to_json()).unwrap(), m);
    }
}
