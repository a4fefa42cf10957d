//! The reward engine against values worked out by hand (each test's comments show the sums).
//!
//! The params are synthetic: a car on a regular 12-gon of radius 2 m (κ = 0.5 /m at every
//! waypoint for any window), track_length 20 m, so every quantity is easy to compute on paper.

use std::sync::Arc;

use glam::DVec2;
use reward_studio::deepracer::params::{BasePose, Params, ParamsBuilder, Progress};
use reward_studio::reward::Term;
use reward_studio::reward::design::{
    CurveWeightingMode, Design, EpsilonMode, GammaMode, HeadingShape, LineDistanceShape,
    OffTrackCondition, ProgressUnits, SegmentMode, SpeedScale, VelocityShape,
};
use reward_studio::reward::engine::{Breakdown, REWARD_LIMIT, RewardEngine};
use reward_studio::reward::line::LineTable;
use reward_studio::reward::presets;
use reward_studio::reward::samples;
use reward_studio::track::catalog;

const TOL: f64 = 1e-12;

fn ring() -> Arc<[DVec2]> {
    let mut points: Vec<DVec2> = (0..12)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 12.0;
            DVec2::new(2.0 * a.cos(), 2.0 * a.sin())
        })
        .collect();
    points.push(points[0]);
    points.into()
}

/// A car state: the step, the front point, progress (%), steering (deg), speed (m/s).
struct Car {
    steps: f64,
    x: f64,
    y: f64,
    progress: f64,
    steering_deg: f64,
    speed_mps: f64,
}

impl Default for Car {
    fn default() -> Self {
        Self {
            steps: 2.0,
            x: 0.0,
            y: 0.0,
            progress: 1.0,
            steering_deg: 0.0,
            speed_mps: 1.0,
        }
    }
}

fn params(car: Car) -> Params {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut builder = ParamsBuilder::new(&track, 0.0);
    let mut p = builder.params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None);
    p.waypoints = ring();
    p.closest_waypoints = [0, 1];
    p.track_length = 20.0;
    p.track_width = 0.8;
    p.distance_from_center = 0.0;
    p.heading = 105.0; // the chord from waypoint 0 to 1 of the 12-gon points at 105°
    p.all_wheels_on_track = true;
    p.is_offtrack = false;
    p.steps = car.steps;
    p.x = car.x;
    p.y = car.y;
    p.progress = Progress::Percent(car.progress);
    p.steering_angle = car.steering_deg;
    p.speed = car.speed_mps;
    p
}

/// Feed the cars in order to a fresh engine; the breakdown of each call.
fn run(design: &Design, cars: Vec<Car>) -> Vec<Breakdown> {
    let mut engine = RewardEngine::new(design.clone());
    cars.into_iter()
        .map(|car| engine.reward(&params(car)))
        .collect()
}

fn only(term: Term) -> Design {
    let mut d = Design::default();
    *d.enabled_mut(term) = true;
    d
}

/// Two calls: at the origin with progress 1 %, then 0.1 m further (0.06, 0.08) with 1.5 %.
fn two_steps() -> Vec<Car> {
    vec![
        Car::default(),
        Car {
            steps: 3.0,
            x: 0.06,
            y: 0.08,
            progress: 1.5,
            ..Car::default()
        },
    ]
}

fn assert_close(actual: f64, expected: f64) {
    assert!(
        (actual - expected).abs() < TOL,
        "{actual} differs from the hand-computed {expected}"
    );
}

#[test]
fn progress_in_metres_with_fixed_epsilon() {
    // ΔProgress = 0.5 % of 20 m = 0.1 m; ΔL = 0.1 m; ε = 0.01 m: 0.1 / 0.11.
    let mut d = only(Term::Progress);
    d.progress.units = ProgressUnits::Metres;
    d.progress.epsilon.mode = EpsilonMode::Fixed;
    d.progress.epsilon.fixed_m = 0.01;
    let out = run(&d, two_steps());
    assert!(out[0].new_episode);
    assert_eq!(out[0].total, 0.0); // no previous call: nothing measured
    assert!(!out[1].new_episode);
    assert_close(out[1].delta_distance_m, 0.1);
    assert_close(out[1].delta_progress, 0.1);
    assert_close(out[1].total, 0.1 / 0.11);
}

