//! `reward-studio bundle`: a training as DeepRacer for Cloud and DeepRacer-on-AWS take it.
//! The truth is ../shared/TARGETS.md, read here on its own: DRfC's template keys and its
//! defaults' keys and types (§1), and DeepRacer-on-AWS's `CreateModel` shapes (§2), checked
//! member by member by a small reader of the tables (required members, enums, ranges, lengths,
//! patterns, unions). run.env is read back by bash, as DRfC reads it.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use reward_studio::deepracer::action_space::{Action, ActionSpace, Interval};
use reward_studio::deepracer::objects::{FixedObstacle, Lane, ObstacleLayout, Obstacles, Scenario};
use reward_studio::export::bundle::{
    Bundle, BundleRequest, Camera, Input, Sensors, Target, bundle,
};
use reward_studio::export::export_python;
use reward_studio::reward::presets;
use reward_studio::track::catalog;
use reward_studio::train::ppo::Hyperparameters;
use serde_json::Value;

use super::cli::{reward_studio, stderr, stdout};
use super::race_keys::{sourced, targets_table};

fn targets_md() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/TARGETS.md"))
        .unwrap()
}

fn shared(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(path)
}

fn discrete() -> ActionSpace {
    let mut actions = Vec::new();
    for steering in [-30.0, -15.0, 0.0, 15.0, 30.0] {
        for speed in [1.0, 2.0, 3.0] {
            actions.push(Action {
                steering_angle_deg: steering,
                speed_mps: speed,
            });
        }
    }
    ActionSpace::Discrete { actions }
}

fn boxes() -> Scenario {
    Scenario {
        obstacles: Some(Obstacles {
            count: 2,
            layout: ObstacleLayout::Fixed {
                positions: vec![
                    FixedObstacle {
                        fraction: 0.25,
                        lane: Lane::Inner,
                    },
                    FixedObstacle {
                        fraction: 0.6,
                        lane: Lane::Outer,
                    },
                ],
            },
            ..Obstacles::default()
        }),
        bots: None,
    }
}

/// The rewards of the cases: the paper preset's export and a real file that passes the
/// validator as written.
fn rewards() -> Vec<(String, String)> {
    vec![
        (
            export_python(&presets::preset("paper").unwrap()).unwrap(),
            "the paper preset".to_owned(),
        ),
        (
            std::fs::read_to_string(shared("rewards/drfc-default.py")).unwrap(),
            "drfc-default.py".to_owned(),
        ),
    ]
}

fn request(target: Target) -> BundleRequest {
    let (reward, reward_origin) = rewards().remove(0);
    BundleRequest {
        target,
        name: "paper-reinvent".to_owned(),
        track: catalog::find("reinvent_base").unwrap(),
        reversed: false,
        reward,
        reward_origin,
        action_space: ActionSpace::default(),
        sensors: Sensors::default(),
        hyperparameters: Hyperparameters::default(),
        scenario: Scenario::default(),
        workers: 1,
        minutes: 60,
    }
}

/// Every case of the issue: two rewards × a continuous and a discrete space × 1 and 3 workers
/// × time trial and object avoidance, on re:Invent 2018.
fn cases(target: Target) -> Vec<BundleRequest> {
    let mut all = Vec::new();
    for (reward, origin) in rewards() {
        for space in [ActionSpace::default(), discrete()] {
            for workers in [1, 3] {
                for scenario in [Scenario::default(), boxes()] {
                    let stereo = scenario.obstacles.is_some();
                    all.push(BundleRequest {
                        reward: reward.clone(),
                        reward_origin: origin.clone(),
                        action_space: space.clone(),
                        workers,
                        scenario,
                        sensors: Sensors {
                            camera: if stereo {
                                Camera::Stereo
                            } else {
                                Camera::FrontFacing
                            },
                            lidar: false,
                        },
                        hyperparameters: Hyperparameters {
                            num_episodes_between_training: if workers == 3 { 30 } else { 20 },
                            ..Hyperparameters::default()
                        },
                        ..request(target)
                    });
                }
            }
        }
    }
    all
}

/// The `KEY` of each `KEY=value` line (commented lines left out).
fn env_keys(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_once('=').expect("KEY=value").0.to_owned())
        .collect()
}

