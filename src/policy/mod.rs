//! Policies: a small multilayer perceptron from the [`observation`] vector to an action of the
//! action space in use, its JSON file format, and the driver that runs it.
//!
//! The file (`"format": "reward-studio-policy"`, `"version": 1`):
//!
//! ```json
//! { "format": "reward-studio-policy", "version": 1,
//!   "observation": { "curvature_ahead_m": [0.3, 0.8, 1.5] },
//!   "activation": "tanh",
//!   "layers": [ { "weights": [[…], …], "bias": […] }, … ],
//!   "action_head": { "type": "continuous", "speed_mps": {"low": 0.5, "high": 1.0},
//!                    "steering_angle_deg": {"low": -30.0, "high": 30.0} } }
//! ```
//!
//! `weights` is `out × in` (row k holds the weights into output k). Hidden layers use the
//! activation; the last layer is the head: for a continuous space two outputs (steering,
//! speed), squashed by tanh onto the ranges; for a discrete list one logit per action, the
//! largest wins (the first on ties). `"precision": "f32"` (written by the PPO trainer) runs
//! the network in single precision ([`Precision`]); without it, double.

pub mod observation;

use crate::util::math;
use serde::{Deserialize, Serialize};

use crate::deepracer::action_space::{Action, ActionSpace, ActionSpaceProblem, Interval};
use crate::sim::{Driver, DriverView};
use crate::track::Track;
use observation::{ObservationProblem, ObservationSpec, Observer};

pub const POLICY_FORMAT: &str = "reward-studio-policy";
pub const POLICY_VERSION: u32 = 1;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    #[default]
    Tanh,
    Relu,
}

impl Activation {
    fn apply(self, x: f64) -> f64 {
        match self {
            Self::Tanh => math::tanh(x),
            Self::Relu => x.max(0.0),
        }
    }

    fn apply_f32(self, x: f32) -> f32 {
        match self {
            Self::Tanh => math::tanh_f32(x),
            Self::Relu => x.max(0.0),
        }
    }
}

/// The arithmetic a policy's network runs in. `F64` is every file without the field (and the
/// cross-entropy trainer's); `F32` is the PPO trainer's network (DeepRacer's train in float32
/// too): the observation, weights and biases rounded to single precision, every sum and
/// activation ([`math::tanh_f32`]) in it, the outputs widened again for the head.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    #[default]
    F64,
    F32,
}

impl Precision {
    fn is_f64(&self) -> bool {
        *self == Self::F64
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    /// `out × in`.
    pub weights: Vec<Vec<f64>>,
    pub bias: Vec<f64>,
}

impl Layer {
    fn zeros(inputs: usize, outputs: usize) -> Self {
        Self {
            weights: vec![vec![0.0; inputs]; outputs],
            bias: vec![0.0; outputs],
        }
    }

    fn forward(&self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            self.weights
                .iter()
                .zip(&self.bias)
                .map(|(row, b)| row.iter().zip(x).map(|(w, v)| w * v).sum::<f64>() + b),
        );
    }

    /// [`Self::forward`] in single precision ([`Precision::F32`]).
    fn forward_f32(&self, x: &[f32], out: &mut Vec<f32>) {
        out.clear();
        out.extend(self.weights.iter().zip(&self.bias).map(|(row, b)| {
            row.iter().zip(x).map(|(w, v)| *w as f32 * v).sum::<f32>() + *b as f32
        }));
    }
}

/// A validated policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Policy {
    pub format: String,
    pub version: u32,
    pub observation: ObservationSpec,
    pub activation: Activation,
    /// Absent in the file when `f64`, so such files are as before.
    #[serde(default, skip_serializing_if = "Precision::is_f64")]
    pub precision: Precision,
    pub layers: Vec<Layer>,
    pub action_head: ActionSpace,
}

/// Why a policy file cannot be used, naming the file and the first mismatch.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyError {
    pub file: String,
    pub problem: PolicyProblem,
}