#[test]
fn progress_in_percent_with_weight() {
    // 0.5 points / (0.1 + 0.01) m = 4.5454…, weight 2 → 9.0909….
    let mut d = only(Term::Progress);
    d.progress.units = ProgressUnits::Percent;
    d.progress.weight = 2.0;
    let out = run(&d, two_steps());
    assert_close(out[1].term(Term::Progress).value, 0.5 / 0.11);
    assert_close(out[1].total, 2.0 * 0.5 / 0.11);
}

#[test]
fn unregularised_progress_and_the_zero_distance_rule() {
    // ε = 0: 0.1 m / 0.1 m = 1; a third call at the same point (ΔL = 0) gives 0, not ∞.
    let mut d = only(Term::Progress);
    d.progress.epsilon.mode = EpsilonMode::Zero;
    let mut cars = two_steps();
    cars.push(Car {
        steps: 4.0,
        x: 0.06,
        y: 0.08,
        progress: 1.6,
        ..Car::default()
    });
    let out = run(&d, cars);
    assert_close(out[1].total, 1.0);
    assert_eq!(out[2].delta_distance_m, 0.0);
    assert_eq!(out[2].total, 0.0);
}

#[test]
fn adaptive_epsilon_over_the_last_w_steps() {
    // W = 2, α = 0.5. Steps of ΔL 0.1, 0.3, 0.5 m (along x), each with ΔProgress 1 % = 0.2 m.
    // Call 3: window [0.1, 0.3] → ε = 0.5·0.2 = 0.1 → 0.2 / (0.3 + 0.1) = 0.5.
    // Call 4: window [0.3, 0.5] → ε = 0.5·0.4 = 0.2 → 0.2 / (0.5 + 0.2) = 0.285714….
    let mut d = only(Term::Progress);
    d.progress.epsilon.mode = EpsilonMode::Adaptive;
    d.progress.epsilon.alpha = 0.5;
    d.progress.epsilon.window = 2;
    let xs = [0.0, 0.1, 0.4, 0.9];
    let cars = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| Car {
            steps: 2.0 + i as f64,
            x,
            progress: 1.0 + i as f64,
            ..Car::default()
        })
        .collect();
    let out = run(&d, cars);
    assert_close(out[1].epsilon_m, 0.05); // window [0.1]
    assert_close(out[2].epsilon_m, 0.1);
    assert_close(out[2].total, 0.5);
    assert_close(out[3].epsilon_m, 0.2);
    assert_close(out[3].total, 0.2 / 0.7);
}

#[test]
fn time_decaying_epsilon_counts_calls_across_episodes() {
    // ε0 = 0.05, β = 0.1. t is the call index of the process: the 4th call has t = 3 even
    // though an episode restarted at the 3rd: ε = 0.05·e^(−0.3) = 0.0370409….
    let mut d = only(Term::Progress);
    d.progress.epsilon.mode = EpsilonMode::Decaying;
    d.progress.epsilon.epsilon0_m = 0.05;
    d.progress.epsilon.beta = 0.1;
    let mut cars = two_steps();
    cars.extend(two_steps());
    let out = run(&d, cars);
    assert!(out[2].new_episode);
    assert_eq!(out[3].call, 3);
    let eps = 0.05 * (-0.3f64).exp();
    assert_close(out[3].epsilon_m, eps);
    assert_close(out[3].total, 0.1 / (0.1 + eps));
}

#[test]
fn curvature_aware_epsilon() {
    // κ = 0.5 on the 12-gon; ε0 = 0.02, g = 2 m: ε = 0.02·(1 + 2·0.5) = 0.04 → 0.1 / 0.14.
    let mut d = only(Term::Progress);
    d.progress.epsilon.mode = EpsilonMode::Curvature;
    d.progress.epsilon.epsilon0_m = 0.02;
    d.progress.epsilon.gain_m = 2.0;
    let out = run(&d, two_steps());
    assert_close(out[1].curvature_per_m, 0.5);
    assert_close(out[1].epsilon_m, 0.04);
    assert_close(out[1].total, 0.1 / 0.14);
}

#[test]
fn velocity_exponential_and_quadratic() {
    // α = 3, v_target = 1, v = 0.8: e^(−0.6) = 0.548811636…; quadratic 1 − 3·0.04 = 0.88.
    let mut d = only(Term::Velocity);
    let slow = || {
        vec![Car {
            speed_mps: 0.8,
            ..Car::default()
        }]
    };
    assert_close(run(&d, slow())[0].total, (-0.6f64).exp());
    d.velocity.shape = VelocityShape::Quadratic;
    assert_close(run(&d, slow())[0].total, 0.88);
    // v_target 2 with v = 0.8: 1 − 3·1.44 < 0 → 0.
    d.velocity.target_mps = 2.0;
    assert_eq!(run(&d, slow())[0].total, 0.0);
}

