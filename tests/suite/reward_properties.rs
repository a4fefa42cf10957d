//! Property tests of the reward engine: random designs within their ranges on random params
//! sequences (ΔL = 0, speed 0, κ = 0, γ = 0, steps restarting, progress wrapping) give finite
//! terms and a finite total within DeepRacer's range.
#![cfg(not(target_arch = "wasm32"))]

use std::sync::Arc;

use glam::DVec2;
use proptest::prelude::*;
use reward_studio::deepracer::params::{BasePose, Params, ParamsBuilder, Progress};
use reward_studio::reward::design::{
    CurveWeightingMode, Design, EpsilonMode, GammaMode, HeadingShape, KNOBS, OffTrackCondition,
    ProgressUnits, SegmentMode, SpeedScale, VelocityShape,
};
use reward_studio::reward::engine::{REWARD_LIMIT, RewardEngine};
use reward_studio::track::catalog;

fn pick<T: Copy>(options: &[T], choice: u8) -> T {
    options[usize::from(choice) % options.len()]
}

/// Every knob at its minimum, its maximum or anywhere between; every mode and switch random.
fn random_design() -> impl Strategy<Value = Design> {
    (
        prop::collection::vec(prop_oneof![Just(0.0), Just(1.0), 0.0f64..=1.0], KNOBS.len()),
        prop::collection::vec(any::<u8>(), 20),
    )
        .prop_map(|(fractions, c)| {
            let mut d = Design::default();
            for (knob, f) in KNOBS.iter().zip(fractions) {
                (knob.set)(&mut d, knob.min + f * (knob.max - knob.min));
            }
            d.progress.enabled = c[0] % 2 == 0;
            d.velocity.enabled = c[1] % 2 == 0;
            d.steering.enabled = c[2] % 2 == 0;
            d.centerline.enabled = c[3] % 2 == 0;
            d.borders.enabled = c[4] % 2 == 0;
            d.heading.enabled = c[5] % 2 == 0;
            d.step_cost.enabled = c[6] % 2 == 0;
            d.zigzag.enabled = c[7] % 2 == 0;
            d.offtrack.enabled = c[8] % 2 == 0;
            d.progress.units = pick(&[ProgressUnits::Percent, ProgressUnits::Metres], c[9]);
            d.progress.epsilon.mode = pick(
                &[
                    EpsilonMode::Zero,
                    EpsilonMode::Fixed,
                    EpsilonMode::Adaptive,
                    EpsilonMode::Decaying,
                    EpsilonMode::Curvature,
                ],
                c[10],
            );
            d.velocity.shape = pick(
                &[VelocityShape::Exponential, VelocityShape::Quadratic],
                c[11],
            );
            d.steering.curve_weighting = pick(
                &[
                    CurveWeightingMode::None,
                    CurveWeightingMode::Linear,
                    CurveWeightingMode::Ratio,
                ],
                c[12],
            );
            d.steering.gamma.mode = pick(
                &[
                    GammaMode::Fixed,
                    GammaMode::AdaptiveTrack,
                    GammaMode::AdaptiveWindow,
                ],
                c[13],
            );
            d.steering.speed_scale = pick(&[SpeedScale::One, SpeedScale::Proportional], c[14]);
            d.segments.mode = pick(
                &[SegmentMode::Off, SegmentMode::Threshold, SegmentMode::Blend],
                c[15],
            );
            d.heading.shape = pick(&[HeadingShape::Cosine, HeadingShape::Threshold], c[16]);
            d.offtrack.condition = pick(
                &[OffTrackCondition::Offtrack, OffTrackCondition::AnyWheelOff],
                c[17],
            );
            d
        })
}

/// One call's change from the previous one.
#[derive(Clone, Debug)]
struct Step {
    /// 0–5: next step; 6: back to 2; 7: same steps again.
    steps_kind: u8,
    /// Whether the car stands still (ΔL = 0).
    still: bool,
    dx_m: f64,
    dy_m: f64,
    /// Added to progress; the result wraps past 100 (capped) and may jump.
    dprogress: f64,
    steering_deg: f64,
    speed_mps: f64,
    next_waypoint: usize,
    offtrack: bool,
    all_wheels: bool,
}