/// The JSON type of a value: what "same types" compares.
fn kind(value: &Value) -> &'static str {
    match value {
        Value::Number(n) if n.is_f64() => "float",
        Value::Number(_) => "integer",
        Value::String(_) => "string",
        Value::Bool(_) => "bool",
        Value::Array(_) => "list",
        Value::Object(_) => "object",
        Value::Null => "null",
    }
}

/// TARGETS.md's defaults of DRfC's `hyperparameters.json`: key → JSON value.
fn drfc_hyperparameter_defaults() -> HashMap<String, Value> {
    let text = targets_md();
    let start = text
        .find("**Defaults** of `defaults/hyperparameters.json`:")
        .unwrap();
    let bullet = &text[start..];
    let bullet = &bullet[..bullet.find("\n- ").unwrap()];
    let body = bullet.split_once(':').unwrap().1.replace('\n', " ");
    body.trim()
        .trim_end_matches('.')
        .split(", ")
        .map(|entry| {
            let (key, value) = entry.trim().split_once(' ').unwrap();
            (
                key.trim_matches('`').to_owned(),
                serde_json::from_str(value.trim()).unwrap(),
            )
        })
        .collect()
}

fn check_drfc(bundle: &Bundle, request: &BundleRequest) {
    let run_env = bundle.file("run.env").unwrap();
    let system_env = bundle.file("system.env").unwrap();
    let template: Vec<(String, String, bool)> = targets_table("#### `defaults/template-run.env`");
    let run_keys: BTreeSet<String> = template.iter().map(|(k, ..)| k.clone()).collect();
    let system_keys: BTreeSet<String> = targets_table("#### `defaults/template-system.env`")
        .into_iter()
        .map(|(k, ..)| k)
        .collect();
    // Every key written is one of the templates'; run.env has every one the template sets
    // (DRfC reads run.env from the experiment folder alone).
    let written = env_keys(run_env);
    for key in &written {
        assert!(run_keys.contains(key), "{key} is not in template-run.env");
    }
    let uncommented: Vec<String> = template
        .iter()
        .filter(|(_, _, commented)| !commented)
        .map(|(k, ..)| k.clone())
        .collect();
    assert_eq!(
        written, uncommented,
        "run.env's keys in the template's order"
    );
    let system_written = env_keys(system_env);
    assert_eq!(system_written, ["DR_WORKERS", "DR_EXPERIMENT_NAME"]);
    for key in &system_written {
        assert!(
            system_keys.contains(key),
            "{key} is not in template-system.env"
        );
    }
    // The multi-worker rule, on the values bash reads.
    let env = sourced(&format!("{run_env}{system_env}"));
    let hyperparameters: Value =
        serde_json::from_str(bundle.file("custom_files/hyperparameters.json").unwrap()).unwrap();
    let episodes = hyperparameters["num_episodes_between_training"]
        .as_f64()
        .unwrap();
    let workers: f64 = env["DR_WORKERS"].parse().unwrap();
    let advance: f64 = env["DR_TRAIN_ROUND_ROBIN_ADVANCE_DIST"].parse().unwrap();
    assert_eq!(workers, request.workers as f64);
    assert!(
        ((episodes / workers) * advance - 1.0).abs() < 1e-12,
        "({episodes} / {workers}) × {advance} ≠ 1"
    );
    assert_eq!(env["DR_WORLD_NAME"], "reinvent_base");
    assert_eq!(env["DR_EXPERIMENT_NAME"], request.name);
    assert_eq!(
        env["DR_RACE_TYPE"],
        request.scenario.race_type().code(),
        "the race"
    );
    if request.scenario.obstacles.is_some() {
        assert_eq!(env["DR_OA_OBJECT_POSITIONS"], "0.25,1;0.6,-1");
        assert_eq!(env["DR_OA_NUMBER_OF_OBSTACLES"], "2");
    }
    // hyperparameters.json: DRfC's defaults' keys, each of its type.
    let defaults = drfc_hyperparameter_defaults();
    assert_eq!(defaults.len(), 14);
    let ours = hyperparameters.as_object().unwrap();
    let our_keys: BTreeSet<&String> = ours.keys().collect();
    let their_keys: BTreeSet<&String> = defaults.keys().collect();
    assert_eq!(our_keys, their_keys);
    for (key, default) in &defaults {
        assert_eq!(
            kind(&ours[key]),
            kind(default),
            "hyperparameters.json {key}"
        );
    }
    assert_eq!(ours["lr"], 0.0003);
    assert_eq!(ours["loss_type"], "huber");
    // model_metadata.json: DRfC's keys and types.
    let metadata: Value =
        serde_json::from_str(bundle.file("custom_files/model_metadata.json").unwrap()).unwrap();
    let keys: BTreeSet<&str> = metadata
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let listed: BTreeSet<&str> = [
        "action_space",
        "sensor",
        "neural_network",
        "training_algorithm",
        "action_space_type",
        "version",
    ]
    .into();
    assert_eq!(keys, listed);
    assert_eq!(metadata["version"], "5");
    assert_eq!(metadata["training_algorithm"], "clipped_ppo");
    assert_eq!(kind(&metadata["sensor"]), "list");
    match &request.action_space {
        ActionSpace::Discrete { actions } => {
            assert_eq!(metadata["action_space_type"], "discrete");
            let list = metadata["action_space"].as_array().unwrap();
            assert_eq!(list.len(), actions.len());
            for item in list {
                let keys: BTreeSet<&str> = item
                    .as_object()
                    .unwrap()
                    .keys()
                    .map(String::as_str)
                    .collect();
                assert_eq!(keys, ["speed", "steering_angle"].into());
            }
        }
        ActionSpace::Continuous { .. } => {
            assert_eq!(metadata["action_space_type"], "continuous");
            assert_eq!(metadata["action_space"]["speed"]["low"], 0.5);
            assert_eq!(metadata["action_space"]["steering_angle"]["high"], 30.0);
        }
    }
    assert_eq!(
        bundle.file("custom_files/reward_function.py").unwrap(),
        request.reward
    );
    let readme = bundle.file("README.md").unwrap();
    for needed in [
        "dr-upload-custom-files",
        "dr-start-training",
        &format!("-e {}", request.name),
        "template-run.env",
        "@2eb1a1f",
    ] {
        assert!(readme.contains(needed), "README lacks {needed}");
    }
}