/// Steering 5° then −5°: Δθ = 10°, at speed 1.
fn steering_swing() -> Vec<Car> {
    vec![
        Car {
            steering_deg: 5.0,
            ..Car::default()
        },
        Car {
            steps: 3.0,
            x: 0.06,
            y: 0.08,
            progress: 1.5,
            steering_deg: -5.0,
            ..Car::default()
        },
    ]
}

#[test]
fn steering_penalty_every_weighting() {
    let mut d = only(Term::Steering);
    d.steering.k_per_deg = 0.01;
    // Unweighted: −0.01·10 = −0.1. The first call has no previous steering: 0.
    d.steering.curve_weighting = CurveWeightingMode::None;
    let out = run(&d, steering_swing());
    assert_eq!(out[0].total, 0.0);
    assert_close(out[1].delta_steering_deg, 10.0);
    assert_close(out[1].total, -0.1);
    // Linear, γ = 1 m, κ = 0.5: w = 0.5 → −0.05.
    d.steering.curve_weighting = CurveWeightingMode::Linear;
    d.steering.gamma.value = 1.0;
    assert_close(run(&d, steering_swing())[1].total, -0.05);
    // Linear, γ = 3 m: γκ = 1.5 → w = 1 → no penalty.
    d.steering.gamma.value = 3.0;
    assert_eq!(run(&d, steering_swing())[1].total, 0.0);
    // Ratio, γ = 1.5 /m: w = 0.5/2 = 0.25 → −0.075.
    d.steering.curve_weighting = CurveWeightingMode::Ratio;
    d.steering.gamma.value = 1.5;
    assert_close(run(&d, steering_swing())[1].total, -0.075);
    // Ratio with γ adaptive over the track, α_γ = 2: mean κ = 0.5 → γ = 1 → w = 1/3 → −0.0666….
    d.steering.gamma.mode = GammaMode::AdaptiveTrack;
    d.steering.gamma.alpha = 2.0;
    let out = run(&d, steering_swing());
    assert_close(out[1].gamma, 1.0);
    assert_close(out[1].total, -0.1 * (2.0 / 3.0));
    // Adaptive over a window of waypoints (every κ is 0.5 on the 12-gon): the same.
    d.steering.gamma.mode = GammaMode::AdaptiveWindow;
    d.steering.gamma.half_window = 3;
    assert_close(run(&d, steering_swing())[1].total, -0.1 * (2.0 / 3.0));
    // Speed-proportional scale, v_ref = 2 m/s at v = 1: ×0.5 → −0.0333….
    d.steering.speed_scale = SpeedScale::Proportional;
    d.steering.reference_speed_mps = 2.0;
    assert_close(run(&d, steering_swing())[1].total, -0.1 * (2.0 / 3.0) * 0.5);
}

#[test]
fn segment_weights_threshold_and_blend() {
    // Progress (0.1/0.11), velocity (1 at v = 1) and unweighted steering (−0.1), each weight 1.
    let mut d = only(Term::Progress);
    d.velocity.enabled = true;
    d.steering.enabled = true;
    d.steering.curve_weighting = CurveWeightingMode::None;
    d.segments.straight.progress = 1.0;
    d.segments.straight.velocity = 3.0;
    d.segments.straight.steering = 1.0;
    d.segments.curve.progress = 2.0;
    d.segments.curve.velocity = 1.0;
    d.segments.curve.steering = 4.0;
    let progress = 0.1 / 0.11;
    // Off: 0.9090… + 1 − 0.1.
    assert_close(run(&d, steering_swing())[1].total, progress + 1.0 - 0.1);
    // Threshold 0.4 /m < κ = 0.5: a curve → 2·0.9090… + 1·1 + 4·(−0.1).
    d.segments.mode = SegmentMode::Threshold;
    d.segments.threshold_per_m = 0.4;
    let out = run(&d, steering_swing());
    assert_eq!(out[1].curve_share, 1.0);
    assert_close(out[1].total, 2.0 * progress + 1.0 - 0.4);
    // Threshold 0.6 /m: a straight → 0.9090… + 3 − 0.1.
    d.segments.threshold_per_m = 0.6;
    assert_close(run(&d, steering_swing())[1].total, progress + 3.0 - 0.1);
    // Blend by w_curve: linear γ = 1 m → w = 0.5; factors progress 1.5, velocity 2,
    // steering 2.5; the steering penalty itself is weighted: −0.1·0.5 = −0.05.
    d.segments.mode = SegmentMode::Blend;
    d.steering.curve_weighting = CurveWeightingMode::Linear;
    d.steering.gamma.value = 1.0;
    let out = run(&d, steering_swing());
    assert_close(out[1].curve_share, 0.5);
    assert_close(out[1].total, 1.5 * progress + 2.0 - 2.5 * 0.05);
}