fn random_steps() -> impl Strategy<Value = Vec<Step>> {
    prop::collection::vec(
        (
            0u8..8,
            any::<bool>(),
            -0.3f64..0.3,
            -0.3f64..0.3,
            prop_oneof![Just(0.0), -1.0f64..2.0, -80.0f64..80.0],
            prop_oneof![Just(0.0), -30.0f64..30.0, -300.0f64..300.0],
            prop_oneof![Just(0.0), 0.0f64..5.0],
            0usize..400,
            any::<bool>(),
            any::<bool>(),
        )
            .prop_map(
                |(steps_kind, still, dx_m, dy_m, dprogress, steering_deg, speed_mps, wp, o, a)| {
                    Step {
                        steps_kind,
                        still,
                        dx_m,
                        dy_m,
                        dprogress,
                        steering_deg,
                        speed_mps,
                        next_waypoint: wp,
                        offtrack: o,
                        all_wheels: a,
                    }
                },
            ),
        1..60,
    )
}

/// Waypoint sets: a real track, a straight line (κ = 0 everywhere), and one with repeated
/// points (coincident Menger points).
fn waypoint_sets() -> Vec<Arc<[DVec2]>> {
    let real: Arc<[DVec2]> = catalog::find("reinvent_base")
        .unwrap()
        .load()
        .unwrap()
        .waypoints_m()
        .into();
    let line: Arc<[DVec2]> = (0..30).map(|k| DVec2::new(k as f64 * 0.3, 1.0)).collect();
    let repeated: Arc<[DVec2]> = (0..30)
        .map(|k| DVec2::new((k / 3) as f64, ((k / 3) as f64).sin()))
        .collect();
    vec![real, line, repeated]
}

fn base_params() -> Params {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    ParamsBuilder::new(&track, 0.0).params(&BasePose::spawn(&track, 0.0), 1.0, 0.0, 2.0, None)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_term_and_the_total_stay_finite(
        design in random_design(),
        steps in random_steps(),
        waypoint_set in 0usize..3,
    ) {
        prop_assert_eq!(design.validate(), Ok(()));
        let waypoints = waypoint_sets()[waypoint_set].clone();
        let n = waypoints.len();
        let mut engine = RewardEngine::new(design);
        let mut p = base_params();
        p.waypoints = waypoints;
        let mut progress = 0.0f64;
        for step in &steps {
            p.steps = match step.steps_kind {
                0..=5 => p.steps + 1.0,
                6 => 2.0,
                _ => p.steps,
            };
            if !step.still {
                p.x += step.dx_m;
                p.y += step.dy_m;
            }
            progress += step.dprogress;
            p.progress = if progress >= 100.0 {
                progress = 0.0;
                Progress::Capped
            } else {
                Progress::Percent(progress)
            };
            p.steering_angle = step.steering_deg;
            p.speed = step.speed_mps;
            let next = step.next_waypoint % n;
            p.closest_waypoints = [(next + n - 1) % n, next];
            p.is_offtrack = step.offtrack;
            p.all_wheels_on_track = step.all_wheels && !step.offtrack;
            p.heading = step.steering_deg * 6.0;
            let b = engine.reward(&p);
            prop_assert!(b.total.is_finite() && b.total.abs() <= REWARD_LIMIT, "{b:?}");
            prop_assert!(b.weighted_sum.is_finite(), "{b:?}");
            for term in &b.terms {
                prop_assert!(term.value.is_finite() && term.contribution.is_finite(), "{b:?}");
            }
            for x in [b.delta_distance_m, b.delta_progress, b.delta_steering_deg,
                      b.curvature_per_m, b.epsilon_m, b.gamma, b.curve_weight,
                      b.curve_share, b.heading_error_deg] {
                prop_assert!(x.is_finite(), "{b:?}");
            }
            prop_assert!((0.0..=1.0).contains(&b.curve_weight));
        }
    }
}
