//! A training handed to the real trainers: everything that defines it (track and direction,
//! reward, action space, sensors, hyperparameters, race, workers, time) written as DeepRacer
//! for Cloud's experiment folder or as DeepRacer-on-AWS's `CreateModel` request and its files.
//!
//! The bundle is a list of files ([`Bundle::files`]) under a folder named after the experiment,
//! the values it sets with what each means ([`Bundle::values`]), and its warnings, each on the
//! input that raised it ([`Finding`]). What a target cannot take is refused with the limit named
//! ([`BundleError`]). Keys, defaults and limits come from [`crate::export::targets`] (one table,
//! with the DRfC and DROA snapshots they were read from) and the race's from
//! [`crate::export::race_keys`].
//!
//! ```
//! use reward_studio::deepracer::action_space::ActionSpace;
//! use reward_studio::deepracer::objects::Scenario;
//! use reward_studio::export::bundle::{BundleRequest, Target, bundle};
//! use reward_studio::track::catalog;
//! use reward_studio::train::ppo::Hyperparameters;
//! let request = BundleRequest {
//!     target: Target::Drfc,
//!     name: "paper-reinvent".to_owned(),
//!     track: catalog::find("reinvent_base").unwrap(),
//!     reversed: false,
//!     reward: "def reward_function(params):\n    return 1.0\n".to_owned(),
//!     reward_origin: "a test".to_owned(),
//!     action_space: ActionSpace::default(),
//!     sensors: Default::default(),
//!     hyperparameters: Hyperparameters { num_episodes_between_training: 30, ..Default::default() },
//!     scenario: Scenario::default(),
//!     workers: 3,
//!     minutes: 60,
//! };
//! let bundle = bundle(&request).unwrap();
//! let run_env = bundle.file("run.env").unwrap();
//! assert!(run_env.contains("\nDR_TRAIN_ROUND_ROBIN_ADVANCE_DIST=0.1\n"));
//! assert!(bundle.file("system.env").unwrap().contains("\nDR_WORKERS=3\n"));
//! ```

use std::fmt;

use serde_json::{Map, Value, json};

use crate::deepracer::STEPS_PER_SEC;
use crate::deepracer::action_space::{ActionSpace, Continuous, Discrete, ModelMetadata};
use crate::deepracer::objects::{RaceType, Scenario};
use crate::export::race_keys::{self, number};
use crate::export::rules;
use crate::export::targets::{
    self, DRFC_HYPERPARAMETERS, DRFC_RUN_ENV, DRFC_SNAPSHOT, DROA_SOURCE, droa,
};
use crate::track::catalog::{Direction, Entry};
use crate::train::ppo::{Hyperparameters, LossType};

/// Who trains.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Target {
    /// DeepRacer for Cloud: an experiment folder.
    #[default]
    Drfc,
    /// DeepRacer-on-AWS: the `CreateModel` request and the files for an import.
    Droa,
}

impl Target {
    pub fn label(self) -> &'static str {
        match self {
            Self::Drfc => "DeepRacer for Cloud",
            Self::Droa => "DeepRacer-on-AWS",
        }
    }
}

/// The camera the car trains with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Camera {
    /// One front-facing camera (the console's default).
    #[default]
    FrontFacing,
    /// Two cameras: depth, for object avoidance and head-to-bot.
    Stereo,
}

/// The sensors as `model_metadata.json` lists them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Sensors {
    pub camera: Camera,
    /// A LiDAR behind the camera (sees what comes from behind: head-to-bot).
    pub lidar: bool,
}

impl Sensors {
    /// The names of `model_metadata.json`'s `sensor` list.
    pub fn names(self) -> Vec<&'static str> {
        let mut names = vec![match self.camera {
            Camera::FrontFacing => "FRONT_FACING_CAMERA",
            Camera::Stereo => "STEREO_CAMERAS",
        }];
        if self.lidar {
            names.push("LIDAR");
        }
        names
    }
}

/// Everything that defines a training.
#[derive(Clone, Debug)]
pub struct BundleRequest {
    pub target: Target,
    /// The experiment's name: DRfC's `DR_EXPERIMENT_NAME` and model prefix, DROA's model name
    /// (letters, digits and hyphens, 1–64).
    pub name: String,
    pub track: &'static Entry,
    /// Driven against the route file's direction.
    pub reversed: bool,
    /// The `reward_function.py` text.
    pub reward: String,
    /// Where the reward came from, for the README ("the paper preset", a file's name).
    pub reward_origin: String,
    pub action_space: ActionSpace,
    pub sensors: Sensors,
    pub hyperparameters: Hyperparameters,
    pub scenario: Scenario,
    /// DRfC's `DR_WORKERS`.
    pub workers: usize,
    /// How long to train: DROA's `maxTimeInMinutes`; for DRfC, when to stop it.
    pub minutes: u32,
}

