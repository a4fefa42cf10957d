//! Property tests: random points on random (and on real) tracks. Degenerate inputs are
//! rejected explicitly; failures print the values (proptest shrinks them).
#![cfg(not(target_arch = "wasm32"))]

use glam::DVec2;
use proptest::prelude::*;
use reward_studio::deepracer::params::{BasePose, ParamsBuilder};
use reward_studio::track::Track;
use reward_studio::track::catalog;

/// A smooth random closed track: centre radius r(θ) = R0·(1 + Σ a_k sin(kθ + φ_k)), borders at
/// ±w/2 along the normals, N waypoints plus the closing copy. Amplitudes are kept small enough
/// that the borders never cross the centre line.
fn random_track() -> impl Strategy<Value = Track> {
    (
        3.0f64..8.0,
        prop::collection::vec((0.0f64..0.08, 0.0f64..std::f64::consts::TAU), 1..4),
        0.5f64..1.2,
        24usize..200,
        any::<bool>(),
    )
        .prop_map(|(r0, harmonics, width, n, reverse)| {
            let centre_at = |theta: f64| {
                let r = r0
                    * (1.0
                        + harmonics
                            .iter()
                            .enumerate()
                            .map(|(k, (a, phi))| a * ((k + 2) as f64 * theta + phi).sin())
                            .sum::<f64>());
                DVec2::new(r * theta.cos(), r * theta.sin())
            };
            let mut centre = Vec::new();
            let mut inner = Vec::new();
            let mut outer = Vec::new();
            for i in 0..n {
                let theta = i as f64 / n as f64 * std::f64::consts::TAU;
                let c = centre_at(theta);
                let tangent = (centre_at(theta + 1e-4) - centre_at(theta - 1e-4)).normalize();
                let left = DVec2::new(-tangent.y, tangent.x);
                centre.push(c);
                inner.push(c + left * width / 2.0);
                outer.push(c - left * width / 2.0);
            }
            centre.push(centre[0]);
            inner.push(inner[0]);
            outer.push(outer[0]);
            let track = Track::new(centre, inner, outer).expect("a valid random track");
            if reverse { track.reversed() } else { track }
        })
}

fn consecutive(track: &Track, [prev, next]: [usize; 2]) -> bool {
    let n = track.waypoints_m().len();
    next == (prev + 1) % n
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn projection_is_idempotent_and_distances_non_negative(
        track in random_track(),
        points in prop::collection::vec((-12.0f64..12.0, -12.0f64..12.0), 1..40),
    ) {
        let centre = track.centre_line();
        for (x, y) in points {
            let p = DVec2::new(x, y);
            let proj = centre.project(p);
            prop_assert!(proj.distance_m >= 0.0);
            prop_assert!((0.0..=track.length_m()).contains(&proj.s_m));
            // The closest point projects onto itself.
            let q = centre.interpolate(proj.s_m);
            let again = centre.project(q);
            prop_assert!((again.s_m - proj.s_m).abs() < 1e-9 || again.distance_m < 1e-12,
                "{p}: s {} then {}", proj.s_m, again.s_m);
            // The local search gives the global answer from any hint.
            for hint in [0, proj.segment, track.waypoints_m().len() / 2] {
                prop_assert_eq!(centre.project_near(p, hint), proj);
            }
        }
    }

    #[test]
    fn a_lap_keeps_progress_in_range_and_waypoints_consecutive(
        track in random_track(),
        start in 0.0f64..1.0,
        wobble in prop::collection::vec(-0.9f64..0.9, 50..400),
    ) {
        let mut builder = ParamsBuilder::new(&track, start);
        let spawn = BasePose::spawn(&track, start);
        let centre = track.centre_line();
        let length = track.length_m();
        let steps = wobble.len();
        let (w_lo, _) = track.width_range_m();
        for (k, w) in wobble.iter().enumerate() {
            // March once round the lap from just past the spawn point to just before it, with
            // a lateral offset of up to 0.9 half-widths.
            let s = (start * length + 0.2 + (k as f64) / steps as f64 * (length - 0.4)) % length;
            let a = centre.interpolate(s);
            let b = centre.interpolate((s + 0.02).min(length));
            let dir = (b - a).normalize_or_zero();
            if dir == DVec2::ZERO { continue; }
            let pose = if k == 0 { spawn } else {
                let front = a + DVec2::new(-dir.y, dir.x) * w * w_lo / 2.0;
                BasePose::from_front_point(front, dir.y.atan2(dir.x))
            };
            let params = builder.params(&pose, 1.0, 0.0, k as f64 + 2.0, None);
            let progress = params.progress.value();
            prop_assert!((0.0..=100.0).contains(&progress), "step {k}: progress {progress}");
            prop_assert!(params.distance_from_center >= 0.0);
            prop_assert!(params.track_width > 0.0);
            prop_assert!(consecutive(&track, params.closest_waypoints),
                "step {k}: {:?}", params.closest_waypoints);
        }
    }
}

