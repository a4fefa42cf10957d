//! The racing line. Every built-in track is checked in the browser (`tests/web.rs`, release
//! build: the solver is generic, so it compiles at the test profile's opt-level 0 here and
//! 91 tracks would take minutes); here, the tracks that once broke it and the errors.

use reward_studio::geom::segment::menger_curvature;
use reward_studio::raceline::corridor::Corridor;
use reward_studio::raceline::{
    self, LineMethod, LineSettings, RacelineError, SpeedProfile, default_margin_m, k1999,
};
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
fn k1999s_line_makes_curvature_the_mean_of_its_neighbours_wherever_the_road_leaves_room() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let corridor = Corridor::new(&track, 0.15, default_margin_m()).unwrap();
    let (lo, hi) = (&corridor.lo, &corridor.hi);
    let t = k1999::smooth(&corridor, &corridor.centre_t, lo, hi, k1999::MAX_STRIDE);
    let p = corridor.points(&t);
    let n = p.len();
    let kappa = |i: usize| menger_curvature(p[(i + n - 1) % n], p[i], p[(i + 1) % n]).unwrap();
    let (mut free, mut worst, mut scale) = (0, 0.0f64, 0.0f64);
    let mut at_bound = 0;
    for i in 0..n {
        assert!(lo[i] <= t[i] && t[i] <= hi[i], "section {i} out of bounds");
        scale = scale.max(kappa(i).abs());
        // A section at a bound is held there; elsewhere the point is where curvature is
        // the length-weighted mean of its neighbours' (K1999's fixed point).
        let room = 1e-6;
        if t[i] - lo[i] < room || hi[i] - t[i] < room {
            at_bound += 1;
            continue;
        }
        free += 1;
        let (a, b) = (
            p[i].distance(p[(i + n - 1) % n]),
            p[i].distance(p[(i + 1) % n]),
        );
        let target = (b * kappa((i + n - 1) % n) + a * kappa((i + 1) % n)) / (a + b);
        worst = worst.max((kappa(i) - target).abs());
    }
    assert!(
        free > n / 2 && at_bound > 4,
        "{free} free, {at_bound} at a bound of {n}"
    );
    // The curvature reaches 1.25 /m here and the worst point was 0.0053 /m off when this was
    // written; the sweeps stop once no point moves 10 µm.
    assert!(worst < 0.01 * scale, "worst {worst} /m against {scale} /m");
    // And it laps well inside the centre line's time under the same car.
    let limits = limits();
    let lap = SpeedProfile::of_loop(&p, &limits).lap_time_secs;
    let centre = SpeedProfile::of_loop(&corridor.centre_m, &limits).lap_time_secs;
    assert!(
        lap < 0.9 * centre,
        "{lap} s against the centre's {centre} s"
    );
}

#[test]
fn the_minimum_time_line_keeps_k1999s_where_it_laps_faster() {
    // Where this was written the curvature–length family laps arctic_open_ccw in 12.98 s,
    // K1999's line in 12.73 s; on re:Invent 2018 6.75 s against 6.98 s.
    let limits = limits();
    for (name, k1999_kept) in [("arctic_open_ccw", true), ("reinvent_base", false)] {
        let track = catalog::find(name).unwrap().load().unwrap();
        let plan = raceline::plan(&track, &LineSettings::default(), &limits).unwrap();
        let lap = |method| plan.tried_lap(method).unwrap().clone().unwrap();
        let (family, k1999) = (lap(LineMethod::MinTime), lap(LineMethod::K1999));
        assert_eq!(plan.line.lap_time_secs(), family.min(k1999), "{name}");
        assert_eq!(
            plan.line.method == LineMethod::K1999,
            k1999_kept,
            "{name}: {family} s against K1999's {k1999} s"
        );
        let alone = LineSettings {
            method: LineMethod::K1999,
            ..LineSettings::default()
        };
        let alone = raceline::plan(&track, &alone, &limits).unwrap();
        assert_eq!(alone.line.lap_time_secs(), k1999, "{name}");
        assert_eq!(alone.tried.len(), 1);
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