/// Every value the bundle lists is in its file as listed: `KEY=value` in an env file, the leaf
/// at the JSON pointer in a JSON file (`file_text` gives a file's text by its path).
pub(crate) fn values_are_the_files(bundle: &Bundle, file_text: impl Fn(&str) -> String) {
    assert!(!bundle.values.is_empty());
    for value in &bundle.values {
        let text = file_text(value.file);
        if value.file.ends_with(".env") {
            assert!(
                text.contains(&format!("\n{}={}\n", value.key, value.value)),
                "{} {}",
                value.file,
                value.key
            );
        } else {
            let json: Value = serde_json::from_str(&text).unwrap();
            assert_eq!(json.pointer(&value.key).unwrap().to_string(), value.value);
        }
    }
}

#[test]
fn drfc_bundles_keep_to_the_templates_and_the_multi_worker_rule() {
    let all = cases(Target::Drfc);
    assert_eq!(all.len(), 16);
    for request in &all {
        let bundle = bundle(request).unwrap_or_else(|e| panic!("{e}"));
        check_drfc(&bundle, request);
        values_are_the_files(&bundle, |path| bundle.file(path).unwrap().to_owned());
    }
}

#[test]
fn the_multi_worker_rule_is_adjusted_or_explained() {
    // 20 episodes over 3 workers: the advance still makes the product 1, and a warning on the
    // workers names the episode counts that share evenly.
    let uneven = BundleRequest {
        workers: 3,
        ..request(Target::Drfc)
    };
    let bundle = bundle(&uneven).unwrap();
    let warning = bundle
        .warnings
        .iter()
        .find(|w| w.input == Input::Workers)
        .expect("a warning on the workers");
    assert!(warning.text.contains("18 or 21"), "{}", warning.text);
    check_drfc(&bundle, &uneven);
    // More workers than episodes: refused.
    let too_many = BundleRequest {
        workers: 25,
        ..request(Target::Drfc)
    };
    let e = reward_studio::export::bundle::bundle(&too_many).unwrap_err();
    assert!(e.problems.iter().any(|p| p.input == Input::Workers));
    // A long iteration: the steps warning is on the hyperparameters.
    let long = BundleRequest {
        hyperparameters: Hyperparameters {
            num_episodes_between_training: 60,
            ..Hyperparameters::default()
        },
        ..request(Target::Drfc)
    };
    let bundle = reward_studio::export::bundle::bundle(&long).unwrap();
    assert!(
        bundle
            .warnings
            .iter()
            .any(|w| w.input == Input::Hyperparameters && w.text.contains("10000")),
        "{:?}",
        bundle.warnings
    );
}

