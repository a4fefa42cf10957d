//! What a run's logs say about it, beyond its steps: the world (track) name, race and job type,
//! the action space, the hyperparameters, the algorithm — read from the robomaker, simulation
//! and SageMaker logs and the metrics JSON files, in whichever of their spellings the console,
//! DeepRacer-on-AWS and DRfC print (ROS parameter lists, Python dicts, YAML, JSON).

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::deepracer::action_space::{ActionSpace, ModelMetadata};
use crate::deepracer::objects::Scenario;
use crate::deepracer::objects::scenario::SIM_KEYS;

/// Facts read from a run's files; each is `None` when no file said.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunFacts {
    /// `WORLD_NAME`: the track file's stem, with or without its direction (`2022_august_open`,
    /// `reInvent2019_wide_cw`).
    pub world_name: Option<String>,
    /// `TIME_TRIAL`, `OBJECT_AVOIDANCE`, `HEAD_TO_BOT`.
    pub race_type: Option<String>,
    /// `clipped_ppo` or `sac`.
    pub algorithm: Option<String>,
    pub action_space: Option<ActionSpace>,
    /// Where the action space was read (a file path).
    pub action_space_from: Option<String>,
    /// As logged: numbers, strings and booleans, by name.
    pub hyperparameters: BTreeMap<String, serde_json::Value>,
    /// The earliest date and time a file names (`YYYY-MM-DD HH:MM:SS` UTC).
    pub started: Option<String>,
    /// `simapp_version` (the simulation application's release).
    pub simapp_version: Option<String>,
    /// The simulator's object keys as the logs state them (OBJECTS.md §2.1), as text;
    /// `OBJECT_POSITIONS` is its entries joined by ";". A value the log truncated ("…") is
    /// left out.
    pub scenario_keys: BTreeMap<String, String>,
}

impl RunFacts {
    /// Keep what `other` says that `self` does not (the first file to say a thing wins).
    pub fn merge(&mut self, other: RunFacts) {
        fn keep<T>(mine: &mut Option<T>, theirs: Option<T>) {
            if mine.is_none() {
                *mine = theirs;
            }
        }
        keep(&mut self.world_name, other.world_name);
        keep(&mut self.race_type, other.race_type);
        keep(&mut self.algorithm, other.algorithm);
        if self.action_space.is_none() {
            self.action_space = other.action_space;
            self.action_space_from = other.action_space_from;
        }
        for (key, value) in other.hyperparameters {
            self.hyperparameters.entry(key).or_insert(value);
        }
        self.started = match (self.started.take(), other.started) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        keep(&mut self.simapp_version, other.simapp_version);
        for (key, value) in other.scenario_keys {
            self.scenario_keys.entry(key).or_insert(value);
        }
    }

    /// What the run had on its track, as the simulator reads these keys; `Err` names a key
    /// whose value it could not read.
    pub fn scenario(&self) -> Result<Scenario, String> {
        Scenario::from_sim_keys(&|key| self.scenario_keys.get(key).cloned())
    }
}