#[test]
fn centre_line_and_borders_samples() {
    let d = only(Term::Centerline);
    // track_width 0.8: markers at 0.08, 0.2, 0.4.
    for (distance_m, expected) in [(0.08, 1.0), (0.1, 0.5), (0.3, 0.1), (0.41, 1e-3)] {
        let mut p = params(Car::default());
        p.distance_from_center = distance_m;
        assert_eq!(RewardEngine::new(d.clone()).reward(&p).total, expected);
    }
    let d = only(Term::Borders);
    // 0.4 − 0.34 = 0.06 ≥ 0.05 → 1; 0.4 − 0.36 = 0.04 → 0.001; a wheel off → 0.001.
    let mut p = params(Car::default());
    p.distance_from_center = 0.34;
    assert_eq!(RewardEngine::new(d.clone()).reward(&p).total, 1.0);
    p.distance_from_center = 0.36;
    assert_eq!(RewardEngine::new(d.clone()).reward(&p).total, 1e-3);
    p.distance_from_center = 0.0;
    p.all_wheels_on_track = false;
    assert_eq!(RewardEngine::new(d).reward(&p).total, 1e-3);
}

#[test]
fn zigzag_rule_lowers_positive_and_negative_totals() {
    // Centre-line 1 at 20° > 15°: ×0.8 → 0.8. At exactly 15°: unchanged.
    let d = presets::preset("zigzag").unwrap();
    let mut p = params(Car::default());
    p.steering_angle = -20.0;
    assert_close(RewardEngine::new(d.clone()).reward(&p).total, 0.8);
    assert_eq!(samples::zig_zag(&p), 0.8);
    p.steering_angle = 15.0;
    assert_eq!(RewardEngine::new(d.clone()).reward(&p).total, 1.0);
    // A negative total (step cost −0.5) is lowered too: −0.5 − 0.2·0.5 = −0.6.
    let mut d = only(Term::StepCost);
    d.step_cost.cost = 0.5;
    d.zigzag.enabled = true;
    p.steering_angle = 20.0;
    assert_close(RewardEngine::new(d).reward(&p).total, -0.6);
}

#[test]
fn heading_alignment() {
    // The chord 0 → 1 points at 105°. Heading 100: error 5° ≤ 10 → 1; heading 80: 25° → 0.5.
    let mut d = only(Term::Heading);
    let mut p = params(Car::default());
    p.heading = 100.0;
    let b = RewardEngine::new(d.clone()).reward(&p);
    assert_close(b.heading_error_deg, 5.0);
    assert_eq!(b.total, 1.0);
    p.heading = 80.0;
    assert_eq!(RewardEngine::new(d.clone()).reward(&p).total, 0.5);
    // Cosine: cos 25° = 0.906307787….
    d.heading.shape = HeadingShape::Cosine;
    assert_close(
        RewardEngine::new(d.clone()).reward(&p).total,
        25f64.to_radians().cos(),
    );
    // Wrap-around: heading −150 is 105 − (−150) = 255 → 105° of error; cosine < 0 → 0.
    p.heading = -150.0;
    let b = RewardEngine::new(d).reward(&p);
    assert_close(b.heading_error_deg, 105.0);
    assert_eq!(b.total, 0.0);
}