/// The first thing wrong with a policy document.
#[derive(Clone, Debug, PartialEq)]
pub enum PolicyProblem {
    NotJson(String),
    /// Its `"format"` (`None`: there is none).
    Format(Option<String>),
    NewerVersion(u64),
    BadVersion,
    /// JSON of another shape (serde's message, naming the field).
    Shape(String),
    Observation(ObservationProblem),
    ActionHead(ActionSpaceProblem),
    NoLayers,
    NoRows {
        layer: usize,
    },
    /// A row of weights whose length is not the layer's input count.
    Columns {
        layer: usize,
        row: usize,
        found: usize,
        expected: usize,
    },
    /// A weight or bias that is NaN or infinite (its field, as `layers[0].bias[2]`).
    NotFinite(String),
    BiasLength {
        layer: usize,
        found: usize,
        expected: usize,
    },
    /// The last layer's outputs do not fit the action head.
    Outputs {
        found: usize,
        wanted: usize,
    },
}

impl std::fmt::Display for PolicyProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotJson(e) => write!(f, "not JSON: {e}"),
            Self::Format(Some(other)) => {
                write!(f, "\"format\" is {other:?}, expected {POLICY_FORMAT:?}")
            }
            Self::Format(None) => write!(f, "no \"format\": {POLICY_FORMAT:?}"),
            Self::NewerVersion(v) => write!(
                f,
                "version {v} is newer than this Reward Studio reads ({POLICY_VERSION})"
            ),
            Self::BadVersion => write!(f, "\"version\" must be 1"),
            Self::Shape(e) => f.write_str(e),
            Self::Observation(problem) => write!(f, "{problem}"),
            Self::ActionHead(problem) => write!(f, "action_head: {problem}"),
            Self::NoLayers => write!(f, "layers is empty (a linear policy has one layer)"),
            Self::NoRows { layer } => write!(f, "layers[{layer}].weights has no rows"),
            Self::Columns {
                layer,
                row,
                found,
                expected,
            } => write!(
                f,
                "layers[{layer}].weights[{row}] has {found} columns, expected {expected} (the {})",
                if *layer == 0 {
                    "observation length"
                } else {
                    "previous layer's outputs"
                }
            ),
            Self::NotFinite(field) => write!(f, "{field} is not finite"),
            Self::BiasLength {
                layer,
                found,
                expected,
            } => write!(
                f,
                "layers[{layer}].bias has {found} entries, expected {expected} (one per row of \
                 weights)"
            ),
            Self::Outputs { found, wanted } => write!(
                f,
                "the last layer has {found} outputs, the action head needs {wanted}"
            ),
        }
    }
}

impl std::fmt::Display for PolicyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file, self.problem)
    }
}

impl std::error::Error for PolicyError {}

impl Policy {
    /// A policy with every weight zero: `hidden` sizes of the hidden layers (none: linear).
    pub fn zeros(spec: ObservationSpec, hidden: &[usize], action_head: ActionSpace) -> Self {
        let outputs = head_outputs(&action_head);
        let mut sizes = vec![spec.len()];
        sizes.extend_from_slice(hidden);
        sizes.push(outputs);
        Self {
            format: POLICY_FORMAT.to_owned(),
            version: POLICY_VERSION,
            observation: spec,
            activation: Activation::Tanh,
            precision: Precision::F64,
            layers: sizes.windows(2).map(|w| Layer::zeros(w[0], w[1])).collect(),
            action_head,
        }
    }