/// One shape of TARGETS.md §2: structure or union, and its members.
struct Shape {
    union: bool,
    members: Vec<Member>,
}

struct Member {
    name: String,
    shape: String,
    required: bool,
    constraint: String,
}

/// TARGETS.md §2's shapes by name, and the `TrackId` values.
fn droa_model() -> (HashMap<String, Shape>, Vec<String>) {
    let text = targets_md();
    let section = &text[text.find("## 2. DeepRacer-on-AWS").unwrap()..];
    let mut shapes = HashMap::new();
    let lines: Vec<&str> = section.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        let Some(rest) = line.strip_prefix('`') else {
            continue;
        };
        let Some((name, kind)) = rest.split_once("` (") else {
            continue;
        };
        let members = lines[i + 1..]
            .iter()
            .skip_while(|l| !l.starts_with("| member"))
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .map(|l| {
                let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
                Member {
                    name: cells[0].trim_matches('`').to_owned(),
                    shape: cells[1].trim_matches('`').to_owned(),
                    required: cells[2] == "yes",
                    constraint: cells[3].to_owned(),
                }
            })
            .collect();
        shapes.insert(
            name.to_owned(),
            Shape {
                union: kind.starts_with("union"),
                members,
            },
        );
    }
    let ids_line = section
        .lines()
        .find(|l| l.starts_with("Track ids"))
        .unwrap();
    let ids = ids_line
        .split_once(": ")
        .unwrap()
        .1
        .split(", ")
        .map(|id| id.trim().trim_matches('`').to_owned())
        .collect();
    (shapes, ids)
}

/// Whether `text` matches a pattern of the form `^[class]+$` (the only form §2 uses).
fn matches_pattern(pattern: &str, text: &str) -> bool {
    let class = pattern
        .strip_prefix("^[")
        .and_then(|p| p.strip_suffix("]+$"))
        .unwrap_or_else(|| panic!("a pattern of another form: {pattern}"));
    let chars: Vec<char> = class.chars().collect();
    let mut tests: Vec<Box<dyn Fn(char) -> bool>> = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        match chars[i] {
            '\\' => {
                let which = chars[i + 1];
                tests.push(match which {
                    's' => Box::new(char::is_whitespace),
                    'S' => Box::new(|c: char| !c.is_whitespace()),
                    other => panic!("escape \\{other}"),
                });
                i += 2;
            }
            low if i + 2 < chars.len() && chars[i + 1] == '-' => {
                let high = chars[i + 2];
                tests.push(Box::new(move |c| (low..=high).contains(&c)));
                i += 3;
            }
            literal => {
                tests.push(Box::new(move |c| c == literal));
                i += 1;
            }
        }
    }
    !text.is_empty() && text.chars().all(|c| tests.iter().any(|t| t(c)))
}

/// `a–b` as numbers (`≥ a`: no upper end).
fn bounds(text: &str) -> (f64, f64) {
    if let Some(low) = text.strip_prefix("≥ ") {
        return (low.parse().unwrap(), f64::INFINITY);
    }
    // The dash between is an en dash; the numbers may be negative (an ASCII minus).
    let (low, high) = text.split_once('–').unwrap();
    (low.parse().unwrap(), high.parse().unwrap())
}

/// Every way `value` at `path` breaks shape `name`'s table.
fn check_shape(
    model: &(HashMap<String, Shape>, Vec<String>),
    name: &str,
    value: &Value,
    path: &str,
    errors: &mut Vec<String>,
) {
    let shape = &model.0[name];
    let Some(object) = value.as_object() else {
        errors.push(format!("{path}: not an object ({name})"));
        return;
    };
    for key in object.keys() {
        if !shape.members.iter().any(|m| &m.name == key) {
            errors.push(format!("{path}/{key}: not a member of {name}"));
        }
    }
    if shape.union && object.len() != 1 {
        errors.push(format!("{path}: a union ({name}) holds exactly one member"));
    }
    for member in &shape.members {
        let at = format!("{path}/{}", member.name);
        match object.get(&member.name) {
            None if member.required => errors.push(format!("{at}: required by {name}")),
            None => {}
            Some(v) => check_member(model, member, v, &at, errors),
        }
    }
}