/// What the user gives beside the preview's own settings: the target, the name, the workers,
/// the time and the sensors (the "Train for real" window's, saved with the app's state).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct BundleSettings {
    pub target: Target,
    /// Empty: made from the reward and the track ([`name_of`]).
    pub name: String,
    /// DRfC's `DR_WORKERS` (DeepRacer-on-AWS chooses its own).
    pub workers: usize,
    pub minutes: u32,
    pub sensors: Sensors,
}

impl Default for BundleSettings {
    fn default() -> Self {
        Self {
            target: Target::Drfc,
            name: String::new(),
            workers: 1,
            minutes: 60,
            sensors: Sensors::default(),
        }
    }
}

impl PartialEq for BundleRequest {
    fn eq(&self, other: &Self) -> bool {
        self.target == other.target
            && self.name == other.name
            && self.track.file_stem == other.track.file_stem
            && self.reversed == other.reversed
            && self.reward == other.reward
            && self.reward_origin == other.reward_origin
            && self.action_space == other.action_space
            && self.sensors == other.sensors
            && self.hyperparameters == other.hyperparameters
            && self.scenario == other.scenario
            && self.workers == other.workers
            && self.minutes == other.minutes
    }
}

/// The input a finding is about (the panel shows it there).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Input {
    Name,
    Track,
    Reward,
    ActionSpace,
    Sensors,
    Hyperparameters,
    Race,
    Workers,
    Minutes,
}

/// A warning or a refusal, on the input that raised it.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    pub input: Input,
    pub text: String,
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

fn finding(input: Input, text: impl Into<String>) -> Finding {
    Finding {
        input,
        text: text.into(),
    }
}

/// Why a target cannot take the training: every reason, each naming the limit.
#[derive(Clone, Debug, PartialEq)]
pub struct BundleError {
    pub target: Target,
    pub problems: Vec<Finding>,
}

impl fmt::Display for BundleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} cannot take this training:", self.target.label())?;
        for problem in &self.problems {
            write!(f, "\n  {problem}")?;
        }
        Ok(())
    }
}

impl std::error::Error for BundleError {}

/// One file of a bundle: its path under the bundle's folder, and its text.
#[derive(Clone, Debug, PartialEq)]
pub struct BundleFile {
    pub path: &'static str,
    pub text: String,
}

/// One value a bundle writes: the file, the key (an env key, or a JSON pointer), the value as
/// the file has it, and what it means.
#[derive(Clone, Debug, PartialEq)]
pub struct BundleValue {
    pub file: &'static str,
    pub key: String,
    pub value: String,
    pub note: String,
}

/// A training as a target takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Bundle {
    pub target: Target,
    pub name: String,
    pub files: Vec<BundleFile>,
    /// Every value the settings set (DRfC's other template keys are written at their defaults
    /// and not listed).
    pub values: Vec<BundleValue>,
    pub warnings: Vec<Finding>,
}

impl Bundle {
    /// The text of the file at `path` (`run.env`, `custom_files/reward_function.py`).
    pub fn file(&self, path: &str) -> Option<&str> {
        self.files
            .iter()
            .find(|f| f.path == path)
            .map(|f| f.text.as_str())
    }

    /// The `.zip`'s file name: the bundle's name.
    pub fn zip_name(&self) -> String {
        format!("{}.zip", self.name)
    }

    /// The bundle as a `.zip`: every file under `<name>/`, deflated, dated 1980-01-01 (the
    /// same settings give the same bytes).
    pub fn zip(&self) -> Result<Vec<u8>, String> {
        let paths: Vec<String> = self
            .files
            .iter()
            .map(|f| format!("{}/{}", self.name, f.path))
            .collect();
        let files: Vec<(&str, &[u8])> = paths
            .iter()
            .zip(&self.files)
            .map(|(path, f)| (path.as_str(), f.text.as_bytes()))
            .collect();
        crate::util::zip_writer::zip(&files).map_err(|e| format!("the bundle's zip: {e}"))
    }
}

/// SageMaker stops collecting an iteration's experience at this many steps
/// (DRfC's `docs/multi_worker.md`).
pub const MAX_STEPS_PER_ITERATION: usize = 10_000;