    pub fn from_json(file: &str, text: &str) -> Result<Self, PolicyError> {
        let err = |problem| PolicyError {
            file: file.to_owned(),
            problem,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(PolicyProblem::NotJson(e.to_string())))?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(POLICY_FORMAT) => {}
            other => return Err(err(PolicyProblem::Format(other.map(str::to_owned)))),
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(POLICY_VERSION) => {}
            Some(v) if v > u64::from(POLICY_VERSION) => {
                return Err(err(PolicyProblem::NewerVersion(v)));
            }
            _ => return Err(err(PolicyProblem::BadVersion)),
        }
        let policy: Policy =
            serde_json::from_value(value).map_err(|e| err(PolicyProblem::Shape(e.to_string())))?;
        policy.validate().map_err(err)?;
        Ok(policy)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a policy serialises")
    }

    /// The first shape or value problem, naming the field.
    pub fn validate(&self) -> Result<(), PolicyProblem> {
        self.observation
            .validate()
            .map_err(PolicyProblem::Observation)?;
        self.action_head
            .validate()
            .map_err(PolicyProblem::ActionHead)?;
        if self.layers.is_empty() {
            return Err(PolicyProblem::NoLayers);
        }
        let mut inputs = self.observation.len();
        for (i, layer) in self.layers.iter().enumerate() {
            if layer.weights.is_empty() {
                return Err(PolicyProblem::NoRows { layer: i });
            }
            for (r, row) in layer.weights.iter().enumerate() {
                if row.len() != inputs {
                    return Err(PolicyProblem::Columns {
                        layer: i,
                        row: r,
                        found: row.len(),
                        expected: inputs,
                    });
                }
                if let Some(c) = row.iter().position(|w| !w.is_finite()) {
                    return Err(PolicyProblem::NotFinite(format!(
                        "layers[{i}].weights[{r}][{c}]"
                    )));
                }
            }
            if layer.bias.len() != layer.weights.len() {
                return Err(PolicyProblem::BiasLength {
                    layer: i,
                    found: layer.bias.len(),
                    expected: layer.weights.len(),
                });
            }
            if let Some(c) = layer.bias.iter().position(|b| !b.is_finite()) {
                return Err(PolicyProblem::NotFinite(format!("layers[{i}].bias[{c}]")));
            }
            inputs = layer.weights.len();
        }
        let wanted = head_outputs(&self.action_head);
        if inputs != wanted {
            return Err(PolicyProblem::Outputs {
                found: inputs,
                wanted,
            });
        }
        Ok(())
    }

    /// The action for an observation.
    pub fn act(&self, observation: &[f64]) -> Action {
        let x = self.outputs(observation);
        match &self.action_head {
            ActionSpace::Continuous {
                speed_mps,
                steering_angle_deg,
            } => continuous_action(speed_mps, steering_angle_deg, [x[0], x[1]]),
            ActionSpace::Discrete { actions } => {
                let best = x
                    .iter()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |(bi, bv), (i, v)| {
                        if *v > bv { (i, *v) } else { (bi, bv) }
                    })
                    .0;
                actions[best.min(actions.len() - 1)]
            }
        }
    }

    /// The network's outputs (the head's inputs) for an observation, in the policy's
    /// [`Precision`].
    pub fn outputs(&self, observation: &[f64]) -> Vec<f64> {
        let activation = self.activation;
        match self.precision {
            Precision::F64 => self.through_layers(observation.to_vec(), Layer::forward, |v| {
                activation.apply(v)
            }),
            Precision::F32 => {
                let x = observation.iter().map(|v| *v as f32).collect();
                self.through_layers(x, Layer::forward_f32, |v| activation.apply_f32(v))
                    .into_iter()
                    .map(f64::from)
                    .collect()
            }
        }
    }

    /// `x` through every layer (`forward`), the hidden ones' values through `activate`.
    fn through_layers<T: Copy>(
        &self,
        mut x: Vec<T>,
        forward: impl Fn(&Layer, &[T], &mut Vec<T>),
        activate: impl Fn(T) -> T,
    ) -> Vec<T> {
        let last = self.layers.len() - 1;
        let mut y = Vec::new();
        for (i, layer) in self.layers.iter().enumerate() {
            forward(layer, &x, &mut y);
            if i < last {
                y.iter_mut().for_each(|v| *v = activate(*v));
            }
            std::mem::swap(&mut x, &mut y);
        }
        x
    }

    /// Every weight and bias, layer after layer (rows of weights, then the bias).
    pub fn parameters(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for layer in &self.layers {
            for row in &layer.weights {
                out.extend_from_slice(row);
            }
            out.extend_from_slice(&layer.bias);
        }
        out
    }

    /// Set the parameters in the order of [`Self::parameters`] (extra values are ignored).
    pub fn set_parameters(&mut self, values: &[f64]) {
        let mut it = values.iter().copied();
        for layer in &mut self.layers {
            for row in &mut layer.weights {
                row.iter_mut().for_each(|w| *w = it.next().unwrap_or(*w));
            }
            layer
                .bias
                .iter_mut()
                .for_each(|b| *b = it.next().unwrap_or(*b));
        }
    }
}