/// The facts a log's text states (its `SIM_TRACE_LOG` lines are skipped).
///
/// ```
/// use reward_studio::deepracer::run::facts::log_facts;
/// let text = " * /RACE_TYPE: TIME_TRIAL\n * /WORLD_NAME: 2022_august_open\n\
///     Sensor list ['FRONT_FACING_CAMERA'], network DEEP_CONVOLUTIONAL_NETWORK_SHALLOW, \
///     simapp_version 3.0, training_algorithm clipped_ppo, action_space_type discrete\n\
///     Action space from file: [{'steering_angle': -30, 'speed': 1.33, 'index': 0}, \
///     {'steering_angle': 30, 'speed': 4, 'index': 1}]\n\
///     Using the following hyper-parameters\n{\n  \"lr\": 0.0003,\n  \"num_epochs\": 10\n}\n";
/// let facts = log_facts("robomaker.log", text);
/// assert_eq!(facts.world_name.as_deref(), Some("2022_august_open"));
/// assert_eq!(facts.race_type.as_deref(), Some("TIME_TRIAL"));
/// assert_eq!(facts.algorithm.as_deref(), Some("clipped_ppo"));
/// assert_eq!(facts.hyperparameters["num_epochs"], 10);
/// let actions = match facts.action_space.unwrap() {
///     reward_studio::deepracer::action_space::ActionSpace::Discrete { actions } => actions,
///     _ => unreachable!(),
/// };
/// assert_eq!((actions[1].steering_angle_deg, actions[1].speed_mps), (30.0, 4.0));
/// ```
pub fn log_facts(path: &str, text: &str) -> RunFacts {
    let mut facts = RunFacts {
        started: date_in_path(path),
        ..RunFacts::default()
    };
    let mut action_space_type: Option<String> = None;
    let mut action_space_text: Option<String> = None;
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.contains("SIM_TRACE_LOG:") {
            continue;
        }
        for (key, slot) in [
            ("WORLD_NAME", &mut facts.world_name),
            ("RACE_TYPE", &mut facts.race_type),
        ] {
            if slot.is_none() {
                *slot = key_value(line, key).or_else(|| key_value(line, &key.to_lowercase()));
            }
        }
        for key in SIM_KEYS {
            if !facts.scenario_keys.contains_key(key)
                && let Some(value) = scenario_value(line, key)
            {
                facts.scenario_keys.insert(key.to_owned(), value);
            }
        }
        if facts.world_name.is_none()
            && let Some(at) = line.find("World name passed in YAML:")
        {
            facts.world_name = first_token(&line[at + "World name passed in YAML:".len()..]);
        }
        if line.contains("Sensor list") {
            facts.algorithm = facts
                .algorithm
                .or_else(|| word_after(line, "training_algorithm"));
            facts.simapp_version = facts
                .simapp_version
                .or_else(|| word_after(line, "simapp_version"));
            action_space_type = action_space_type.or_else(|| word_after(line, "action_space_type"));
        }
        if action_space_text.is_none()
            && let Some(at) = line.find("Action space from file:")
        {
            action_space_text = Some(line[at + "Action space from file:".len()..].to_owned());
        }
        if facts.hyperparameters.is_empty() && line.contains("Using the following hyper-parameters")
        {
            facts.hyperparameters = json_block(&mut lines);
        }
    }
    if let Some(list) = action_space_text {
        let json = python_to_json(list.trim());
        let kind = action_space_type.unwrap_or_else(|| {
            if json.starts_with('[') {
                "discrete".to_owned()
            } else {
                "continuous".to_owned()
            }
        });
        let metadata = format!("{{\"action_space\": {json}, \"action_space_type\": \"{kind}\"}}");
        if let Ok(metadata) = ModelMetadata::from_json(path, &metadata) {
            facts.action_space = Some(metadata.action_space);
            facts.action_space_from = Some(path.to_owned());
        }
    }
    facts
}

/// The text after `key` on `line` (its closing quote and the spaces after it dropped), where
/// `key` stands as a word of its own (not the end of `MY_KEY`).
fn after_key<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let at = line.find(key)?;
    let before = line[..at].chars().next_back();
    if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
        return None;
    }
    Some(
        line[at + key.len()..]
            .trim_start_matches(['\'', '"'])
            .trim_start(),
    )
}

/// `KEY: value`, `'KEY': 'value'`, `"key": "value"`, `KEY=value` — the value's first token.
fn key_value(line: &str, key: &str) -> Option<String> {
    let rest = after_key(line, key)?;
    let rest = rest.strip_prefix(':').or_else(|| rest.strip_prefix('='))?;
    let rest = rest.trim_start().trim_start_matches(['\'', '"', '[']);
    first_token(rest)
}

/// A scenario key's value on `line`: the first token, or for `OBJECT_POSITIONS` the quoted
/// entries of its list joined by ";". `None` when the line does not state it whole (a value
/// roslaunch truncated ends in "...").
fn scenario_value(line: &str, key: &str) -> Option<String> {
    if key != "OBJECT_POSITIONS" {
        return key_value(line, key).filter(|v| !v.ends_with("..."));
    }
    let rest = after_key(line, key)?.strip_prefix(':')?.trim_start();
    let list = rest.strip_prefix('[')?;
    let list = &list[..list.find(']')?];
    if list.contains("...") {
        return None;
    }
    let entries: Vec<&str> = list
        .split(['\'', '"'])
        .map(str::trim)
        .filter(|part| !part.is_empty() && *part != ",")
        .collect();
    Some(entries.join(";"))
}

/// The text up to the first space, quote, comma, bracket or brace; `None` when empty.
fn first_token(text: &str) -> Option<String> {
    let token: String = text
        .trim_start()
        .chars()
        .take_while(|c| !c.is_whitespace() && !matches!(c, '\'' | '"' | ',' | ']' | '}'))
        .collect();
    (!token.is_empty() && token != "None").then_some(token)
}