#[test]
fn offtrack_rule_and_step_cost() {
    // Velocity 1 − cost 0.25 = 0.75 on track; off track the total becomes the floor 0.001.
    let mut d = only(Term::Velocity);
    d.step_cost.enabled = true;
    d.step_cost.cost = 0.25;
    d.offtrack.enabled = true;
    let mut p = params(Car::default());
    assert_close(RewardEngine::new(d.clone()).reward(&p).total, 0.75);
    p.all_wheels_on_track = false;
    assert_close(RewardEngine::new(d.clone()).reward(&p).total, 0.75);
    d.offtrack.condition = OffTrackCondition::AnyWheelOff;
    assert_eq!(RewardEngine::new(d.clone()).reward(&p).total, 1e-3);
    d.offtrack.condition = OffTrackCondition::Offtrack;
    p.is_offtrack = true;
    let b = RewardEngine::new(d).reward(&p);
    assert!(b.offtrack_applied);
    assert_eq!(b.total, 1e-3);
}

#[test]
fn new_episode_detection() {
    let d = only(Term::Progress);
    let car = |steps: f64, x: f64, progress: f64| Car {
        steps,
        x,
        progress,
        ..Car::default()
    };
    let out = run(
        &d,
        vec![
            car(2.0, 0.0, 1.0),
            car(3.0, 0.1, 1.5),  // measured
            car(3.0, 0.2, 2.0),  // steps did not grow: new episode
            car(4.0, 0.3, 2.5),  // measured
            car(5.0, 0.4, 80.0), // progress jumped 77.5 points: new episode
            car(6.0, 0.5, 80.5), // measured
            car(2.0, 0.6, 81.0), // steps back to 2: new episode
        ],
    );
    let new: Vec<bool> = out.iter().map(|b| b.new_episode).collect();
    assert_eq!(new, [true, false, true, false, true, false, true]);
    assert!(out[3].total > 0.0 && out[4].total == 0.0);
}

#[test]
fn total_is_clamped_and_never_nan() {
    // ε = 0, ΔL = 1e-9 m, ΔProgress 10 points, weight 100: 1e12 → clamped to 1e5.
    let mut d = only(Term::Progress);
    d.progress.units = ProgressUnits::Percent;
    d.progress.epsilon.mode = EpsilonMode::Zero;
    d.progress.weight = 100.0;
    let out = run(
        &d,
        vec![
            Car::default(),
            Car {
                steps: 3.0,
                x: 1e-9,
                progress: 11.0,
                ..Car::default()
            },
        ],
    );
    assert_eq!(out[1].total, REWARD_LIMIT);
    // NaN in the params: every term finite, the total finite.
    let mut d = presets::preset("paper").unwrap();
    d.heading.enabled = true;
    d.borders.enabled = true;
    let mut engine = RewardEngine::new(d);
    for _ in 0..3 {
        let mut p = params(Car::default());
        p.x = f64::NAN;
        p.speed = f64::NAN;
        p.steering_angle = f64::INFINITY;
        p.heading = f64::NAN;
        let b = engine.reward(&p);
        assert!(b.total.is_finite());
        assert!(b.terms.iter().all(|t| t.value.is_finite()));
    }
}

#[test]
fn aws_presets_equal_the_aws_samples_on_a_real_log() {
    // Every row of three real logs, re-scored with the three sample presets, equals the sample
    // functions in samples.rs (the centre-line one is held to the run's own Python by
    // check_score.py).
    for (log_name, track_stem) in [
        ("drfc-training-simtrace-2-iteration.csv", "reinvent_base"),
        ("console-training-simtrace-2-iteration.csv", "reinvent_base"),
        (
            "drona-continuous-training-simtrace-0-iteration.csv",
            "reInvent2019_wide_cw",
        ),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/logs")
            .join(log_name);
        let text = std::fs::read_to_string(&path).expect("the logs in ../shared/logs");
        let log = reward_studio::deepracer::simtrace::parse_log(&text).unwrap();
        let track = catalog::find(track_stem).unwrap().load().unwrap();
        let steps = reward_studio::sim::replay::replay(&track, &log.rows);
        assert!(steps.len() > 100, "{log_name}");
        check_samples(&steps);
    }
}

fn check_samples(steps: &[reward_studio::sim::replay::ReplayedStep]) {
    for (name, sample) in [
        ("centerline", samples::centre_line as fn(&Params) -> f64),
        ("zigzag", samples::zig_zag),
    ] {
        let mut engine = RewardEngine::new(presets::preset(name).unwrap());
        for step in steps {
            assert_eq!(
                engine.reward(&step.params).total,
                sample(&step.params),
                "{name}"
            );
        }
    }
    let mut engine = RewardEngine::new(presets::preset("borders").unwrap());
    for step in steps {
        assert_eq!(
            engine.reward(&step.params).total,
            samples::borders(&step.params, 0.05)
        );
    }
}