fn check_member(
    model: &(HashMap<String, Shape>, Vec<String>),
    member: &Member,
    value: &Value,
    at: &str,
    errors: &mut Vec<String>,
) {
    let mut say = |what: String| errors.push(format!("{at} ({}): {what}", member.shape));
    if member.shape.ends_with("Integer") && !value.is_i64() {
        say(format!("{value} is not an integer"));
    }
    let mut item_shape = None;
    for part in member.constraint.split("; ").filter(|p| !p.is_empty()) {
        if let Some(range) = part.strip_prefix("length ") {
            let (low, high) = bounds(range);
            let length = match value {
                Value::String(s) => s.chars().count(),
                Value::Array(a) => a.len(),
                _ => {
                    say(format!("{value} has no length"));
                    continue;
                }
            } as f64;
            if !(low..=high).contains(&length) {
                say(format!("length {length} outside {range}"));
            }
        } else if let Some(pattern) = part.strip_prefix("pattern ") {
            let text = value.as_str().unwrap_or_default();
            if !matches_pattern(pattern.trim_matches('`'), text) {
                say(format!("{text:?} does not match {pattern}"));
            }
        } else if let Some(range) = part.strip_prefix("range ") {
            let (low, high) = bounds(range);
            match value.as_f64() {
                Some(x) if (low..=high).contains(&x) => {}
                _ => say(format!("{value} outside {range}")),
            }
        } else if let Some(list) = part.strip_prefix("one of ") {
            let options: Vec<&str> = list.split(", ").map(|o| o.trim_matches('`')).collect();
            if !value.as_str().is_some_and(|s| options.contains(&s)) {
                say(format!("{value} is not one of {list}"));
            }
        } else if part.starts_with("enum TrackId") {
            if !value
                .as_str()
                .is_some_and(|s| model.1.iter().any(|id| id == s))
            {
                say(format!("{value} is not a TrackId"));
            }
        } else if let Some(item) = part.strip_prefix("list of ") {
            item_shape = Some(item.trim_matches('`').to_owned());
        } else {
            panic!("a constraint this reader does not know: {part}");
        }
    }
    let nested = item_shape.clone().unwrap_or_else(|| member.shape.clone());
    match (item_shape, value) {
        (Some(_), Value::Array(items)) => {
            for (i, item) in items.iter().enumerate() {
                if model.0.contains_key(&nested) {
                    check_shape(model, &nested, item, &format!("{at}/{i}"), errors);
                }
            }
        }
        (Some(_), _) => say(format!("{value} is not a list")),
        (None, _) if model.0.contains_key(&nested) => {
            check_shape(model, &nested, value, at, errors)
        }
        (None, _) => {}
    }
}

fn droa_errors(body: &Value) -> Vec<String> {
    let model = droa_model();
    let mut errors = Vec::new();
    let top: BTreeSet<&str> = body
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(top, ["modelDefinition"].into(), "CreateModel's body");
    check_shape(
        &model,
        "ModelDefinition",
        &body["modelDefinition"],
        "/modelDefinition",
        &mut errors,
    );
    errors
}