/// The training as `request.target` takes it, or every reason it cannot.
pub fn bundle(request: &BundleRequest) -> Result<Bundle, BundleError> {
    let mut problems = Vec::new();
    let mut warnings = Vec::new();
    check_name(&request.name, &mut problems);
    check_reward(request, &mut problems, &mut warnings);
    // DROA's own check names its shapes ([`droa_action_space`]).
    if request.target == Target::Drfc
        && let Err(e) = request.action_space.validate()
    {
        problems.push(finding(Input::ActionSpace, e.to_string()));
    }
    if let Err(e) = request.hyperparameters.validate() {
        problems.push(finding(Input::Hyperparameters, e.to_string()));
    }
    if request.minutes == 0 {
        problems.push(finding(
            Input::Minutes,
            "the training time is 0 minutes: give 1 or more",
        ));
    }
    if let Some(text) = steps_warning(request) {
        warnings.push(finding(Input::Hyperparameters, text));
    }
    if request.scenario.race_type() != RaceType::TimeTrial
        && request.sensors.camera == Camera::FrontFacing
    {
        warnings.push(finding(
            Input::Sensors,
            "one front-facing camera sees no depth: object avoidance and head-to-bot usually \
             train with stereo cameras (and a LiDAR for the bots behind)",
        ));
    }
    let built = match request.target {
        Target::Drfc => drfc(request, &mut problems, &mut warnings),
        Target::Droa => droa_bundle(request, &mut problems, &mut warnings),
    };
    match built {
        Some((files, values)) if problems.is_empty() => Ok(Bundle {
            target: request.target,
            name: request.name.clone(),
            files,
            values,
            warnings,
        }),
        _ => Err(BundleError {
            target: request.target,
            problems,
        }),
    }
}

/// A name both targets take: DROA's `ModelName` (letters, digits, hyphens, 1–64), which is
/// also a folder name and a bucket prefix for DRfC.
fn check_name(name: &str, problems: &mut Vec<Finding>) {
    let count = name.chars().count();
    if count == 0 || count > droa::NAME_MAX_CHARS {
        problems.push(finding(
            Input::Name,
            format!(
                "the name has {count} characters: 1 to {} (DeepRacer-on-AWS's ModelName)",
                droa::NAME_MAX_CHARS
            ),
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '-'))
    {
        problems.push(finding(
            Input::Name,
            format!(
                "the name has {c:?}: letters, digits and hyphens only (DeepRacer-on-AWS's \
                 ModelName, ^[a-zA-Z0-9-]+$; DRfC uses it as a folder and a bucket prefix)"
            ),
        ));
    }
}

/// A name made of `words`: the letters and digits of each, joined by hyphens, at most 64.
///
/// ```
/// use reward_studio::export::bundle::name_of;
/// assert_eq!(name_of(&["paper", "reinvent_base"]), "paper-reinvent-base");
/// assert_eq!(name_of(&["My reward.py", "Ace Speedway (cw)"]), "My-reward-py-Ace-Speedway-cw");
/// ```
pub fn name_of(words: &[&str]) -> String {
    let joined = words.join("-");
    let parts: Vec<&str> = joined
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|p| !p.is_empty())
        .collect();
    let mut name = parts.join("-");
    name.truncate(droa::NAME_MAX_CHARS);
    let name = name.trim_end_matches('-').to_owned();
    if name.is_empty() {
        "reward-studio".to_owned()
    } else {
        name
    }
}

/// The validator's static rules: DROA refuses a file that breaks them, DRfC runs it anyway.
fn check_reward(request: &BundleRequest, problems: &mut Vec<Finding>, warnings: &mut Vec<Finding>) {
    let chars = request.reward.chars().count();
    if request.target == Target::Droa && !(1..=droa::REWARD_MAX_CHARS).contains(&chars) {
        problems.push(finding(
            Input::Reward,
            format!(
                "the reward function has {chars} characters: DeepRacer-on-AWS takes 1 to {} \
                 (RewardFunctionCode)",
                droa::REWARD_MAX_CHARS
            ),
        ));
    }
    let mut violations = rules::check(&request.reward);
    if request.target == Target::Droa {
        // The length is refused above, naming DROA's shape.
        violations.retain(|v| v.rule != "size");
    }
    if violations.is_empty() {
        return;
    }
    let list = violations
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ");
    match request.target {
        Target::Droa => problems.push(finding(
            Input::Reward,
            format!("DeepRacer-on-AWS's validator refuses the reward function: {list}"),
        )),
        Target::Drfc => warnings.push(finding(
            Input::Reward,
            format!(
                "DeepRacer's validator would refuse the reward function ({list}); DRfC runs it \
                 as it is"
            ),
        )),
    }
}

/// The mean speed of the action space's commands (m/s).
fn mean_speed_mps(space: &ActionSpace) -> f64 {
    match space {
        Continuous { speed_mps, .. } => 0.5 * (speed_mps.low + speed_mps.high),
        Discrete { actions } => {
            actions.iter().map(|a| a.speed_mps).sum::<f64>() / actions.len().max(1) as f64
        }
    }
}

/// Steps in an iteration when every episode is a lap at the action space's mean speed.
pub fn steps_per_iteration(request: &BundleRequest) -> usize {
    let speed = mean_speed_mps(&request.action_space).max(0.1);
    let lap_steps = (request.track.centre_length_m() / speed * STEPS_PER_SEC).ceil();
    request.hyperparameters.num_episodes_between_training * lap_steps as usize
}

