//! The inputs of issue 38 that panicked — and the two that ran away with time — as checks that
//! run natively (`tests/suite/untrusted.rs`) and in headless Chromium (`tests/web.rs`), where
//! `usize` is 32 bits wide: each input's error, naming the file and the value.

use reward_studio::analysis::run::{RunAnalysis, analyze};
use reward_studio::deepracer::archive::Member;
use reward_studio::deepracer::run::{Run, RunError, RunReader};
use reward_studio::raceline::speed::CarLimits;
use reward_studio::raceline::{LineSettings, RacelineError};
use reward_studio::track::file as track_file;
use reward_studio::track::{Track, TrackError, catalog};
use reward_studio::util::npy::{NpyError, read_f64_matrix};

const SIMTRACE_HEADER: &str = "episode,steps,X,Y,yaw,steer,throttle,action,reward,done,\
    all_wheels_on_track,progress,closest_waypoint,track_len,tstamp,episode_status,pause_duration";

/// A run of one simtrace CSV of `rows` under the header, at `path`.
fn run_of_rows(path: &str, rows: &[String]) -> Result<Run, RunError> {
    let mut reader = RunReader::default();
    reader.add(Member {
        path: path.to_owned(),
        bytes: format!("{SIMTRACE_HEADER}\n{}\n", rows.join("\n")).into_bytes(),
    });
    reader.finish()
}

/// The run replayed on re:Invent 2018, as every run load does.
fn replayed(run: &Run) -> RunAnalysis {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    analyze(run, &track, None)
}

fn simtrace_row(episode: &str) -> String {
    format!("{episode},1,3.0,0.7,0.0,0.0,1.0,0,1.0,False,True,0.5,1,17.71,1.0,in_progress,0.0")
}

/// A header and one row whose episode is 9e18: replaying it reserved a round-robin start per
/// episode number ("capacity overflow"; on wasm32 1e9 was enough). Now the row is refused
/// with its value, and the run is no run, saying why.
pub fn a_huge_episode_number_is_refused_not_a_capacity_overflow() {
    for episode in ["9000000000000000000", "1000000000", "1000001"] {
        let path = "sim-trace/training/training-simtrace/0-iteration.csv";
        let error = run_of_rows(path, &[simtrace_row(episode)])
            .unwrap_err()
            .to_string();
        assert!(
            error.contains(&format!(
                "0-iteration.csv: no readable step rows (line 2: episode is {episode}, more \
                 than the 1000000 a log can number)"
            )),
            "{error}"
        );
    }
    // The largest allowed number replays (a run of one episode, its starts made).
    let largest = simtrace_row(&reward_studio::deepracer::simtrace::MAX_EPISODE.to_string());
    let run = run_of_rows("0-iteration.csv", &[largest]).unwrap();
    assert_eq!(replayed(&run).episodes.len(), 1);
}

/// A JSON track whose centre line is `[[0,0],[4,0],[4,0],[0,0]]`: four rows, a valid track,
/// but three once its duplicate is dropped — which the `expect` in `track/mod.rs` took for
/// impossible. A link can ask for it, and every racing line drops duplicates.
pub fn a_track_of_three_rows_once_its_duplicate_is_dropped_is_an_error() {
    let json = r#"{"format": "reward-studio-track", "version": 1, "name": "dup",
        "centre": [[0,0],[4,0],[4,0],[0,0]],
        "inner": [[0,1],[4,1],[4,1],[0,1]],
        "outer": [[0,-1],[4,-1],[4,-1],[0,-1]]}"#;
    let track = track_file::load("dup.json", json.as_bytes()).unwrap().track;
    assert_eq!(
        track.without_duplicate_waypoints(),
        Err(TrackError::TooFewPoints { found: 3 })
    );
    let line =
        reward_studio::raceline::plan(&track, &LineSettings::default(), &CarLimits::example());
    assert_eq!(
        line.unwrap_err(),
        RacelineError::Track(TrackError::TooFewPoints { found: 3 })
    );
}

/// `\x93NUMPY\x02\x00\xff\xff\xff\xff`: a v2 header that declares 4 GiB. 12 + 0xffff_ffff
/// overflowed `usize` on wasm32 (the wasm tests load it too).
pub fn a_npy_header_that_declares_four_gib_is_truncated() {
    let bytes = b"\x93NUMPY\x02\x00\xff\xff\xff\xff";
    assert_eq!(
        read_f64_matrix(bytes),
        Err(NpyError::Truncated {
            needed: 0x1_0000_000b,
            found: 12
        })
    );
    assert_eq!(
        track_file::load("big.npy", bytes).unwrap_err().to_string(),
        "big.npy: file is truncated: a .npy header needs at least 4294967307 bytes, found 12"
    );
    let _ = Track::from_npy(bytes).unwrap_err();
}

/// A track of 200,000 rows: every waypoint's progress was a scan of every segment, O(rows²)
/// (about 20 minutes). Now the projections are local, and past 10,000 rows a track is refused.
pub fn a_track_of_200000_rows_is_refused_with_the_limit_and_10000_load() {
    let ring = |n: usize, r: f64| -> Vec<[f64; 2]> {
        let mut points: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                [r * t.cos(), r * t.sin()]
            })
            .collect();
        points.push(points[0]);
        points
    };
    let json = |n: usize| {
        let r = n as f64 / 100.0;
        serde_json::json!({
            "format": "reward-studio-track", "version": 1, "name": "big",
            "centre": ring(n, r), "inner": ring(n, r - 0.5), "outer": ring(n, r + 0.5),
        })
        .to_string()
    };
    assert_eq!(
        track_file::load("big.json", json(200_000).as_bytes())
            .unwrap_err()
            .to_string(),
        "big.json: 200001 waypoints, more than the 10000 a track may have (the official \
         tracks have at most 401)"
    );
    let track = track_file::load("big.json", json(9_999).as_bytes())
        .unwrap()
        .track;
    assert_eq!(track.waypoints_m().len(), 10_000);
    // The local projections give the global scan's table.
    let centre = track.centre_line();
    for (i, q) in track.waypoints_m()[..9_999].iter().enumerate().step_by(97) {
        assert_eq!(
            track.ndists()[i],
            centre.project(*q).s_m / track.length_m(),
            "row {i}"
        );
    }
}

/// A row logged at y = 1e308, found by the fuzzing: its heatmap cell index was computed before
/// the bounds check, and `usize::MAX` rows × the columns overflowed.
pub fn a_row_far_off_the_track_is_outside_the_heatmap_not_an_overflow() {
    let far_row = simtrace_row("0").replace(",3.0,0.7,", ",3.0,1e308,");
    let run = run_of_rows("0-iteration.csv", &[far_row, simtrace_row("0")]).unwrap();
    let analysis = replayed(&run);
    assert_eq!(analysis.episodes.len(), 1);
    let far = glam::DVec2::new(3.0, 1e308);
    assert_eq!(analysis.heatmaps.cell(far), None);
}