#[test]
fn the_reader_of_targets_md_finds_what_breaks_a_shape() {
    // The check itself: it knows every shape, and it fails on each kind of break.
    let model = droa_model();
    for shape in [
        "ModelDefinition",
        "CarCustomization",
        "TrainingConfig",
        "TrackConfig",
        "ObjectAvoidanceConfig",
        "ObjectPosition",
        "ModelMetadata",
        "Hyperparameters",
        "ActionSpace",
        "ContinuousActionSpace",
        "DiscreteActionSpaceItem",
        "Sensors",
    ] {
        assert!(model.0.contains_key(shape), "{shape}");
    }
    assert_eq!(model.1.len(), 62);
    let good = bundle(&request(Target::Droa)).unwrap();
    let body: Value = serde_json::from_str(good.file("create_model.json").unwrap()).unwrap();
    assert_eq!(droa_errors(&body), Vec::<String>::new());
    let broken = |pointer: &str, value: Value| {
        let mut body = body.clone();
        *body.pointer_mut(pointer).unwrap() = value;
        droa_errors(&body)
    };
    let says = |errors: Vec<String>, text: &str| {
        assert!(
            errors.iter().any(|e| e.contains(text)),
            "{text}: {errors:?}"
        )
    };
    says(
        broken("/modelDefinition/name", "a name".into()),
        "ModelName",
    );
    says(
        broken("/modelDefinition/carCustomization/carColor", "MAUVE".into()),
        "CarColor",
    );
    says(
        broken(
            "/modelDefinition/trainingConfig/trackConfig/trackId",
            "Nowhere".into(),
        ),
        "TrackId",
    );
    says(
        broken("/modelDefinition/metadata/hyperparameters/lr", 0.01.into()),
        "outside 1e-08–0.001",
    );
    says(
        broken(
            "/modelDefinition/metadata/hyperparameters/num_epochs",
            2.5.into(),
        ),
        "not an integer",
    );
    says(
        broken(
            "/modelDefinition/metadata/actionSpace/continous/lowSpeed",
            0.3.into(),
        ),
        "ContinuousSpeedValue",
    );
    says(
        broken(
            "/modelDefinition/metadata/sensors",
            serde_json::json!({"radar": "X"}),
        ),
        "not a member of Sensors",
    );
    says(
        broken(
            "/modelDefinition/metadata/actionSpace",
            serde_json::json!({}),
        ),
        "exactly one member",
    );
    let mut missing = body.clone();
    missing["modelDefinition"]["trainingConfig"]
        .as_object_mut()
        .unwrap()
        .remove("maxTimeInMinutes");
    says(droa_errors(&missing), "required by TrainingConfig");
}

#[test]
fn droa_bundles_satisfy_its_api_model() {
    let mut all = cases(Target::Droa);
    // DeepRacer-on-AWS's random layout too.
    all.push(BundleRequest {
        scenario: Scenario {
            obstacles: Some(Obstacles {
                layout: ObstacleLayout::Random,
                ..Obstacles::default()
            }),
            bots: None,
        },
        ..request(Target::Droa)
    });
    for request in &all {
        let bundle = bundle(request).unwrap_or_else(|e| panic!("{e}"));
        let body: Value = serde_json::from_str(bundle.file("create_model.json").unwrap()).unwrap();
        assert_eq!(droa_errors(&body), Vec::<String>::new());
        let definition = &body["modelDefinition"];
        assert_eq!(definition["metadata"]["rewardFunction"], request.reward);
        assert_eq!(
            definition["trainingConfig"]["trackConfig"]["trackId"],
            "reinvent_base"
        );
        assert_eq!(
            definition["trainingConfig"]["trackConfig"]["trackDirection"],
            "COUNTER_CLOCKWISE"
        );
        assert_eq!(
            definition["trainingConfig"]["raceType"],
            request.scenario.race_type().code()
        );
        let space = &definition["metadata"]["actionSpace"];
        match &request.action_space {
            ActionSpace::Discrete { actions } => {
                assert_eq!(space["discrete"].as_array().unwrap().len(), actions.len())
            }
            ActionSpace::Continuous { .. } => assert_eq!(space["continous"]["highSpeed"], 1.0),
        }
        if request.workers > 1 {
            assert!(bundle.warnings.iter().any(|w| w.input == Input::Workers));
        }
        for file in [
            "custom_files/reward_function.py",
            "custom_files/model_metadata.json",
            "custom_files/hyperparameters.json",
            "README.md",
        ] {
            assert!(bundle.file(file).is_some(), "{file}");
        }
    }
}