fn steps_warning(request: &BundleRequest) -> Option<String> {
    let steps = steps_per_iteration(request);
    (steps > MAX_STEPS_PER_ITERATION).then(|| {
        let speed = mean_speed_mps(&request.action_space);
        format!(
            "{} episodes of a lap at {} m/s (the action space's mean speed) are about {steps} \
             steps: SageMaker stops an iteration at {MAX_STEPS_PER_ITERATION}, so the last \
             episodes are not learnt from: fewer episodes between training keep them all",
            request.hyperparameters.num_episodes_between_training,
            number(speed)
        )
    })
}

/// The direction the car drives in.
fn driven_direction(request: &BundleRequest) -> Direction {
    match (request.track.direction, request.reversed) {
        (d, false) => d,
        (Direction::Clockwise, true) => Direction::CounterClockwise,
        (Direction::CounterClockwise, true) => Direction::Clockwise,
    }
}

/// The round-robin advance that holds DRfC's multi-worker rule,
/// `(episodes / workers) × advance = 1`, and what is wrong when none does well.
fn round_robin(
    request: &BundleRequest,
    problems: &mut Vec<Finding>,
    warnings: &mut Vec<Finding>,
) -> f64 {
    let episodes = request.hyperparameters.num_episodes_between_training;
    let workers = request.workers;
    if workers == 0 {
        problems.push(finding(Input::Workers, "0 workers: give 1 or more"));
        return 0.05;
    }
    if workers > episodes {
        problems.push(finding(
            Input::Workers,
            format!(
                "{workers} workers share {episodes} episodes per iteration: DRfC runs at most \
                 one worker per episode (docs/multi_worker.md)"
            ),
        ));
        return 0.05;
    }
    if !episodes.is_multiple_of(workers) {
        let below = episodes - episodes % workers;
        let above = below + workers;
        warnings.push(finding(
            Input::Workers,
            format!(
                "{episodes} episodes do not share evenly over {workers} workers: the starts \
                 of an iteration will not cover the lap evenly; {below} or {above} episodes \
                 between training do"
            ),
        ));
    }
    workers as f64 / episodes as f64
}

/// A `KEY=value` line's value as bash sources it: empty, bare, or double-quoted when it has
/// a character the shell would read.
fn env_value(value: &str) -> String {
    let plain = value
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "._-/:,$+{}".contains(c));
    if plain || (value.starts_with('"') && value.ends_with('"') && value.len() >= 2) {
        value.to_owned()
    } else {
        format!("\"{}\"", value.replace(['"', '\\', '$', '`'], ""))
    }
}

type Built = Option<(Vec<BundleFile>, Vec<BundleValue>)>;