#[test]
fn every_preset_validates_and_round_trips() {
    for preset in presets::PRESETS {
        let design = preset.design();
        assert_eq!(design.validate(), Ok(()), "{}", preset.name);
        let back = Design::from_json(preset.name, &design.to_json()).unwrap();
        assert_eq!(back, design);
    }
    // paper and paper-unweighted differ only in w_curve.
    let mut weighted = presets::preset("paper").unwrap();
    let unweighted = presets::preset("paper-unweighted").unwrap();
    assert_eq!(weighted.velocity.alpha, 3.0);
    weighted.steering.curve_weighting = CurveWeightingMode::None;
    weighted.name = unweighted.name.clone();
    assert_eq!(weighted, unweighted);
}

/// The racing-line terms on a 4 m × 2 m rectangle driven anticlockwise from (0, 0): speed
/// commands 2 m/s at the corners on the x axis, 1 m/s at the others; its lap from rest 6 s.
fn rectangle_line() -> Arc<LineTable> {
    let rows = vec![
        [0.0, 0.0, 2.0],
        [4.0, 0.0, 2.0],
        [4.0, 2.0, 1.0],
        [0.0, 2.0, 1.0],
    ];
    Arc::new(LineTable::new(rows, 6.0).unwrap())
}

fn line_call(design: &Design, car: Car, heading_deg: f64) -> Breakdown {
    let mut p = params(car);
    p.heading = heading_deg;
    RewardEngine::with_line(design.clone(), Some(rectangle_line())).reward(&p)
}

#[test]
fn the_distance_to_the_line_by_hand() {
    // (1, −0.3): 0.3 m below the first side.
    let car = || Car {
        x: 1.0,
        y: -0.3,
        ..Car::default()
    };
    let mut d = only(Term::LineDistance);
    d.line_distance.width_m = 0.2;
    let b = line_call(&d, car(), 0.0);
    assert_close(b.line.distance_m, 0.3);
    // Gaussian: e^(−0.09 / (2·0.04)) = e^(−1.125).
    assert_close(b.total, (-1.125f64).exp());
    d.line_distance.shape = LineDistanceShape::Linear;
    d.line_distance.width_m = 0.5;
    assert_close(line_call(&d, car(), 0.0).total, 0.4); // 1 − 0.3/0.5
    d.line_distance.width_m = 0.25;
    assert_eq!(line_call(&d, car(), 0.0).total, 0.0); // beyond the zero
    d.line_distance.shape = LineDistanceShape::Band;
    d.line_distance.outside_value = 0.25;
    d.line_distance.weight = 2.0;
    assert_eq!(line_call(&d, car(), 0.0).total, 0.5); // 2 × the outside value
    d.line_distance.width_m = 0.3;
    assert_eq!(line_call(&d, car(), 0.0).total, 2.0); // d ≤ w: inside the band
}

#[test]
fn the_speed_against_the_lines_speed_by_hand() {
    // (4.2, 1.5) projects to (4, 1.5) on the second side: ¾ of the way from 2 to 1 m/s.
    let car = || Car {
        x: 4.2,
        y: 1.5,
        speed_mps: 1.75,
        ..Car::default()
    };
    let mut d = only(Term::LineSpeed);
    d.line_speed.alpha = 2.0;
    let b = line_call(&d, car(), 90.0);
    assert_close(b.line.speed_mps, 1.25);
    assert_close(b.total, (-2.0f64 * 0.5).exp()); // e^(−2·|1.25 − 1.75|)
    d.line_speed.shape = VelocityShape::Quadratic;
    assert_close(line_call(&d, car(), 90.0).total, 0.5); // 1 − 2·0.5²
}

