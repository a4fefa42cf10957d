//! No-panic property tests over every loader a stranger's file or link reaches (issue 38):
//! track JSON and `.npy`, designs, share links, simtrace CSVs and logs as a run (read and
//! replayed), archives, `model_metadata.json`, policies and `hyperparameters.json`. Each starts
//! from real inputs — the issue's inputs among them — mutated byte by byte and with tokens
//! that break parsers (huge numbers, NaN, separators); the property is that the loader returns,
//! `Ok` or an error, and that what loads can be used.
//!
//! A bounded number of cases runs in the test command (`PROPTEST_CASES`, 48 unless set);
//! `PROPTEST_CASES=5000 cargo test --test suite fuzz` searches longer.
#![cfg(not(target_arch = "wasm32"))]

use std::io::Write;

use proptest::prelude::*;
use proptest::test_runner::Config;

use reward_studio::analysis::run::analyze;
use reward_studio::deepracer::action_space::{ActionSpace, ModelMetadata};
use reward_studio::deepracer::archive::{Member, Unpacked, Unpacker};
use reward_studio::deepracer::run::RunReader;
use reward_studio::export::share::{self, SharedState};
use reward_studio::policy::Policy;
use reward_studio::policy::observation::ObservationSpec;
use reward_studio::reward::Design;
use reward_studio::track::file as track_file;
use reward_studio::track::{Track, catalog};
use reward_studio::train::ppo::Hyperparameters;

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(48);
    Config {
        cases,
        // Nothing written next to the sources: a failure prints its input.
        failure_persistence: None,
        ..Config::default()
    }
}

fn shared(path: &str) -> Vec<u8> {
    let path = format!("{}/../shared/{path}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Tokens that have broken parsers: counts past every width, non-numbers, separators.
const TOKENS: &[&str] = &[
    "9000000000000000000",
    "1000000000",
    "4294967296",
    "-1",
    "-9223372036854775808",
    "1e308",
    "1e-320",
    "NaN",
    "inf",
    "-0",
    ",",
    "\n",
    "\"",
    "[",
    "]",
    "{",
    "}",
    ":",
    "null",
    "SIM_TRACE_LOG:",
    "Training>",
    "\u{feff}",
    "é",
    "\0",
];

/// One edit of a byte string.
#[derive(Clone, Debug)]
enum Edit {
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Token(usize, usize),
    Truncate(usize),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Token(i, t)),
        any::<usize>().prop_map(Edit::Truncate),
    ];
    prop::collection::vec(edit, 0..6)
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for edit in edits {
        let at = |i: usize, n: usize| if n == 0 { 0 } else { i % n };
        match *edit {
            Edit::Set(i, b) if !bytes.is_empty() => {
                let i = at(i, bytes.len());
                bytes[i] = b;
            }
            Edit::Insert(i, b) => {
                let i = at(i, bytes.len() + 1);
                bytes.insert(i, b);
            }
            Edit::Delete(i) if !bytes.is_empty() => {
                let i = at(i, bytes.len());
                bytes.remove(i);
            }
            Edit::Token(i, t) => {
                let i = at(i, bytes.len() + 1);
                bytes.splice(i..i, TOKENS[t].bytes());
            }
            Edit::Truncate(i) => bytes.truncate(at(i, bytes.len() + 1)),
            _ => {}
        }
    }
    bytes
}