fn drfc(
    request: &BundleRequest,
    problems: &mut Vec<Finding>,
    warnings: &mut Vec<Finding>,
) -> Built {
    let advance = round_robin(request, problems, warnings);
    let reverse = if request.reversed { "True" } else { "False" };
    let mut set: Vec<(&'static str, String, String)> = vec![
        (
            "DR_WORLD_NAME",
            request.track.file_stem.to_owned(),
            format!("the track: {}", request.track.display_name()),
        ),
        (
            "DR_TRAIN_REVERSE_DIRECTION",
            reverse.to_owned(),
            match request.reversed {
                true => format!(
                    "True: trained {}, against the route file's direction",
                    driven_direction(request).label()
                ),
                false => format!(
                    "False: trained {}, the route file's direction",
                    driven_direction(request).label()
                ),
            },
        ),
        (
            "DR_EVAL_REVERSE_DIRECTION",
            reverse.to_owned(),
            "evaluated in the direction it trains in".to_owned(),
        ),
        (
            "DR_TRAIN_ROUND_ROBIN_ADVANCE_DIST",
            number(advance),
            format!(
                "share of the lap the start moves per episode: ({} episodes / {} workers) × \
                 {} = 1, DRfC's multi-worker rule",
                request.hyperparameters.num_episodes_between_training,
                request.workers,
                number(advance)
            ),
        ),
        (
            "DR_LOCAL_S3_MODEL_PREFIX",
            request.name.clone(),
            "where the model goes in the bucket: the experiment's name, so that no older model \
             is overwritten"
                .to_owned(),
        ),
    ];
    for line in race_keys::drfc_run_env(&request.scenario) {
        set.push((line.key, line.value, line.note.to_owned()));
    }
    // Every set key is one of the template's: a key DRfC does not read is a bug here.
    if let Some((key, ..)) = set
        .iter()
        .find(|(key, ..)| targets::drfc_run_env_key(key).is_none())
    {
        problems.push(finding(
            Input::Race,
            format!("{key} is not a key of DRfC's template-run.env"),
        ));
        return None;
    }
    let mut run_env = format!(
        "# DeepRacer for Cloud run.env of the experiment {name}, written by Reward Studio {version}.\n\
         # Every key of DRfC's defaults/template-run.env ({DRFC_SNAPSHOT}), in its order, at\n\
         # its default unless a comment above it says what this bundle set.\n",
        name = request.name,
        version = env!("CARGO_PKG_VERSION"),
    );
    let mut values = Vec::new();
    for key in DRFC_RUN_ENV {
        match set.iter().find(|(name, ..)| *name == key.name) {
            Some((_, value, note)) => {
                let value = env_value(value);
                run_env.push_str(&format!("# {note}\n{}={value}\n", key.name));
                values.push(BundleValue {
                    file: "run.env",
                    key: key.name.to_owned(),
                    value,
                    note: note.clone(),
                });
            }
            None => {
                let default = key.default.trim();
                let hash = if key.commented_out { "# " } else { "" };
                run_env.push_str(&format!("{hash}{}={default}\n", key.name));
            }
        }
    }
    let mut system_env = format!(
        "# DeepRacer for Cloud system.env lines of the experiment {name}: set these two in your\n\
         # installation's system.env (the rest of that file is your machine's, left as it is).\n",
        name = request.name,
    );
    for (key, value, note) in [
        (
            "DR_WORKERS",
            request.workers.to_string(),
            "Number of RoboMaker workers; the episodes of an iteration are shared among them."
                .to_owned(),
        ),
        (
            "DR_EXPERIMENT_NAME",
            request.name.clone(),
            format!(
                "The experiment folder (experiments/{}/) DRfC reads run.env and custom_files \
                 from.",
                request.name
            ),
        ),
    ] {
        system_env.push_str(&format!("# {note}\n{key}={value}\n"));
        values.push(BundleValue {
            file: "system.env",
            key: key.to_owned(),
            value,
            note,
        });
    }
    let hyperparameters = drfc_hyperparameters(&request.hyperparameters);
    let metadata = metadata_of(request).to_json_without_indices();
    values.extend(json_values(
        "custom_files/hyperparameters.json",
        &hyperparameters,
    ));
    values.extend(json_values("custom_files/model_metadata.json", &metadata));
    let readme = drfc_readme(request, warnings);
    let mut files = vec![
        BundleFile {
            path: "README.md",
            text: readme,
        },
        BundleFile {
            path: "run.env",
            text: run_env,
        },
        BundleFile {
            path: "system.env",
            text: system_env,
        },
    ];
    files.extend(custom_files(request, metadata, hyperparameters));
    Some((files, values))
}

/// `custom_files/`: the reward, `model_metadata.json` and `hyperparameters.json`, as both
/// targets take them.
fn custom_files(
    request: &BundleRequest,
    metadata: String,
    hyperparameters: String,
) -> [BundleFile; 3] {
    [
        BundleFile {
            path: "custom_files/reward_function.py",
            text: request.reward.clone(),
        },
        BundleFile {
            path: "custom_files/model_metadata.json",
            text: metadata,
        },
        BundleFile {
            path: "custom_files/hyperparameters.json",
            text: hyperparameters,
        },
    ]
}

fn metadata_of(request: &BundleRequest) -> ModelMetadata {
    let mut metadata = ModelMetadata::new(request.action_space.clone());
    metadata.sensor = request
        .sensors
        .names()
        .into_iter()
        .map(str::to_owned)
        .collect();
    metadata
}

/// DRfC's 14 hyperparameters: ours in place of the seven the preview trains with, DRfC's
/// defaults for the rest.
fn hyperparameter_map(h: &Hyperparameters) -> Map<String, Value> {
    let ours = serde_json::to_value(h).expect("hyperparameters serialise");
    DRFC_HYPERPARAMETERS
        .iter()
        .map(|(key, default)| {
            let value = ours
                .get(*key)
                .cloned()
                .unwrap_or_else(|| serde_json::from_str(default).expect("the table's JSON"));
            ((*key).to_owned(), value)
        })
        .collect()
}

/// `hyperparameters.json` as DRfC's defaults write it ([`hyperparameter_map`]).
fn drfc_hyperparameters(h: &Hyperparameters) -> String {
    let map = hyperparameter_map(h);
    let mut text = serde_json::to_string_pretty(&Value::Object(map)).expect("JSON serialises");
    text.push('\n');
    text
}