/// The walking interpolation (pure pursuit's look-ahead and curvature preview) gives the very
/// point of the bisecting one on the three lines of every official track, for runs of s that
/// advance in steps shorter and longer than the segments, wrap past the end, and jump back.
#[test]
fn walking_interpolation_equals_the_bisecting_one_on_every_official_track() {
    let mut checked = 0usize;
    for entry in catalog::entries() {
        let track = entry.load().unwrap();
        for line in [track.centre_line(), track.inner_line(), track.outer_line()] {
            let length = line.length_m();
            for step_m in [0.037, 0.25, 0.9, 3.1] {
                let mut hint = usize::MAX;
                let mut s = -0.3;
                while s < 1.5 * length {
                    let wrapped = s.rem_euclid(length);
                    let walked = line.interpolate_walking(wrapped, &mut hint);
                    assert_eq!(
                        walked,
                        line.interpolate(wrapped),
                        "{} s {s}",
                        entry.file_stem
                    );
                    // Now and then a step back (a new look-ahead starts behind the last one).
                    s += if checked % 7 == 3 { -step_m } else { step_m };
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 100_000, "{checked}");
}

/// The neighbour-list search equals shapely's global scan on every official track, for the
/// three polylines the params use, from points on and around the road (up to 1.5 m out, past
/// the lists' reach) and hints a few segments off, as a moving car gives them; and the hinted
/// interpolation equals the plain one.
#[test]
fn fast_projection_equals_the_global_scan_on_every_official_track() {
    let mut checked = 0usize;
    for entry in catalog::entries() {
        let track = entry.load().unwrap();
        let centre = track.centre_line();
        let n = track.waypoints_m().len() - 1;
        for i in 0..n * 3 {
            let s = i as f64 / (n * 3) as f64 * track.length_m();
            let a = centre.interpolate(s);
            let b = centre.interpolate(s + 0.01);
            let normal = (b - a).normalize_or_zero().perp();
            let offset_m = 1.5 * ((i as f64) * 0.37).sin();
            let p = a + normal * offset_m;
            for line in [centre, track.inner_line(), track.outer_line()] {
                let global = line.project(p);
                let point = line.interpolate(global.s_m);
                for hint in [global.segment, global.segment + 1, 0] {
                    assert_eq!(line.interpolate_near(global.s_m, hint), point);
                }
                for shift in [-3isize, -1, 0, 2, 5] {
                    let hint = (global.segment as isize + shift).rem_euclid(n as isize) as usize;
                    assert_eq!(
                        line.project_near(p, hint),
                        global,
                        "{} point {p} hint {hint}",
                        entry.file_stem
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 100_000, "{checked}");
}

#[test]
fn covered_border_projections_equal_the_global_scans_on_every_official_track() {
    // params: the centre point (the front point projected onto the centre line, interpolated
    // back) projected onto each border. The cover measures only a few border segments; the
    // answer must be the global scan's, bit for bit, in both directions.
    let mut checked = 0usize;
    for entry in catalog::entries() {
        let forward = entry.load().unwrap();
        for track in [forward.reversed(), forward] {
            let centre = track.centre_line();
            let n = track.waypoints_m().len() - 1;
            let mut fronts: Vec<DVec2> = track.waypoints_m().to_vec();
            for i in 0..n * 4 {
                let s = i as f64 / (n * 4) as f64 * track.length_m();
                let a = centre.interpolate(s);
                let b = centre.interpolate(s + 0.01);
                let normal = (b - a).normalize_or_zero().perp();
                fronts.push(a + normal * 1.2 * ((i as f64) * 0.61).sin());
            }
            for front in fronts {
                let projection = centre.project(front);
                let p = centre.interpolate_near(projection.s_m, projection.segment);
                let global = |line: &reward_studio::geom::polyline::Polyline| {
                    line.interpolate(line.project(p).s_m)
                };
                assert_eq!(
                    track.border_points_m(p, projection.segment),
                    (global(track.inner_line()), global(track.outer_line())),
                    "{} front {front}",
                    entry.file_stem
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 50_000, "{checked}");
}

#[test]
fn real_tracks_keep_closest_waypoints_consecutive() {
    for stem in [
        "reinvent_base",
        "Albert",
        "Oval_track",
        "penbay_pro_cw",
        "Bowtie_track",
    ] {
        let track = catalog::find(stem).unwrap().load().unwrap();
        for k in 0..=1000 {
            let nd = k as f64 / 1000.0;
            let cw = track.closest_waypoints(nd);
            assert!(consecutive(&track, cw), "{stem} nd {nd}: {cw:?}");
        }
    }
}

#[test]
fn oval_track_duplicate_waypoint_follows_the_simulator_rule() {
    // DEEPRACER.md §2.3: rows 66 and 67 of Oval_track are the same point; with equal ndists the
    // first copy can only be `next` and the second only `prev`.
    let track = catalog::find("Oval_track").unwrap().load().unwrap();
    assert_eq!(track.waypoints_m()[66], track.waypoints_m()[67]);
    assert_eq!(track.ndists()[66], track.ndists()[67]);
    let nd = track.ndists()[66];
    assert_eq!(track.closest_waypoints(nd), [67, 68]);
    assert_eq!(track.closest_waypoints(nd - 1e-9), [65, 66]);
    // The community simulator's rule drops the copy: one waypoint fewer, same length.
    let sanitized = track.without_duplicate_waypoints().unwrap();
    assert_eq!(sanitized.waypoints_m().len(), 101);
    assert_eq!(sanitized.length_m(), track.length_m());
}

/// A command: sometimes absurd (NaN, ±∞, far out of range).
fn command() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -60.0f64..60.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => -1e9f64..1e9,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_car_stays_finite_and_within_the_clipped_ranges(
        commands in prop::collection::vec((command(), command(), 0.0f64..0.2), 1..200),
        tau_v in 0.001f64..2.0,
        tau_d in 0.001f64..2.0,
        gain in 0.5f64..2.0,
        understeer in 0.0f64..1.0,
        grip in 0.1f64..50.0,
    ) {
        use reward_studio::deepracer::{MAX_SPEED_MPS, MAX_STEERING_DEG};
        use reward_studio::sim::car::{CarModel, CarState};
        let model = CarModel {
            speed_time_constant_secs: tau_v,
            steering_time_constant_secs: tau_d,
            speed_gain: gain,
            understeer_s2_per_m: understeer,
            max_lateral_accel_mps2: grip,
            ..CarModel::default()
        };
        let mut car = CarState::at_rest(BasePose { position_m: DVec2::new(1.0, 2.0), yaw_rad: 0.3 });
        for (speed, steering, dt) in commands {
            car = model.step(&car, speed, steering, dt);
            prop_assert!(car.pose.position_m.is_finite() && car.pose.yaw_rad.is_finite(), "{car:?}");
            prop_assert!(car.speed_mps >= 0.0 && car.speed_mps <= gain * MAX_SPEED_MPS + 1e-9, "{car:?}");
            prop_assert!(car.steering_rad.abs() <= MAX_STEERING_DEG.to_radians() + 1e-12, "{car:?}");
            prop_assert!(car.pose.yaw_rad.abs() <= std::f64::consts::PI + 1e-12);
        }
    }
}