#[test]
fn the_heading_to_the_line_ahead_by_hand() {
    // At (1, −1), the line's nearest point is (1, 0); 3 m along it is (4, 0): the direction
    // (3, 1) is atan(1/3) = 18.43°. With heading 0 the error is 18.43°.
    let car = || Car {
        x: 1.0,
        y: -1.0,
        ..Car::default()
    };
    let mut d = only(Term::LineHeading);
    d.line_heading.lookahead_m = 3.0;
    let b = line_call(&d, car(), 0.0);
    let error = (1.0f64 / 3.0).atan().to_degrees();
    assert_close(b.line.heading_error_deg, error);
    assert_close(b.total, error.to_radians().cos()); // cosine
    // 4 m along wraps round the corner to (4, 1): direction (3, 2), heading 90° → 56.31° off.
    d.line_heading.lookahead_m = 4.0;
    let b = line_call(&d, car(), 90.0);
    assert_close(
        b.line.heading_error_deg,
        90.0 - (2.0f64 / 3.0).atan().to_degrees(),
    );
    d.line_heading.shape = HeadingShape::Threshold;
    d.line_heading.threshold_deg = 60.0;
    assert_eq!(line_call(&d, car(), 90.0).total, 1.0);
    d.line_heading.threshold_deg = 50.0;
    d.line_heading.outside_value = 0.2;
    assert_eq!(line_call(&d, car(), 90.0).total, 0.2);
}

#[test]
fn the_pace_by_hand() {
    // The line's lap from rest: 6 s = 90 steps; full marks at 1× (90 steps), nothing at 3×
    // (270 steps). At step 60 with 40 % done, the projected lap is 150 steps: (270 − 150) /
    // (270 − 90) = 2/3.
    let car = |steps: f64, progress: f64| Car {
        steps,
        progress,
        x: 1.0,
        ..Car::default()
    };
    let d = only(Term::Pace);
    let b = line_call(&d, car(60.0, 40.0), 0.0);
    assert_close(b.line.projected_steps, 150.0);
    assert_close(b.total, 2.0 / 3.0);
    assert_eq!(line_call(&d, car(20.0, 40.0), 0.0).total, 1.0); // faster than the line
    assert_eq!(line_call(&d, car(200.0, 40.0), 0.0).total, 0.0); // 500 steps: too slow
    // Before 5 % nothing is projected.
    let b = line_call(&d, car(3.0, 4.9), 0.0);
    assert_eq!((b.line.projected_steps, b.total), (0.0, 0.0));
    // The lap completed in 180 steps: ½, × (1 + 20 · 90) on that call.
    assert_close(line_call(&d, car(180.0, 100.0), 0.0).total, 0.5 * 1801.0);
}

#[test]
fn without_a_line_the_line_terms_pay_nothing() {
    let mut d = presets::preset("raceline").unwrap();
    d.offtrack.enabled = false;
    let b = RewardEngine::new(d.clone()).reward(&params(Car::default()));
    assert_eq!(b.total, 0.0);
    assert!(b.term(Term::LineDistance).enabled);
    // With the line: the car at (0, 0) is on it.
    let b = line_call(&d, Car::default(), 0.0);
    assert_eq!(b.line.distance_m, 0.0);
    assert_eq!(b.term(Term::LineDistance).contribution, 1.0);
}

/// Two objects on a 16 m loop (as in OBJECTS.md §6.1): box 0 at 2 m along the centre line,
/// 0.25 m left of it; box 1 at 15.5 m, 0.25 m right. `closest_objects` = [behind, ahead].
fn with_objects(mut p: Params, projection_m: f64, closest: [usize; 2], car_m: f64) -> Params {
    p.track_length = 16.0;
    p.projection_distance = projection_m;
    p.objects_location = vec![DVec2::new(2.0, 0.25), DVec2::new(15.5, -0.25)].into();
    p.objects_distance = vec![2.0, 15.5];
    p.objects_distance_from_center = vec![0.25, 0.25];
    p.objects_left_of_center = vec![true, false];
    p.objects_heading = vec![0.0, 0.0];
    p.objects_speed = vec![0.0, 0.0];
    p.closest_objects = closest;
    p.distance_from_center = car_m.abs();
    p.is_left_of_center = car_m > 0.0;
    p
}