/// The leaves of a JSON file as values: a pointer each, its value as compact JSON.
fn json_values(file: &'static str, text: &str) -> Vec<BundleValue> {
    fn walk(file: &'static str, pointer: String, value: &Value, out: &mut Vec<BundleValue>) {
        match value {
            Value::Object(map) => {
                for (key, value) in map {
                    walk(file, format!("{pointer}/{key}"), value, out);
                }
            }
            Value::Array(items) => {
                for (i, value) in items.iter().enumerate() {
                    walk(file, format!("{pointer}/{i}"), value, out);
                }
            }
            leaf => out.push(BundleValue {
                file,
                key: pointer,
                value: match leaf {
                    Value::String(s) if s.chars().count() > 80 => {
                        format!("({} characters)", s.chars().count())
                    }
                    _ => leaf.to_string(),
                },
                note: String::new(),
            }),
        }
    }
    let mut out = Vec::new();
    if let Ok(value) = serde_json::from_str::<Value>(text) {
        walk(file, String::new(), &value, &mut out);
    }
    out
}

fn warnings_section(warnings: &[Finding]) -> String {
    if warnings.is_empty() {
        "## Warnings\n\nNone.\n".to_owned()
    } else {
        let list: String = warnings.iter().map(|w| format!("- {w}\n")).collect();
        format!("## Warnings\n\n{list}")
    }
}

fn summary_lines(request: &BundleRequest) -> String {
    let h = &request.hyperparameters;
    format!(
        "- Track: {} (`{}`), driven {}\n\
         - Race: {}\n\
         - Reward: {} ({} characters)\n\
         - Action space: {}; sensors {}\n\
         - PPO: {} episodes between training, batch {}, {} epochs, lr {}, entropy {}, \
         discount {}, {} loss\n\
         - Training time: {} minutes\n",
        request.track.display_name(),
        request.track.file_stem,
        driven_direction(request).label(),
        request.scenario.race_type().code(),
        request.reward_origin,
        request.reward.chars().count(),
        request.action_space.summary(),
        request.sensors.names().join(" + "),
        h.num_episodes_between_training,
        h.batch_size,
        h.num_epochs,
        number(h.lr),
        number(h.beta_entropy),
        number(h.discount_factor),
        match h.loss_type {
            LossType::Huber => "huber",
            LossType::MeanSquaredError => "mean squared error",
        },
        request.minutes,
    )
}

fn drfc_readme(request: &BundleRequest, warnings: &[Finding]) -> String {
    let name = &request.name;
    format!(
        "# {name}: a DeepRacer for Cloud experiment\n\n\
         Written by Reward Studio {version} for {workers} worker(s).\n\n\
         {summary}\n\
         ## Files\n\n\
         - `run.env`: the training (track, direction, race, round robin, model prefix). Every key \
         of DRfC's `defaults/template-run.env`; the ones set here have a comment above them.\n\
         - `system.env`: the two lines to set in your installation's `system.env` \
         (`DR_WORKERS`, `DR_EXPERIMENT_NAME`); nothing of your machine's.\n\
         - `custom_files/reward_function.py`: the reward.\n\
         - `custom_files/model_metadata.json`: the action space, sensors and network.\n\
         - `custom_files/hyperparameters.json`: PPO's settings, with DRfC's defaults for the \
         rest.\n\n\
         ## Start it\n\n\
         From your DRfC installation (`$DR_DIR`), with this folder unpacked as \
         `experiments/{name}/`:\n\n\
         ```\n\
         cd \"$DR_DIR\"\n\
         mkdir -p experiments\n\
         unzip /path/to/{name}.zip -d experiments/ # or copy the folder there\n\
         # set DR_WORKERS={workers} in system.env (see system.env here)\n\
         source bin/activate.sh -e {name} # or DR_EXPERIMENT_NAME={name} in system.env, then dr-update\n\
         dr-upload-custom-files\n\
         dr-start-training\n\
         ```\n\n\
         DRfC has no time limit: stop it with `dr-stop-training` after {minutes} minutes, or it \
         ends after `term_cond_max_episodes` episodes (hyperparameters.json). The model is \
         written under `{name}/` in the bucket (`DR_LOCAL_S3_MODEL_PREFIX`).\n\n\
         {warnings}\n\
         ## Where the keys come from\n\n\
         DeepRacer for Cloud {DRFC_SNAPSHOT}: `defaults/template-run.env`, \
         `defaults/template-system.env`, `defaults/hyperparameters.json`, \
         `defaults/model_metadata.json`, `docs/multi_worker.md` and `docs/multi_run.md`.\n",
        version = env!("CARGO_PKG_VERSION"),
        workers = request.workers,
        summary = summary_lines(request),
        minutes = request.minutes,
        warnings = warnings_section(warnings),
    )
}

/// DROA's `TrackDirection` of a direction.
fn droa_direction(direction: Direction) -> &'static str {
    match direction {
        Direction::Clockwise => "CLOCKWISE",
        Direction::CounterClockwise => "COUNTER_CLOCKWISE",
    }
}

