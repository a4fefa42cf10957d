//! Every shipped track loads and matches the facts of DEEPRACER.md §2 (independent truth:
//! the simulator's `track_len` in the real logs, and the table of §2.4).
#![cfg(not(target_arch = "wasm32"))]

use reward_studio::track::catalog::{self, Direction};
use reward_studio::track::{Track, TrackError};
use reward_studio::util::npy;

#[test]
fn every_shipped_track_loads() {
    assert_eq!(catalog::entries().len(), 91);
    for entry in catalog::entries() {
        let track = entry
            .load()
            .unwrap_or_else(|e| panic!("{}: {e}", entry.file_stem));
        assert!(track.is_closed(), "{} is a closed loop", entry.file_stem);
        assert_eq!(
            track.is_ccw(),
            entry.direction == Direction::CounterClockwise,
            "{}: file direction",
            entry.file_stem
        );
        assert!(
            track
                .curvature_per_waypoint(2)
                .iter()
                .all(|k| k.is_finite()),
            "{}",
            entry.file_stem
        );
    }
}

#[test]
fn lengths_equal_the_logged_track_len_bit_for_bit() {
    // `track_len` column of ../shared/logs (console/DRfC: reinvent_base; DROA: reInvent2019_wide_cw).
    let reinvent = catalog::find("reinvent_base").unwrap().load().unwrap();
    assert_eq!(reinvent.length_m(), 17.709159380834848);
    let wide_cw = catalog::find("reInvent2019_wide_cw")
        .unwrap()
        .load()
        .unwrap();
    assert_eq!(wide_cw.length_m(), 16.598090036588506);
}

#[test]
fn table_of_deepracer_md_2_4() {
    // (file stem, L m to 3 dp, N, official name)
    let rows = [
        ("reinvent_base", 17.709, 119, "re:Invent 2018"),
        ("2022_april_open_ccw", 50.281, 170, "Ace Speedway"),
        ("Albert", 51.389, 344, "Yun Speedway"),
        ("Oval_track", 19.550, 102, "Oval Track"),
        ("New_York_Track", 21.880, 172, "Empire City Training"),
        ("penbay_pro_cw", 89.235, 300, "Po-Chun Super Speedway"),
        ("Monaco", 60.266, 235, "European Seaside Circuit"),
    ];
    for (stem, length_m, n, name) in rows {
        let entry = catalog::find(stem).unwrap();
        let track = entry.load().unwrap();
        assert!(
            (track.length_m() - length_m).abs() < 5e-4,
            "{stem}: {}",
            track.length_m()
        );
        assert_eq!(track.waypoints_m().len(), n, "{stem}");
        assert_eq!(entry.name, name);
    }
    // Monaco is a clockwise single-direction file.
    assert_eq!(
        catalog::find("Monaco").unwrap().direction,
        Direction::Clockwise
    );
    let (lo, hi) = catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap()
        .width_range_m();
    assert!(
        (lo - 0.756).abs() < 5e-4 && (hi - 0.762).abs() < 5e-4,
        "{lo} {hi}"
    );
}

#[test]
fn new_york_has_a_70_byte_header_and_still_loads() {
    let bytes = catalog::find("New_York_Track")
        .unwrap()
        .npy_bytes()
        .unwrap();
    assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), 70);
    assert!(Track::from_npy(bytes).is_ok());
}

#[test]
fn cw_rows_are_ccw_rows_in_reverse_from_waypoint_2() {
    // DEEPRACER.md §2.2: cw row k = ccw row (2 − k) mod (N − 1).
    let ccw = catalog::find("2022_april_open_ccw")
        .unwrap()
        .load()
        .unwrap();
    let cw = catalog::find("2022_april_open_cw").unwrap().load().unwrap();
    let n = ccw.waypoints_m().len();
    for k in 0..n - 1 {
        let j = (2 + (n - 1) - k) % (n - 1);
        assert_eq!(cw.waypoints_m()[k], ccw.waypoints_m()[j], "row {k}");
        assert_eq!(cw.inner_border_m()[k], ccw.inner_border_m()[j], "row {k}");
    }
}