#[test]
fn the_object_clearance_by_hand() {
    let d = only(Term::ObjectClearance); // 1.5 m ahead, 0.5 m behind, 0.4 m across
    let call = |p: Params| RewardEngine::new(d.clone()).reward(&p);
    // The car 0.1 m right of the centre at 1 m: box 0 is 1 m ahead (near 1 − 1/1.5 = ⅓), 0.35 m
    // to its side (overlap 1 − 0.35/0.4 = ⅛); box 1, 14.5 m on, is 1.5 m behind: passed.
    let b = call(with_objects(params(Car::default()), 1.0, [1, 0], -0.1));
    assert_close(b.objects.gap_m, 1.0);
    assert_close(b.objects.lateral_m, 0.35);
    assert_close(b.objects.near, 1.0 / 3.0);
    assert_close(b.total, -(1.0 / 3.0) * 0.125);
    // At 15.8 m: box 1 is 0.3 m behind the front point, alongside (near 1), 0.15 m across
    // (overlap 0.625); box 0 wraps round to 2.2 m ahead, beyond the look-ahead.
    let b = call(with_objects(params(Car::default()), 15.8, [1, 0], -0.1));
    assert_close(b.objects.gap_m, -0.3);
    assert_close(b.objects.lateral_m, 0.15);
    assert_close(b.total, -0.625);
    // On the other side of the centre line the same box is 0.35 m away: overlap ⅛.
    let b = call(with_objects(params(Car::default()), 15.8, [1, 0], 0.1));
    assert_close(b.total, -0.125);
    // objects_distance is a position: read as a distance from the car (2 m, 15.5 m), neither
    // box would ever be near. Right behind box 0 (gap −0.6 m) and 1 m before box 1 nothing
    // counts either way the lane lies.
    let b = call(with_objects(params(Car::default()), 2.6, [0, 1], 0.25));
    assert_eq!((b.total, b.objects.near), (0.0, 0.0));
    // A time trial's lists are empty: nothing is measured.
    let b = call(params(Car::default()));
    assert_eq!((b.total, b.objects.gap_m, b.objects.risk), (0.0, 0.0, 0.0));
}

#[test]
fn the_steering_penalty_relaxes_near_an_object_when_asked() {
    // −0.01·|Δθ| with w_curve 0 (no curve weighting): a 10° change costs 0.1; with box 0
    // ⅓ near, (1 − ⅓) of it.
    let mut d = only(Term::Steering);
    d.steering.curve_weighting = CurveWeightingMode::None;
    let penalty = |d: &Design| {
        let mut engine = RewardEngine::new(d.clone());
        let mut calls = two_steps().into_iter().map(params);
        engine.reward(&with_objects(calls.next().unwrap(), 1.0, [1, 0], -0.1));
        let mut second = with_objects(calls.next().unwrap(), 1.0, [1, 0], -0.1);
        second.steering_angle = 10.0;
        engine.reward(&second).total
    };
    assert_close(penalty(&d), -0.1);
    d.steering.relax_near_objects = true;
    assert_close(penalty(&d), -0.1 * (2.0 / 3.0));
}

#[test]
fn the_aws_object_avoidance_preset_pays_as_the_sample_writes_it() {
    let call = |p: Params| {
        RewardEngine::new(presets::preset("aws-object-avoidance").unwrap())
            .reward(&p)
            .total
    };
    // 0.001 + lane 1 (all wheels on, 0.4 − 0.25 ≥ 0.05 m from the border) + 4·avoid.
    // The car 0.25 m left, 1 m before box 0 (2 m along the track, left): in its lane and
    // 1 m away, but the sample reads objects_distance[0] = 2 m as the gap: avoid 1, 5.001.
    let b = call(with_objects(params(Car::default()), 1.0, [1, 0], 0.25));
    assert_close(b, 5.001);
    // Alongside box 0, a crash a step away: still 5.001.
    assert_close(
        call(with_objects(params(Car::default()), 1.95, [1, 0], 0.25)),
        5.001,
    );
    // Box 0 moved to 0.6 m along the track: the sample's 0.5 ≤ d < 0.8 band (wherever the car
    // is along the track, in box 0's lane): 0.001 + 1 + 4·0.5. On the other side, 5.001.
    let moved = |car_m: f64| {
        let mut p = with_objects(params(Car::default()), 12.0, [1, 0], car_m);
        p.objects_distance[0] = 0.6;
        p
    };
    assert_close(call(moved(0.25)), 3.001);
    assert_close(call(moved(-0.25)), 5.001);
    let mut p = moved(0.25);
    p.objects_distance[0] = 0.35;
    assert_close(call(p.clone()), 1.801);
    p.objects_distance[0] = 0.1;
    assert_close(call(p.clone()), 1.005);
    // A wheel off: lane 0.001.
    p.all_wheels_on_track = false;
    assert_close(call(p), 0.006);
    // A time trial's empty lists: the sample raises an IndexError; the preset pays avoid 1.
    assert_close(call(params(Car::default())), 5.001);
}