fn check_range(
    problems: &mut Vec<Finding>,
    input: Input,
    what: &str,
    shape: &str,
    value: f64,
    (low, high): (f64, f64),
) {
    if !(low..=high).contains(&value) {
        problems.push(finding(
            input,
            format!(
                "{what} {} is outside DeepRacer-on-AWS's {} to {} ({shape})",
                number(value),
                number(low),
                number(high)
            ),
        ));
    }
}

/// DROA's `ActionSpace` of ours, within its ranges.
fn droa_action_space(space: &ActionSpace, problems: &mut Vec<Finding>) -> Value {
    let input = Input::ActionSpace;
    match space {
        Continuous {
            speed_mps,
            steering_angle_deg,
        } => {
            let speed = droa::CONTINUOUS_SPEED_MPS;
            check_range(
                problems,
                input,
                "the low speed",
                "ContinuousSpeedValue, m/s",
                speed_mps.low,
                speed,
            );
            check_range(
                problems,
                input,
                "the high speed",
                "ContinuousSpeedValue, m/s",
                speed_mps.high,
                speed,
            );
            check_range(
                problems,
                input,
                "the low steering angle",
                "ContinuousSteeringAngleLow, °",
                steering_angle_deg.low,
                droa::CONTINUOUS_STEERING_LOW_DEG,
            );
            check_range(
                problems,
                input,
                "the high steering angle",
                "ContinuousSteeringAngleHigh, °",
                steering_angle_deg.high,
                droa::CONTINUOUS_STEERING_HIGH_DEG,
            );
            json!({ "continous": {
                "lowSpeed": speed_mps.low,
                "highSpeed": speed_mps.high,
                "lowSteeringAngle": steering_angle_deg.low,
                "highSteeringAngle": steering_angle_deg.high,
            }})
        }
        Discrete { actions } => {
            let (least, most) = droa::DISCRETE_ACTIONS;
            if !(least..=most).contains(&actions.len()) {
                problems.push(finding(
                    input,
                    format!(
                        "{} actions: DeepRacer-on-AWS takes {least} to {most} \
                         (DiscreteActionSpace)",
                        actions.len()
                    ),
                ));
            }
            for (i, a) in actions.iter().enumerate() {
                check_range(
                    problems,
                    input,
                    &format!("action {i}'s speed"),
                    "DiscreteSpeed, m/s",
                    a.speed_mps,
                    droa::DISCRETE_SPEED_MPS,
                );
                check_range(
                    problems,
                    input,
                    &format!("action {i}'s steering angle"),
                    "DiscreteSteeringAngle, °",
                    a.steering_angle_deg,
                    droa::DISCRETE_STEERING_DEG,
                );
            }
            let list: Vec<Value> = actions
                .iter()
                .map(|a| json!({ "speed": a.speed_mps, "steeringAngle": a.steering_angle_deg }))
                .collect();
            json!({ "discrete": list })
        }
    }
}

/// DROA's `Hyperparameters` of ours, within its ranges.
fn droa_hyperparameters(h: &Hyperparameters, problems: &mut Vec<Finding>) -> Value {
    let input = Input::Hyperparameters;
    let (least, most) = droa::NUM_EPOCHS;
    if !(least..=most).contains(&h.num_epochs) {
        problems.push(finding(
            input,
            format!(
                "num_epochs {} is outside DeepRacer-on-AWS's {least} to {most} \
                 (Hyperparameters.num_epochs)",
                h.num_epochs
            ),
        ));
    }
    check_range(
        problems,
        input,
        "lr",
        "Hyperparameters.lr, Float",
        h.lr,
        droa::LR,
    );
    let (least, most) = droa::EPISODES_BETWEEN_TRAINING;
    if !(least..=most).contains(&h.num_episodes_between_training) {
        problems.push(finding(
            input,
            format!(
                "num_episodes_between_training {} is outside DeepRacer-on-AWS's {least} to \
                 {most}",
                h.num_episodes_between_training
            ),
        ));
    }
    // DRfC's file less what DROA's PPO does not take, its loss in DROA's spelling.
    let mut map = hyperparameter_map(h);
    map.retain(|key, _| droa::PPO_HYPERPARAMETERS.contains(&key.as_str()));
    map.insert(
        "loss_type".to_owned(),
        json!(match h.loss_type {
            LossType::Huber => "huber",
            LossType::MeanSquaredError => "mean_squared_error",
        }),
    );
    Value::Object(map)
}

/// DROA's `Sensors` of ours.
fn droa_sensors(sensors: Sensors) -> Value {
    let mut value = json!({ "camera": sensors.names()[0] });
    if sensors.lidar {
        value["lidar"] = json!("LIDAR");
    }
    value
}