#[test]
fn droa_refuses_what_its_api_model_refuses_naming_the_limit() {
    let refused = |request: BundleRequest, input: Input, texts: &[&str]| {
        let e = bundle(&request).unwrap_err();
        let problem = e
            .problems
            .iter()
            .find(|p| p.input == input)
            .unwrap_or_else(|| panic!("nothing on {input:?}: {e}"));
        for text in texts {
            assert!(problem.text.contains(text), "{text}: {}", problem.text);
        }
    };
    let mut long = request(Target::Droa).reward;
    while long.chars().count() <= 140_000 {
        long.push_str("# a comment that makes the file longer than DeepRacer-on-AWS takes\n");
    }
    refused(
        BundleRequest {
            reward: long.clone(),
            ..request(Target::Droa)
        },
        Input::Reward,
        &["140000", "RewardFunctionCode"],
    );
    refused(
        BundleRequest {
            action_space: ActionSpace::Continuous {
                speed_mps: Interval {
                    low: 0.3,
                    high: 2.0,
                },
                steering_angle_deg: Interval {
                    low: -30.0,
                    high: 30.0,
                },
            },
            ..request(Target::Droa)
        },
        Input::ActionSpace,
        &["0.3", "0.5 to 4", "ContinuousSpeedValue"],
    );
    refused(
        BundleRequest {
            hyperparameters: Hyperparameters {
                lr: 0.005,
                ..Hyperparameters::default()
            },
            ..request(Target::Droa)
        },
        Input::Hyperparameters,
        &["0.005", "0.001", "Hyperparameters.lr"],
    );
    refused(
        BundleRequest {
            hyperparameters: Hyperparameters {
                num_epochs: 2,
                ..Hyperparameters::default()
            },
            ..request(Target::Droa)
        },
        Input::Hyperparameters,
        &["num_epochs 2", "3 to 10"],
    );
    refused(
        BundleRequest {
            reversed: true,
            ..request(Target::Droa)
        },
        Input::Track,
        &["counter-clockwise only"],
    );
    refused(
        BundleRequest {
            reward: std::fs::read_to_string(shared("rewards/deepracer-analysis-sample.py"))
                .unwrap(),
            ..request(Target::Droa)
        },
        Input::Reward,
        &["validator refuses", "time"],
    );
    refused(
        BundleRequest {
            name: "my model".to_owned(),
            ..request(Target::Droa)
        },
        Input::Name,
        &["^[a-zA-Z0-9-]+$"],
    );
    // DRfC takes the long file and the 0.3 m/s range; the validator's refusal is a warning.
    let drfc = bundle(&BundleRequest {
        reward: long,
        ..request(Target::Drfc)
    })
    .unwrap();
    assert!(drfc.warnings.iter().any(|w| w.input == Input::Reward));
}

#[test]
fn the_cli_writes_a_folder_and_a_zip_whose_reward_passes_export_check() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bundle-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let folder = dir.join("paper");
    let out = reward_studio(&[
        "bundle",
        "--for",
        "drfc",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--workers",
        "3",
        "--num-episodes-between-training",
        "30",
        "--race-type",
        "object-avoidance",
        "--obstacle-positions",
        "0.25,1;0.6,-1",
        "--camera",
        "stereo",
        "--out",
        folder.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report: Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(report["name"], "paper-reinvent-base");
    let reward = folder.join("custom_files/reward_function.py");
    let check = reward_studio(&["export", "--check", reward.to_str().unwrap()]);
    assert!(check.status.success(), "{}", stdout(&check));
    assert!(
        stdout(&check).contains("passes every check"),
        "{}",
        stdout(&check)
    );
    let run_env = std::fs::read_to_string(folder.join("run.env")).unwrap();
    let env = sourced(&run_env);
    assert_eq!(env["DR_RACE_TYPE"], "OBJECT_AVOIDANCE");
    assert_eq!(env["DR_TRAIN_ROUND_ROBIN_ADVANCE_DIST"], "0.1");
    // The same as a zip: the same files under the bundle's name.
    let zip_path = dir.join("paper.zip");
    let out = reward_studio(&[
        "bundle",
        "--for",
        "droa",
        "--track",
        "reinvent_base",
        "--python",
        shared("rewards/drfc-default.py").to_str().unwrap(),
        "--out",
        zip_path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let bytes = std::fs::read(&zip_path).unwrap();
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let names: BTreeSet<String> = archive
        .file_names()
        .map(|n| n.unwrap().into_owned())
        .collect();
    assert!(
        names.contains("drfc-default-reinvent-base/create_model.json"),
        "{names:?}"
    );
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut archive
            .by_name("drfc-default-reinvent-base/custom_files/reward_function.py")
            .unwrap(),
        &mut text,
    )
    .unwrap();
    assert_eq!(
        text,
        std::fs::read_to_string(shared("rewards/drfc-default.py")).unwrap()
    );
    // A head-to-bot race is DRfC's only, and a drawn track no one's: both refused with why.
    let out = reward_studio(&[
        "bundle",
        "--for",
        "droa",
        "--track",
        "reinvent_base",
        "--preset",
        "paper",
        "--race-type",
        "head-to-bot",
        "--out",
        dir.join("h2b").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("head-to-bot"), "{}", stderr(&out));
    let out = reward_studio(&[
        "bundle", "--for", "drfc", "--track", "my.npy", "--preset", "paper",
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("not a built-in track"),
        "{}",
        stderr(&out)
    );
}