#[test]
fn an_npy_that_is_not_a_track_is_refused_with_the_reason() {
    let three_columns = npy::write_f64_matrix(4, 3, &[0.0; 12]);
    assert_eq!(
        Track::from_npy(&three_columns).unwrap_err().to_string(),
        "3 columns, expected at least 6 (centre x,y, inner x,y, outer x,y)"
    );
    let mut data = catalog::find("reinvent_base")
        .unwrap()
        .load()
        .map(|t| {
            (0..t.waypoints_m().len())
                .flat_map(|i| {
                    let (c, a, b) = (
                        t.waypoints_m()[i],
                        t.inner_border_m()[i],
                        t.outer_border_m()[i],
                    );
                    [c.x, c.y, a.x, a.y, b.x, b.y]
                })
                .collect::<Vec<_>>()
        })
        .unwrap();
    data[6 * 10 + 4] = f64::INFINITY;
    let bad = npy::write_f64_matrix(119, 6, &data);
    assert_eq!(
        Track::from_npy(&bad),
        Err(TrackError::NonFinite {
            row: 10,
            column: "outer x"
        })
    );
}

#[test]
fn each_bad_track_file_gets_a_message_naming_file_and_problem() {
    use reward_studio::track::file::load;
    let json = |centre: &str, inner: &str, outer: &str| {
        format!(
            r#"{{"format": "reward-studio-track", "version": 1, "centre": {centre}, "inner": {inner}, "outer": {outer}}}"#
        )
    };
    let three = "[[0,0],[1,0],[0,0]]";
    assert_eq!(
        load("tiny.json", json(three, three, three).as_bytes())
            .unwrap_err()
            .to_string(),
        "tiny.json: only 3 waypoints, a track needs at least 4"
    );
    let zero = "[[1,1],[1,1],[1,1],[1,1]]";
    assert_eq!(
        load("dot.json", json(zero, zero, zero).as_bytes())
            .unwrap_err()
            .to_string(),
        "dot.json: the centre line has zero length"
    );
    // The inner border swings across the centre line between rows 1 and 2.
    let centre = "[[2,-2],[2,2],[-2,2],[-2,-2],[2,-2]]";
    let inner = "[[1.5,-1.5],[3,3],[-1.5,1.5],[-1.5,-1.5],[1.5,-1.5]]";
    let outer = "[[2.5,-2.5],[2.5,2.5],[-2.5,2.5],[-2.5,-2.5],[2.5,-2.5]]";
    assert_eq!(
        load("crossed.json", json(centre, inner, outer).as_bytes())
            .unwrap_err()
            .to_string(),
        "crossed.json: the inner border (segment 0–1) crosses the centre line (segment 0–1)"
    );
    // NaN cannot be written in JSON; in an .npy it can.
    let mut data = vec![0.0; 6 * 5];
    for (i, v) in data.iter_mut().enumerate() {
        *v = i as f64;
    }
    data[7] = f64::NAN;
    let nan = npy::write_f64_matrix(5, 6, &data);
    assert_eq!(
        load("nan.npy", &nan).unwrap_err().to_string(),
        "nan.npy: row 1, column centre y: value is NaN or infinite"
    );
    let mut fortran = npy::write_f64_matrix(4, 6, &[0.0; 24]);
    let header_end = 10 + u16::from_le_bytes([fortran[8], fortran[9]]) as usize;
    let header = String::from_utf8(fortran[10..header_end].to_vec()).unwrap();
    let swapped = header.replace("False", "True ");
    fortran.splice(10..header_end, swapped.bytes());
    assert_eq!(
        load("f.npy", &fortran).unwrap_err().to_string(),
        "f.npy: array is in Fortran (column-major) order, expected fortran_order False"
    );
    let mut f4 = npy::write_f64_matrix(4, 6, &[0.0; 24]);
    let at = f4.windows(3).position(|w| w == b"<f8").unwrap();
    f4[at + 2] = b'4';
    let e = load("f4.npy", &f4).unwrap_err().to_string();
    assert!(
        e.starts_with("f4.npy: dtype is '<f4', expected '<f8'"),
        "{e}"
    );
    assert!(
        load("zip.npy", b"PK\x03\x04")
            .unwrap_err()
            .to_string()
            .starts_with("zip.npy: not a NumPy .npy file")
    );
    let mut v9 = npy::write_f64_matrix(4, 6, &[0.0; 24]);
    v9[6] = 9;
    assert!(
        load("v9.npy", &v9)
            .unwrap_err()
            .to_string()
            .starts_with("v9.npy: unsupported .npy format version 9.0")
    );
    let five_cols = npy::write_f64_matrix(4, 5, &[0.0; 20]);
    assert_eq!(
        load("five.npy", &five_cols).unwrap_err().to_string(),
        "five.npy: 5 columns, expected at least 6 (centre x,y, inner x,y, outer x,y)"
    );
}