/// A description DROA takes (`^[a-zA-Z0-9- ]+$`, 1–255).
fn droa_description(request: &BundleRequest) -> String {
    let text = format!(
        "Reward Studio {} {} on {}",
        env!("CARGO_PKG_VERSION"),
        request.reward_origin,
        request.track.display_name()
    );
    let mut kept: String = text
        .chars()
        .map(|c| match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | ' ' | '-' => c,
            '.' | ':' => '-',
            _ => ' ',
        })
        .collect::<String>()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    kept.truncate(droa::DESCRIPTION_MAX_CHARS);
    kept.trim_end().to_owned()
}

fn droa_bundle(
    request: &BundleRequest,
    problems: &mut Vec<Finding>,
    warnings: &mut Vec<Finding>,
) -> Built {
    let entry = request.track;
    if !droa::TRACK_IDS.contains(&entry.track_id.as_str()) {
        problems.push(finding(
            Input::Track,
            format!("DeepRacer-on-AWS has no track {} (TrackId)", entry.track_id),
        ));
    }
    let direction = driven_direction(request);
    if !entry.has_both_directions && direction != entry.direction {
        problems.push(finding(
            Input::Track,
            format!(
                "{} is raced {} only on DeepRacer-on-AWS (TrackDirection, the console's \
                 enabledDirections); DeepRacer for Cloud can train it reversed",
                entry.name,
                entry.direction.label()
            ),
        ));
    }
    if request.workers != 1 {
        warnings.push(finding(
            Input::Workers,
            "DeepRacer-on-AWS chooses its own workers: the number is not sent",
        ));
    }
    let mut training = json!({
        "trackConfig": {
            "trackId": entry.track_id,
            "trackDirection": droa_direction(direction),
        },
        "maxTimeInMinutes": request.minutes,
    });
    match race_keys::droa_race(&request.scenario) {
        Ok(race) => {
            warnings.extend(race.warnings.into_iter().map(|w| finding(Input::Race, w)));
            if let Value::Object(members) = race.json {
                for (key, value) in members {
                    training[key] = value;
                }
            }
        }
        Err(reasons) => problems.extend(reasons.into_iter().map(|r| finding(Input::Race, r))),
    }
    let before = problems.len();
    let action_space = droa_action_space(&request.action_space, problems);
    if problems.len() == before
        && let Err(e) = request.action_space.validate()
    {
        problems.push(finding(Input::ActionSpace, e.to_string()));
    }
    let hyperparameters = droa_hyperparameters(&request.hyperparameters, problems);
    let body = json!({ "modelDefinition": {
        "name": request.name,
        "description": droa_description(request),
        "carCustomization": { "carColor": "RED", "carShell": "DEEPRACER" },
        "trainingConfig": training,
        "metadata": {
            "agentAlgorithm": "PPO",
            "rewardFunction": request.reward,
            "hyperparameters": hyperparameters,
            "actionSpace": action_space,
            "sensors": droa_sensors(request.sensors),
        },
    }});
    let mut create_model = serde_json::to_string_pretty(&body).expect("JSON serialises");
    create_model.push('\n');
    let mut values = json_values("create_model.json", &create_model);
    let metadata = metadata_of(request).to_json();
    let hyperparameters_file = drfc_hyperparameters(&request.hyperparameters);
    values.extend(json_values("custom_files/model_metadata.json", &metadata));
    let readme = droa_readme(request, warnings);
    let mut files = vec![
        BundleFile {
            path: "README.md",
            text: readme,
        },
        BundleFile {
            path: "create_model.json",
            text: create_model,
        },
    ];
    files.extend(custom_files(request, metadata, hyperparameters_file));
    Some((files, values))
}

fn droa_readme(request: &BundleRequest, warnings: &[Finding]) -> String {
    let name = &request.name;
    format!(
        "# {name}: a DeepRacer-on-AWS model\n\n\
         Written by Reward Studio {version}.\n\n\
         {summary}\n\
         ## Files\n\n\
         - `create_model.json`: the body of DeepRacer-on-AWS's `CreateModel` request \
         (`POST /models`, `{{\"modelDefinition\": …}}`), within every limit of its API model.\n\
         - `custom_files/reward_function.py`, `model_metadata.json`, `hyperparameters.json`: \
         the same training as files, for the console's form or an import.\n\n\
         ## Start it\n\n\
         In the console, **Create model** with the values above (paste \
         `custom_files/reward_function.py` as the reward function), or send \
         `create_model.json` as the body of `POST /models` to your installation's API with your \
         credentials. The training stops after {minutes} minutes (`maxTimeInMinutes`).\n\n\
         {warnings}\n\
         ## Where the keys come from\n\n\
         {DROA_SOURCE}.\n",
        version = env!("CARGO_PKG_VERSION"),
        summary = summary_lines(request),
        minutes = request.minutes,
        warnings = warnings_section(warnings),
    )
}
