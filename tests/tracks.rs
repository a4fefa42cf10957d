//! Every shipped track loads and matches the facts of DEEPRACER.md §2 (independent truth:
//! the simulator's `track_len` in the real logs, and the table of §2.4).
#![cfg(not(target_arch = "wasm32"))]

use reward_studio::catalog::{self, Direction};
use reward_studio::npy;
use reward_studio::track::{Track, TrackError};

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
            track.curvature_per_waypoint().iter().all(|k| k.is_finite()),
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
    let bytes = catalog::find("New_York_Track").unwrap().npy_bytes();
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