/// A seed, picked, and edited.
fn mutated(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    (0..seeds.len(), edits()).prop_map(move |(k, e)| apply(&seeds[k], &e))
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn reinvent() -> Track {
    catalog::find("reinvent_base").unwrap().load().unwrap()
}

/// What a loaded track must bear: both of the app's switches and the params of a point.
fn use_track(track: &Track) {
    let reversed = track.reversed();
    assert_eq!(reversed.waypoints_m().len(), track.waypoints_m().len());
    if let Ok(dropped) = track.without_duplicate_waypoints() {
        let _ = dropped.reversed();
    }
    let _ = track.closest_waypoints(0.5);
    let _ = track.curvature_per_waypoint(reward_studio::track::CURVATURE_WINDOW);
}

fn track_seeds() -> Vec<Vec<u8>> {
    let dup = r#"{"format": "reward-studio-track", "version": 1, "name": "dup",
        "centre": [[0,0],[4,0],[4,0],[0,0]], "inner": [[0,1],[4,1],[4,1],[0,1]],
        "outer": [[0,-1],[4,-1],[4,-1],[0,-1]]}"#;
    let track = reinvent();
    vec![
        track_file::to_json("re:Invent", &track).into_bytes(),
        dup.as_bytes().to_vec(),
        std::fs::read(format!(
            "{}/tracks/reinvent_base.npy",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
        b"\x93NUMPY\x02\x00\xff\xff\xff\xff".to_vec(),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn track_files_load_or_say_why(bytes in mutated(track_seeds())) {
        for name in ["track.json", "track.npy"] {
            if let Ok(named) = track_file::load(name, &bytes) {
                use_track(&named.track);
            }
        }
    }
}

fn design_seeds() -> Vec<Vec<u8>> {
    reward_studio::reward::presets::PRESETS
        .iter()
        .map(|p| serde_json::to_vec(&p.design()).unwrap())
        .collect()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn designs_load_or_say_why(bytes in mutated(design_seeds())) {
        if let Ok(design) = Design::from_json("design.json", &text(&bytes)) {
            // What loads exports.
            let _ = reward_studio::export::export_python(&design);
        }
    }
}

/// The JSON inside real links: a built-in track, a drawn one, a track file, Python.
fn link_seeds() -> Vec<Vec<u8>> {
    let mut drawn = reward_studio::track::drawn::DrawnTrack::default();
    for (x, y) in [(0.0, 0.0), (8.0, 0.0), (10.0, 4.0), (7.0, 6.0), (4.0, 4.5)] {
        drawn.push(x, y);
    }
    let states = [
        SharedState::builtin("reinvent_base", "paper"),
        SharedState {
            track: reward_studio::track::source::TrackSource::Drawn { drawn },
            drop_duplicate_waypoints: true,
            ..SharedState::builtin("reinvent_base", "paper")
        },
        SharedState {
            track: reward_studio::track::source::TrackSource::File {
                name: "dup.json".to_owned(),
                json: String::from_utf8(track_seeds()[1].clone()).unwrap(),
            },
            python: Some(reward_studio::reward::PythonSource::new(
                "reward_function.py",
                "def reward_function(params):\n    return 1.0\n",
            )),
            ..SharedState::builtin("reinvent_base", "centerline")
        },
        SharedState {
            training: Some(share::SharedTraining {
                bundle: reward_studio::export::bundle::BundleSettings {
                    workers: 3,
                    name: "a-run".to_owned(),
                    ..Default::default()
                },
                hyperparameters: Default::default(),
            }),
            ..SharedState::builtin("reinvent_base", "paper")
        },
    ];
    states
        .iter()
        .map(|state| share::json_of_fragment(&share::encode(state)).unwrap().1)
        .collect()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn links_open_or_say_why(json in mutated(link_seeds()), version in 1u32..=2, cut in any::<u16>()) {
        let link = share::fragment_of_json(version, &json);
        if let Ok(state) = share::decode(&link) {
            prop_assert!(state.action_space.validate().is_ok());
        }
        // The link as typed: cut short, or damaged in its text.
        let cut = usize::from(cut) % (link.len() + 1);
        let _ = share::decode(&link[..cut]);
        let _ = share::decode(&format!("https://example.com/#{}", &link[cut..]));
    }
}

fn log_seeds() -> Vec<Vec<u8>> {
    let head = |bytes: Vec<u8>, lines: usize| -> Vec<u8> {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        text.lines()
            .take(lines)
            .flat_map(|l| format!("{l}\n").into_bytes())
            .collect()
    };
    vec![
        head(
            shared("logs/console-evaluation-simtrace-0-iteration.csv"),
            40,
        ),
        head(shared("logs/drfc-training-simtrace-2-iteration.csv"), 40),
        head(
            shared("logs/drona-simulation-log-SIM_TRACE_LOG-first300.log"),
            80,
        ),
        head(
            shared("logs/console-evaluation-robomaker-SIM_TRACE_LOG-lines.log"),
            60,
        ),
    ]
}

/// A run of these files, read, identified and replayed on re:Invent 2018.
fn read_and_replay(members: Vec<Member>) {
    let mut reader = RunReader::default();
    for member in members {
        reader.add(member);
    }
    if let Ok(run) = reader.finish() {
        let analysis = analyze(&run, &reinvent(), None);
        assert!(analysis.episodes.len() <= run.episodes.len());
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn logs_read_as_runs_or_say_why(bytes in mutated(log_seeds()), csv in any::<bool>()) {
        let name = if csv { "sim-trace/training/0-iteration.csv" } else { "robomaker.log" };
        let _ = reward_studio::deepracer::simtrace::parse_log(&text(&bytes));
        read_and_replay(vec![Member { path: name.to_owned(), bytes }]);
    }
}

fn archive_seeds() -> Vec<Vec<u8>> {
    let log = log_seeds()[0].clone();
    let mut tar = tar::Builder::new(Vec::new());
    for (path, bytes) in [
        ("logs/training/0-iteration.csv", &log[..]),
        (
            "model/model_metadata.json",
            &shared("logs/drfc-model_metadata.json")[..],
        ),
    ] {
        let mut header = tar::Header::new_gnu();
        header.set_size(bytes.len() as u64);
        header.set_mode(0o644);
        header.set_cksum();
        tar.append_data(&mut header, path, bytes).unwrap();
    }
    let tar = tar.into_inner().unwrap();
    let gzip = |bytes: &[u8]| {
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        encoder.write_all(bytes).unwrap();
        encoder.finish().unwrap()
    };
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (k, method) in [
        zip::CompressionMethod::Stored,
        zip::CompressionMethod::Deflated,
    ]
    .into_iter()
    .enumerate()
    {
        let options = zip::write::SimpleFileOptions::default().compression_method(method);
        zip.start_file(format!("logs/{k}-iteration.csv"), options)
            .unwrap();
        zip.write_all(&log).unwrap();
    }
    let zip = zip.finish().unwrap().into_inner();
    vec![gzip(&tar), tar, zip, gzip(&log)]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn archives_unpack_or_say_why(bytes in mutated(archive_seeds()), budget in 1u64..100_000) {
        let Ok(unpacker) = Unpacker::with_limit("run.tar.gz", bytes, 1 << 20) else {
            return Ok(());
        };
        let mut unpacker = unpacker.keeping(RunReader::wants);
        let mut members = Vec::new();
        for _ in 0..10_000 {
            match unpacker.advance(budget) {
                Unpacked::Member(member) => members.push(member),
                Unpacked::Skipped(_) | Unpacked::Partial => {}
                Unpacked::Failed(_) | Unpacked::End => break,
            }
            prop_assert!(unpacker.unpacked_bytes() <= 1 << 20);
        }
        read_and_replay(members);
    }
}

fn json_seeds() -> Vec<Vec<u8>> {
    vec![
        shared("logs/drfc-model_metadata.json"),
        shared("logs/drfc-hyperparameters.json"),
        Policy::zeros(ObservationSpec::default(), &[8, 4], ActionSpace::default())
            .to_json()
            .into_bytes(),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn metadata_policies_and_hyperparameters_load_or_say_why(bytes in mutated(json_seeds())) {
        let text = text(&bytes);
        if let Ok(metadata) = ModelMetadata::from_json("model_metadata.json", &text) {
            prop_assert!(metadata.action_space.validate().is_ok());
        }
        if let Ok(policy) = Policy::from_json("policy.json", &text) {
            // What loads drives: one action from a zero observation.
            let _ = policy.act(&vec![0.0; policy.observation.len()]);
        }
        let _ = Hyperparameters::from_json("hyperparameters.json", &text);
    }
}
