//! The object-key checker (OBJECTS.md §6–11): each mistake of §11 it knows, on a hand-written
//! file, is flagged with its section; the AWS sample's avoid term is found silent on the
//! standard layout; a reward that uses the keys as the simulator defines them, the community
//! rewards and every preset's export raise nothing.
#![cfg(not(target_arch = "wasm32"))]

use std::collections::BTreeSet;
use std::path::PathBuf;

use reward_studio::export::object_layout::standard_layout;
use reward_studio::python::native::{PythonOptions, request_once};
use reward_studio::python::{ObjectFinding, object_keys_request};
use reward_studio::reward::samples::AWS_OBJECT_AVOIDANCE_PY;
use reward_studio::reward::{PythonSource, presets};

fn data(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/object_keys")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// What the checker finds in `code`, read and run on the standard layout by python3.
fn findings(name: &str, code: &str) -> Vec<ObjectFinding> {
    let source = PythonSource::new(name, code);
    let request = object_keys_request(&source, Some(standard_layout().unwrap()));
    let mut reply = request_once(&request, &PythonOptions::default()).unwrap();
    assert!(reply.failure().is_none(), "{name}: {:?}", reply.failure());
    for finding in &reply.findings {
        assert!(
            finding.section.starts_with("OBJECTS.md §")
                || finding.section.starts_with("DEEPRACER.md §"),
            "{name}: {finding:?} cites no section"
        );
    }
    reply.findings
}

fn rules(findings: &[ObjectFinding]) -> BTreeSet<&str> {
    findings.iter().map(|f| f.rule.as_str()).collect()
}

fn lines_of(findings: &[ObjectFinding], rule: &str) -> Vec<u32> {
    findings
        .iter()
        .filter(|f| f.rule == rule)
        .map(|f| f.line)
        .collect()
}

/// A rule the checker should find, and the line of each of its findings.
type Expected = (&'static str, &'static [u32]);

#[test]
fn each_mistake_on_a_hand_written_file_is_flagged_where_it_is() {
    // (file, the rules found, the line of each finding in rule order)
    let cases: [(&str, &[Expected]); 7] = [
        ("heading.py", &[("objects_heading in radians", &[12, 14])]),
        ("unguarded.py", &[("unguarded object index", &[7])]),
        ("camera.py", &[("object_in_camera", &[3])]),
        (
            "nearest.py",
            &[("closest_objects is not the nearest", &[10])],
        ),
        (
            "missing_get.py",
            &[("missing .get", &[3, 4, 5]), ("raises with objects", &[6])],
        ),
        (
            "progress.py",
            &[("objects_distance against progress", &[7])],
        ),
        (
            "numpy_int.py",
            &[("closest_objects are numpy ints", &[4, 6])],
        ),
    ];
    for (file, expected) in cases {
        let found = findings(file, &data(file));
        let wanted: BTreeSet<&str> = expected.iter().map(|(rule, _)| *rule).collect();
        assert_eq!(rules(&found), wanted, "{file}: {found:#?}");
        for (rule, lines) in expected {
            assert_eq!(lines_of(&found, rule), *lines, "{file}: {rule}");
        }
    }
}

#[test]
fn the_unguarded_index_is_shown_to_raise_on_a_time_trial() {
    let found = findings("unguarded.py", &data("unguarded.py"));
    assert!(
        found[0].message.contains("does raise IndexError"),
        "{}",
        found[0].message
    );
}

#[test]
fn the_aws_samples_avoid_term_never_fires_on_the_default_layout() {
    let found = findings("reward_function.py", AWS_OBJECT_AVOIDANCE_PY);
    assert_eq!(
        rules(&found),
        BTreeSet::from([
            "objects_distance is not a distance",
            "term never fires",
            "unguarded object index"
        ]),
        "{found:#?}"
    );
    let silent = found.iter().find(|f| f.rule == "term never fires").unwrap();
    assert!(
        silent.message.contains("The term reward_avoid never fires"),
        "{}",
        silent.message
    );
    assert!(
        silent.message.contains("1.0 at all 2,061 positions"),
        "{}",
        silent.message
    );
    // The three bands that would change it.
    assert!(
        silent.message.contains("(35, 37, 39) never ran"),
        "{}",
        silent.message
    );
    let distance = found
        .iter()
        .find(|f| f.rule == "objects_distance is not a distance")
        .unwrap();
    assert_eq!(
        (distance.line, distance.section.as_str()),
        (34, "OBJECTS.md §6, §10, §11.1")
    );
    assert!(
        distance.message.ends_with("The same at lines 36, 38."),
        "{}",
        distance.message
    );
}

#[test]
fn the_sample_with_the_straight_line_distance_fires_and_is_not_flagged_for_it() {
    // OBJECTS.md §10: with D the Euclidean distance to the next object the avoid term fires.
    let fixed = AWS_OBJECT_AVOIDANCE_PY
        .replace(
            "distance_closest_object = objects_distance[next_object_index]",
            "distance_closest_object = math.dist(\n        (params['x'], params['y']), \
             params['objects_location'][next_object_index])",
        )
        .replacen(
            "def reward_function",
            "import math\n\n\ndef reward_function",
            1,
        );
    assert_ne!(fixed, AWS_OBJECT_AVOIDANCE_PY);
    let found = findings("reward_function.py", &fixed);
    assert_eq!(
        rules(&found),
        BTreeSet::from(["unguarded object index"]),
        "{found:#?}"
    );
}

#[test]
fn a_reward_that_uses_the_keys_as_defined_raises_nothing() {
    let found = findings("correct.py", &data("correct.py"));
    assert!(found.is_empty(), "{found:#?}");
}

#[test]
fn time_trial_rewards_raise_nothing() {
    let folder = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/rewards");
    let mut files = 0;
    for entry in std::fs::read_dir(&folder).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "py") {
            let code = std::fs::read_to_string(&path).unwrap();
            let found = findings(&path.display().to_string(), &code);
            assert!(found.is_empty(), "{}: {found:#?}", path.display());
            files += 1;
        }
    }
    assert_eq!(files, 6);
    for preset in presets::PRESETS {
        let Ok(text) = reward_studio::export::export_python(&preset.design()) else {
            continue; // the racing-line preset needs a track's line
        };
        let found = findings(preset.name, &text);
        if preset.name == "aws-object-avoidance" {
            // The sample's avoid term, kept as the sample writes it: flagged as the sample
            // is (the other presets' files leave its function out).
            assert!(
                rules(&found).contains("objects_distance is not a distance"),
                "{found:#?}"
            );
            continue;
        }
        assert!(found.is_empty(), "{}: {found:#?}", preset.name);
    }
}
