//! The racing line. Every built-in track is checked in the browser (`tests/web.rs`, release
//! build: the solver is generic, so it compiles at the test profile's opt-level 0 here and
//! 91 tracks would take minutes); here, the tracks that once broke it and the errors.

use reward_studio::raceline::{self, LineMethod, LineSettings, RacelineError, default_margin_m};
use reward_studio::track::catalog;

use crate::raceline_check::{check, limits};

#[test]
fn the_tracks_that_once_broke_the_line_get_one_inside_the_margin() {
    // Tokyo: a bump on a border fanned the row-wise sections into a zig-zag; the September
    // open track: a kink of the centre line tighter than the car turns; Oval: the least gain.
    for name in [
        "Tokyo_Training_track",
        "2022_september_open_cw",
        "Oval_track",
    ] {
        let track = catalog::find(name).unwrap().load().unwrap();
        let (failures, plan) = check(name, &track);
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        let (plan, _) = plan.unwrap();
        assert!(
            plan.line.lap_time_secs() < plan.centre.lap_time_secs,
            "{name}"
        );
    }
}

#[test]
fn a_margin_the_road_cannot_keep_says_where_and_how_wide() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let settings = LineSettings {
        margin_m: 0.45,
        ..LineSettings::default()
    };
    let err = raceline::plan(&track, &settings, &limits()).unwrap_err();
    let RacelineError::NoRoom {
        width_m, margin_m, ..
    } = err
    else {
        panic!("{err:?}");
    };
    assert!(width_m < 2.0 * margin_m + 0.01, "{width_m}");
    let text = err.to_string();
    assert!(
        text.starts_with("no line fits: ") && text.contains("0.450 m from both borders"),
        "{text}"
    );
    let bad = LineSettings {
        spacing_m: f64::NAN,
        ..LineSettings::default()
    };
    let err = raceline::plan(&track, &bad, &limits()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "racing line settings: spacing NaN m is outside [0.03, 0.5] m"
    );
    // The default margin is the radius of the params engine's wheel centres round base_link.
    let front = 0.082311f64.hypot(0.079601);
    let rear = 0.081663f64.hypot(0.08105);
    assert_eq!(default_margin_m(), front.max(rear));
}

#[test]
fn the_minimum_time_line_is_shorter_and_no_slower_than_the_minimum_curvature_line() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let limits = limits();
    let curvature = raceline::plan(
        &track,
        &LineSettings {
            method: LineMethod::MinCurvature,
            ..LineSettings::default()
        },
        &limits,
    )
    .unwrap();
    let time = raceline::plan(&track, &LineSettings::default(), &limits).unwrap();
    assert!(time.line.lap_time_secs() <= curvature.line.lap_time_secs());
    assert!(time.line.length_m() < curvature.line.length_m());
    assert_eq!(curvature.line.length_share, 0.0);
    assert!(time.line.length_share > 0.0);
    // Both well under the centre line's lap (17 % and 7 % faster when this was written).
    assert!(time.line.lap_time_secs() < 0.9 * time.centre.lap_time_secs);
    assert!(curvature.line.lap_time_secs() < 0.97 * time.centre.lap_time_secs);
}