/// `… name value, …` → `value`.
fn word_after(line: &str, name: &str) -> Option<String> {
    let at = line.find(name)?;
    first_token(&line[at + name.len()..])
}

/// The JSON object that starts on the next line (`{` … the matching `}`), each line less the
/// prefix its first line had before the `{` (a ROS launch prefix, say).
fn json_block(lines: &mut std::str::Lines<'_>) -> BTreeMap<String, serde_json::Value> {
    let Some(first) = lines.next() else {
        return BTreeMap::new();
    };
    let Some(brace) = first.find('{') else {
        return BTreeMap::new();
    };
    let prefix = &first[..brace];
    let mut text = first[brace..].to_owned();
    let mut depth = depth_change(&text);
    while depth > 0 {
        let Some(line) = lines.next() else { break };
        let line = line.strip_prefix(prefix).unwrap_or(line);
        depth += depth_change(line);
        text.push('\n');
        text.push_str(line);
    }
    serde_json::from_str(&text).unwrap_or_default()
}

fn depth_change(line: &str) -> i64 {
    line.chars()
        .map(|c| match c {
            '{' => 1,
            '}' => -1,
            _ => 0,
        })
        .sum()
}

/// A Python literal of dicts, lists, numbers and strings as JSON: quotes, `True`, `False`,
/// `None`.
fn python_to_json(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        out.push_str(match word.as_str() {
            "True" => "true",
            "False" => "false",
            "None" => "null",
            other => other,
        });
        word.clear();
    };
    for c in text.chars() {
        if c.is_alphanumeric() || c == '_' || c == '.' || c == '-' {
            word.push(c);
        } else {
            flush(&mut word, &mut out);
            out.push(if c == '\'' { '"' } else { c });
        }
    }
    flush(&mut word, &mut out);
    out
}

/// The date and time a path names: `20220803090117` (console) or
/// `2026-03-06T18:33:59.511Z` (DeepRacer-on-AWS), as `YYYY-MM-DD HH:MM:SS`.
///
/// ```
/// use reward_studio::deepracer::run::facts::date_in_path;
/// assert_eq!(
///     date_in_path("metrics/training/training-20220803090117-BxX14.json").as_deref(),
///     Some("2022-08-03 09:01:17")
/// );
/// assert_eq!(
///     date_in_path("sim-trace/training/2026-03-06T18:33:59.511Z-deepracerindy-training-A/x.csv")
///         .as_deref(),
///     Some("2026-03-06 18:33:59")
/// );
/// assert_eq!(date_in_path("training-simtrace/0-iteration.csv"), None);
/// ```
pub fn date_in_path(path: &str) -> Option<String> {
    let bytes = path.as_bytes();
    let digits = |from: usize, n: usize| -> Option<&str> {
        let s = path.get(from..from + n)?;
        s.bytes().all(|b| b.is_ascii_digit()).then_some(s)
    };
    let plausible = |y: &str, mo: &str, d: &str, h: &str, mi: &str, s: &str| {
        let n = |t: &str| t.parse::<u32>().unwrap_or(99);
        (2015..2100).contains(&n(y))
            && (1..=12).contains(&n(mo))
            && (1..=31).contains(&n(d))
            && n(h) < 24
            && n(mi) < 60
            && n(s) < 61
    };
    for at in 0..bytes.len() {
        if at > 0 && bytes[at - 1].is_ascii_digit() {
            continue;
        }
        // 2026-03-06T18:33:59
        if let (Some(y), Some(mo), Some(d), Some(h), Some(mi), Some(s)) = (
            digits(at, 4),
            digits(at + 5, 2),
            digits(at + 8, 2),
            digits(at + 11, 2),
            digits(at + 14, 2),
            digits(at + 17, 2),
        ) && path.get(at + 4..at + 5) == Some("-")
            && path.get(at + 10..at + 11) == Some("T")
            && plausible(y, mo, d, h, mi, s)
        {
            return Some(format!("{y}-{mo}-{d} {h}:{mi}:{s}"));
        }
        // 20220803090117, exactly 14 digits
        if let Some(t) = digits(at, 14)
            && !bytes.get(at + 14).is_some_and(u8::is_ascii_digit)
        {
            let (y, mo, d, h, mi, s) =
                (&t[..4], &t[4..6], &t[6..8], &t[8..10], &t[10..12], &t[12..]);
            if plausible(y, mo, d, h, mi, s) {
                return Some(format!("{y}-{mo}-{d} {h}:{mi}:{s}"));
            }
        }
    }
    None
}