#[test]
fn the_quick_centre_length_equals_the_track_length_bit_for_bit() {
    for entry in catalog::entries() {
        assert_eq!(
            entry.centre_length_m().to_bits(),
            entry.load().unwrap().length_m().to_bits(),
            "{}",
            entry.file_stem
        );
    }
}

/// The first rows of the real logs name the tracks they were recorded on (README of
/// ../shared/logs): re:Invent 2018 for the console and DRfC runs, and the clockwise wide
/// re:Invent 2019 for the DeepRacer-on-AWS continuous run, whose length both directions share.
#[test]
fn a_logs_first_row_finds_the_track_it_was_recorded_on() {
    use reward_studio::deepracer::simtrace::parse_log;
    // The track the log's first row names.
    let first_row_track = |text: &str| {
        let log = parse_log(text).unwrap();
        let row = &log.rows[0];
        let found = catalog::recorded_on(
            row.track_len_m,
            glam::DVec2::new(row.x_m, row.y_m),
            row.yaw_deg,
            row.closest_waypoint,
        );
        (row.track_len_m, found)
    };
    for (file, stem) in [
        ("console-training-simtrace-2-iteration.csv", "reinvent_base"),
        ("drfc-training-simtrace-2-iteration.csv", "reinvent_base"),
        (
            "drona-continuous-training-simtrace-0-iteration.csv",
            "reInvent2019_wide_cw",
        ),
    ] {
        let path = format!("{}/../shared/logs/{file}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        let (_, found) = first_row_track(&text);
        assert_eq!(found.map(|e| e.file_stem), Some(stem), "{file}");
        // A copy whose track_len is printed with two decimals, as DRfC prints it, finds the
        // same track (issue 19: it matched none and replayed on re:Invent 2018).
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        let column = header.split(',').position(|c| c == "track_len").unwrap();
        let rounded: Vec<String> = std::iter::once(header.to_owned())
            .chain(lines.map(|line| {
                let mut cells: Vec<String> = line.split(',').map(str::to_owned).collect();
                if let Some(cell) = cells.get_mut(column)
                    && let Ok(v) = cell.parse::<f64>()
                {
                    *cell = format!("{v:.2}");
                }
                cells.join(",")
            }))
            .collect();
        let (rounded_len_m, found_rounded) = first_row_track(&rounded.join("\n"));
        assert_ne!(rounded_len_m, found.unwrap().centre_length_m());
        assert_eq!(
            found_rounded.map(|e| e.file_stem),
            Some(stem),
            "{file}, rounded"
        );
    }
    assert!(catalog::recorded_on(12.345, glam::DVec2::ZERO, 0.0, 0).is_none());
}

#[test]
fn the_geometry_digest_follows_every_point() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    assert_eq!(track.geometry_digest(), track.clone().geometry_digest());
    assert_ne!(track.geometry_digest(), track.reversed().geometry_digest());
    let other = catalog::find("reInvent2019_wide_ccw")
        .unwrap()
        .load()
        .unwrap();
    assert_ne!(track.geometry_digest(), other.geometry_digest());
}
