//! The race in the training targets' keys: DeepRacer for Cloud's `run.env`, read back the way
//! DRfC reads it (bash sources the file; `prepare-config.py` maps each `DR_*` key to the
//! simulator's, TARGETS.md and OBJECTS.md §2.2), gives back the scenario; DeepRacer-on-AWS's
//! race JSON keeps within its API's limits (OBJECTS.md §2.3).

use std::collections::HashMap;
use std::process::Command;

use reward_studio::deepracer::objects::{
    Bots, FixedObstacle, Lane, ObstacleLayout, Obstacles, Scenario,
};
use reward_studio::export::race_keys::{drfc_run_env, droa_race, run_env_text};
use serde_json::json;

/// The `DR_*` variables bash sets when it sources `run_env` (as DRfC's scripts do).
pub(crate) fn sourced(run_env: &str) -> HashMap<String, String> {
    use std::io::Write;
    use std::process::Stdio;
    let mut child = Command::new("bash")
        .arg("-c")
        .arg("set -a; . /dev/stdin; env -0")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(run_env.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .split('\0')
        .filter_map(|entry| entry.split_once('='))
        .filter(|(key, _)| key.starts_with("DR_"))
        .map(|(key, value)| (key.to_owned(), value.to_owned()))
        .collect()
}

/// The simulator's keys DRfC's `prepare-config.py` writes from `env` (TARGETS.md, OBJECTS.md
/// §2.2: its fallbacks when a key is unset, `OBJECT_POSITIONS` split on ";" with the count
/// set to the entries' number, the bot penalty under its own name).
fn sim_keys(env: &HashMap<String, String>) -> HashMap<String, String> {
    let get = |key: &str, default: &str| env.get(key).cloned().unwrap_or(default.to_owned());
    let mut keys = HashMap::new();
    match get("DR_RACE_TYPE", "TIME_TRIAL").as_str() {
        "OBJECT_AVOIDANCE" => {
            keys.insert("NUMBER_OF_OBSTACLES", get("DR_OA_NUMBER_OF_OBSTACLES", "6"));
            keys.insert(
                "MIN_DISTANCE_BETWEEN_OBSTACLES",
                get("DR_OA_MIN_DISTANCE_BETWEEN_OBSTACLES", "2.0"),
            );
            keys.insert(
                "RANDOMIZE_OBSTACLE_LOCATIONS",
                get("DR_OA_RANDOMIZE_OBSTACLE_LOCATIONS", "True"),
            );
            keys.insert(
                "IS_OBSTACLE_BOT_CAR",
                get("DR_OA_IS_OBSTACLE_BOT_CAR", "false"),
            );
            keys.insert("OBSTACLE_TYPE", get("DR_OA_OBSTACLE_TYPE", "box_obstacle"));
            let positions = get("DR_OA_OBJECT_POSITIONS", "");
            if !positions.is_empty() {
                let entries: Vec<&str> = positions.split(';').collect();
                keys.insert("NUMBER_OF_OBSTACLES", entries.len().to_string());
                keys.insert("OBJECT_POSITIONS", entries.join(";"));
            }
        }
        "HEAD_TO_BOT" => {
            for (sim, drfc, default) in [
                ("IS_LANE_CHANGE", "DR_H2B_IS_LANE_CHANGE", "False"),
                (
                    "LOWER_LANE_CHANGE_TIME",
                    "DR_H2B_LOWER_LANE_CHANGE_TIME",
                    "3.0",
                ),
                (
                    "UPPER_LANE_CHANGE_TIME",
                    "DR_H2B_UPPER_LANE_CHANGE_TIME",
                    "5.0",
                ),
                ("LANE_CHANGE_DISTANCE", "DR_H2B_LANE_CHANGE_DISTANCE", "1.0"),
                ("NUMBER_OF_BOT_CARS", "DR_H2B_NUMBER_OF_BOT_CARS", "0"),
                (
                    "MIN_DISTANCE_BETWEEN_BOT_CARS",
                    "DR_H2B_MIN_DISTANCE_BETWEEN_BOT_CARS",
                    "2.0",
                ),
                (
                    "RANDOMIZE_BOT_CAR_LOCATIONS",
                    "DR_H2B_RANDOMIZE_BOT_CAR_LOCATIONS",
                    "False",
                ),
                ("BOT_CAR_SPEED", "DR_H2B_BOT_CAR_SPEED", "0.2"),
                ("PENALTY_SECONDS", "DR_H2B_BOT_CAR_PENALTY", "2.0"),
            ] {
                keys.insert(sim, get(drfc, default));
            }
        }
        _ => {}
    }
    keys.into_iter().map(|(k, v)| (k.to_owned(), v)).collect()
}

fn boxes(layout: ObstacleLayout, count: usize, min_gap_pct: f64) -> Scenario {
    Scenario {
        obstacles: Some(Obstacles {
            count,
            layout,
            min_gap_pct,
            ..Obstacles::default()
        }),
        bots: None,
    }
}

fn fixed(entries: &[(f64, Lane)]) -> ObstacleLayout {
    ObstacleLayout::Fixed {
        positions: entries
            .iter()
            .map(|&(fraction, lane)| FixedObstacle { fraction, lane })
            .collect(),
    }
}

#[test]
fn a_drfc_run_env_reads_back_as_the_scenario_it_was_written_from() {
    let bots = Bots {
        count: 2,
        speed_mps: 0.35,
        min_gap_m: 3.0,
        randomize: true,
        lane_change: true,
        lane_change_secs: [2.0, 4.5],
        lane_change_distance_m: 1.5,
        penalty_secs: 5.0,
        seed: 0,
    };
    let scenarios = [
        Scenario::default(),
        boxes(Obstacles::default().layout, 3, 2.0),
        boxes(
            fixed(&[(0.1, Lane::Outer), (0.37, Lane::Inner), (0.9, Lane::Outer)]),
            3,
            2.0,
        ),
        boxes(ObstacleLayout::Even, 6, 2.0),
        boxes(ObstacleLayout::Random, 4, 3.5),
        Scenario {
            obstacles: None,
            bots: Some(bots),
        },
    ];
    for scenario in scenarios {
        // Every key written is one of DRfC's run.env template (the one table of them).
        for line in drfc_run_env(&scenario) {
            assert!(
                reward_studio::export::targets::drfc_run_env_key(line.key).is_some(),
                "{} is not a key of template-run.env",
                line.key
            );
        }
        let text = run_env_text(&drfc_run_env(&scenario));
        let env = sourced(&text);
        let keys = sim_keys(&env);
        let back = Scenario::from_sim_keys(&|key| keys.get(key).cloned()).unwrap();
        assert_eq!(back, scenario, "{text}");
        assert_eq!(env["DR_RACE_TYPE"], scenario.race_type().code(), "{text}");
    }
}

#[test]
fn droa_gets_its_create_model_race_within_its_limits() {
    // DeepRacer-on-AWS's default boxes, as its form sends them.
    let race = droa_race(&boxes(Obstacles::default().layout, 3, 2.0)).unwrap();
    assert_eq!(
        race.json,
        json!({
            "raceType": "OBJECT_AVOIDANCE",
            "objectAvoidanceConfig": {
                "numberOfObjects": 3,
                "objectPositions": [
                    {"laneNumber": 1, "trackPercentage": 0.15},
                    {"laneNumber": -1, "trackPercentage": 0.3},
                    {"laneNumber": 1, "trackPercentage": 0.45},
                ],
            },
        })
    );
    assert!(race.warnings.is_empty());
    // A time trial, and a random layout (no positions; its gap is DROA's own 2 %).
    assert_eq!(
        droa_race(&Scenario::default()).unwrap().json,
        json!({"raceType": "TIME_TRIAL"})
    );
    let random = droa_race(&boxes(ObstacleLayout::Random, 5, 3.0)).unwrap();
    assert_eq!(
        random.json["objectAvoidanceConfig"],
        json!({"numberOfObjects": 5})
    );
    assert_eq!(random.warnings.len(), 1, "{:?}", random.warnings);
    assert!(random.warnings[0].contains("2 %"));
    // The limits: each refusal names its rule.
    let refused = |scenario: Scenario, words: &str| {
        let problems = droa_race(&scenario).unwrap_err();
        assert!(
            problems.iter().any(|p| p.contains(words)),
            "{words:?} not in {problems:?}"
        );
    };
    refused(
        Scenario {
            obstacles: None,
            bots: Some(Bots::default()),
        },
        "head-to-bot",
    );
    refused(boxes(ObstacleLayout::Even, 3, 2.0), "evenly spaced");
    refused(boxes(ObstacleLayout::Random, 7, 2.0), "1 to 6 boxes, not 7");
    refused(
        boxes(fixed(&[(0.05, Lane::Inner), (0.5, Lane::Outer)]), 2, 2.0),
        "from 0.07 to 0.9",
    );
    refused(
        boxes(
            fixed(&[(0.5, Lane::Inner), (0.3, Lane::Outer), (0.4, Lane::Inner)]),
            3,
            2.0,
        ),
        "0.3 and 0.4",
    );
    // Exactly 13 % apart and at the ends of the range: taken.
    assert!(
        droa_race(&boxes(
            fixed(&[(0.07, Lane::Inner), (0.2, Lane::Outer), (0.9, Lane::Inner)]),
            3,
            2.0
        ))
        .is_ok()
    );
}

/// The rows of TARGETS.md's table under `heading`: (key, default, commented out).
pub(crate) fn targets_table(heading: &str) -> Vec<(String, String, bool)> {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/TARGETS.md"),
    )
    .unwrap();
    let after = &text[text.find(heading).unwrap_or_else(|| panic!("no {heading}"))..];
    after
        .lines()
        .skip_while(|l| !l.starts_with("| key"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            let commented = cells[0].ends_with("(commented out)");
            let key = cells[0].split('`').nth(1).unwrap().to_owned();
            let default = cells[1]
                .strip_prefix('`')
                .and_then(|d| d.strip_suffix('`'))
                .unwrap()
                .to_owned();
            (key, default, commented)
        })
        .collect()
}

#[test]
fn the_drfc_key_table_is_the_templates_as_targets_md_lists_them() {
    use reward_studio::export::targets::{DRFC_RUN_ENV, DRFC_SYSTEM_ENV, drfc_run_env_key};
    for (heading, table) in [
        ("#### `defaults/template-run.env`", DRFC_RUN_ENV),
        ("#### `defaults/template-system.env`", DRFC_SYSTEM_ENV),
    ] {
        let listed = targets_table(heading);
        let ours: Vec<(String, String, bool)> = table
            .iter()
            .map(|k| (k.name.to_owned(), k.default.to_owned(), k.commented_out))
            .collect();
        assert_eq!(ours, listed, "{heading}");
    }
    assert_eq!(DRFC_RUN_ENV.len(), 62);
    assert_eq!(DRFC_SYSTEM_ENV.len(), 35);
    // A misspelt key is not one.
    assert!(drfc_run_env_key("DR_OA_NUMBER_OF_OBSTACLE").is_none());
}