/// One entry of a metrics JSON file (`{"metrics": [...]}`): a training episode or an
/// evaluation trial, as the job reported it.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct MetricsEntry {
    pub trial: Option<u64>,
    pub episode: Option<u64>,
    /// `training` or `evaluation` (training files mix both: the evaluation phases).
    pub phase: Option<String>,
    pub completion_percentage: Option<f64>,
    pub elapsed_time_in_milliseconds: Option<f64>,
    /// `Lap complete`, `Off track`, …
    pub episode_status: Option<String>,
    pub reward_score: Option<f64>,
    pub off_track_count: Option<u64>,
    pub reset_count: Option<u64>,
    pub crash_count: Option<u64>,
}

#[derive(Deserialize)]
struct MetricsFile {
    metrics: Vec<MetricsEntry>,
}

/// A metrics file's entries, or why it is not one.
pub fn read_metrics(text: &str) -> Result<Vec<MetricsEntry>, String> {
    serde_json::from_str::<MetricsFile>(text)
        .map(|f| f.metrics)
        .map_err(|e| format!("not a metrics file ({{\"metrics\": [...]}}): {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixed_hyperparameters_and_python_dicts() {
        let text = "[agent-9] Using the following hyper-parameters\n[agent-9] {\n\
                    [agent-9]   \"batch_size\": 64,\n[agent-9]   \"loss_type\": \"huber\"\n\
                    [agent-9] }\n\
                    {'AWS_REGION': 'eu-central-1', 'WORLD_NAME': 'Spain_track', 'RACE_TYPE': 'TIME_TRIAL'}\n";
        let facts = log_facts("x.log", text);
        assert_eq!(facts.hyperparameters["batch_size"], 64);
        assert_eq!(facts.hyperparameters["loss_type"], "huber");
        assert_eq!(facts.world_name.as_deref(), Some("Spain_track"));
        assert_eq!(facts.race_type.as_deref(), Some("TIME_TRIAL"));
        assert_eq!(
            python_to_json("{'a': True, 'b': None}"),
            "{\"a\": true, \"b\": null}"
        );
    }

    #[test]
    fn scenario_keys_from_ros_lists_and_python_dicts() {
        let text = " * /NUMBER_OF_BOT_CARS: 3\n * /BOT_CAR_SPEED: 0.4\n \
                    * /IS_LANE_CHANGE: True\n * /OBJECT_POSITIONS: ['0.15, 1', '0.3...\n\
                    {'OBJECT_POSITIONS': ['0.15, 1', '0.3, -1'], 'NUMBER_OF_OBSTACLES': 2, \
                    'MIN_DISTANCE_BETWEEN_BOT_CARS': '2.5'}\n";
        let facts = log_facts("x.log", text);
        let keys = &facts.scenario_keys;
        assert_eq!(keys["NUMBER_OF_BOT_CARS"], "3");
        assert_eq!(keys["OBJECT_POSITIONS"], "0.15, 1;0.3, -1");
        assert_eq!(keys["MIN_DISTANCE_BETWEEN_BOT_CARS"], "2.5");
        let scenario = facts.scenario().unwrap();
        let bots = scenario.bots.unwrap();
        assert_eq!((bots.count, bots.speed_mps, bots.min_gap_m), (3, 0.4, 2.5));
        assert!(bots.lane_change);
        assert_eq!(scenario.obstacles.unwrap().count, 2);
        // An empty list is no positions; a truncated value is not read at all.
        let facts = log_facts(
            "y.log",
            " * /OBJECT_POSITIONS: []\n * /BOT_CAR_SPEED: 0.41...\n",
        );
        assert_eq!(facts.scenario_keys["OBJECT_POSITIONS"], "");
        assert!(!facts.scenario_keys.contains_key("BOT_CAR_SPEED"));
        assert_eq!(facts.scenario().unwrap(), Scenario::default());
        let bad = log_facts("z.log", " * /NUMBER_OF_BOT_CARS: three\n");
        assert!(bad.scenario().unwrap_err().contains("NUMBER_OF_BOT_CARS"));
    }

    #[test]
    fn keys_inside_other_words_do_not_count() {
        assert_eq!(key_value("MY_WORLD_NAME: x", "WORLD_NAME"), None);
        assert_eq!(
            key_value(" * /WORLD_NAME: abc", "WORLD_NAME").as_deref(),
            Some("abc")
        );
        assert_eq!(
            key_value("\"world_name\": \"Spain_track\"", "world_name").as_deref(),
            Some("Spain_track")
        );
    }
}