/// A continuous head's action from its two outputs (steering, speed) before tanh squashes
/// them onto the ranges (PPO's sampling draws in the same space).
pub fn continuous_action(
    speed_mps: &Interval,
    steering_angle_deg: &Interval,
    pre_tanh: [f64; 2],
) -> Action {
    Action {
        steering_angle_deg: steering_angle_deg.from_unit(math::tanh(pre_tanh[0])),
        speed_mps: speed_mps.from_unit(math::tanh(pre_tanh[1])),
    }
}

fn head_outputs(head: &ActionSpace) -> usize {
    match head {
        ActionSpace::Continuous { .. } => 2,
        ActionSpace::Discrete { actions } => actions.len(),
    }
}

/// A policy driving: it observes the car and the track ahead, and acts.
pub struct PolicyDriver<'p, 't> {
    policy: &'p Policy,
    observer: Observer<'t>,
    hint: Option<usize>,
}

impl<'p, 't> PolicyDriver<'p, 't> {
    pub fn new(policy: &'p Policy, track: &'t Track) -> Self {
        Self {
            policy,
            observer: Observer::new(track, &policy.observation),
            hint: None,
        }
    }
}

impl Driver for PolicyDriver<'_, '_> {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        if view.steps <= 1.0 {
            // A new episode: forget the last projection.
            self.hint = None;
        }
        let obs = self.observer.observe(
            view.car,
            view.last_action,
            &mut self.hint,
            view.builder.scene(),
        );
        self.policy.act(&obs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear() -> Policy {
        Policy::zeros(ObservationSpec::default(), &[], ActionSpace::default())
    }

    #[test]
    fn a_zero_policy_drives_straight_at_mid_speed_and_round_trips() {
        let p = linear();
        // tanh(0) = 0: the middle of both ranges.
        let a = p.act(&vec![0.3; p.observation.len()]);
        assert_eq!((a.steering_angle_deg, a.speed_mps), (0.0, 0.75));
        let back = Policy::from_json("p.json", &p.to_json()).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn shape_errors_name_the_field() {
        let mut p = linear();
        p.layers[0].weights[1].pop();
        let e = Policy::from_json("p.json", &p.to_json()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "p.json: layers[0].weights[1] has 7 columns, expected 8 (the observation length)"
        );
        let mut p = linear();
        p.layers[0].bias.push(0.0);
        let e = Policy::from_json("p.json", &p.to_json()).unwrap_err();
        assert_eq!(
            e.problem,
            PolicyProblem::BiasLength {
                layer: 0,
                found: 3,
                expected: 2
            }
        );
        assert_eq!(
            e.to_string(),
            "p.json: layers[0].bias has 3 entries, expected 2 (one per row of weights)"
        );
        let e = Policy::from_json(
            "p.json",
            r#"{"format": "reward-studio-policy", "version": 2}"#,
        )
        .unwrap_err();
        assert_eq!(e.problem, PolicyProblem::NewerVersion(2));
        assert!(e.to_string().contains("newer"), "{e}");
    }

    #[test]
    fn parameters_round_trip_and_a_discrete_head_takes_the_largest_logit() {
        let actions = ActionSpace::discrete_grid(30.0, 3, 1.0, 1);
        let mut p = Policy::zeros(ObservationSpec::default(), &[4], actions.clone());
        let n = p.parameters().len();
        assert_eq!(n, 8 * 4 + 4 + 4 * 3 + 3);
        let values: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        p.set_parameters(&values);
        assert_eq!(p.parameters(), values);
        // Only the last bias matters when the weights into the head are zero.
        let mut q = Policy::zeros(ObservationSpec::default(), &[], actions);
        let last = q.parameters().len();
        let mut v = q.parameters();
        v[last - 2] = 1.0; // logit of action 1
        q.set_parameters(&v);
        assert_eq!(q.act(&[0.0; 8]).steering_angle_deg, 0.0);
    }
}
