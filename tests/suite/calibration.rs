//! The car model against the real logs: 1-second open-loop predictions of the logged actions
//! from the logged states (`reward-studio calibrate` prints the same numbers).
#![cfg(not(target_arch = "wasm32"))]

use std::path::PathBuf;

use reward_studio::deepracer::simtrace::parse_log;
use reward_studio::sim::calibration::{
    HORIZON_STEPS, Window, error_stats, kinematic_model, prediction_errors, windows_from_log,
};
use reward_studio::sim::car::CarModel;

fn windows(name: &str) -> Vec<Window> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/logs")
        .join(name);
    let text = std::fs::read_to_string(&path).expect("the logs in ../shared/logs");
    windows_from_log(&parse_log(&text).unwrap().rows, HORIZON_STEPS)
}

const EVALUATION: &str = "console-evaluation-simtrace-0-iteration.csv";

#[test]
fn the_fitted_model_predicts_the_evaluation_log() {
    let w = windows(EVALUATION);
    assert_eq!(w.len(), 686);
    let kinematic = error_stats(&prediction_errors(&kinematic_model(), &w));
    let fitted = error_stats(&prediction_errors(&CarModel::default(), &w));
    // Before: the plain kinematic bicycle is 0.64 m off after one second (p95 1.39 m).
    assert!(
        kinematic.mean_m > 0.6 && kinematic.p95_m > 1.3,
        "{kinematic:?}"
    );
    // After: 0.089 m (p95 0.19 m).
    assert!(fitted.mean_m < 0.092 && fitted.p95_m < 0.2, "{fitted:?}");
}

#[test]
fn the_fit_holds_on_logs_it_never_saw() {
    for name in [
        "drfc-training-simtrace-2-iteration.csv",
        "console-training-simtrace-2-iteration.csv",
        "drona-continuous-training-simtrace-0-iteration.csv",
    ] {
        let w = windows(name);
        let kinematic = error_stats(&prediction_errors(&kinematic_model(), &w));
        let fitted = error_stats(&prediction_errors(&CarModel::default(), &w));
        assert!(
            fitted.mean_m < 0.6 * kinematic.mean_m,
            "{name}: {fitted:?} vs {kinematic:?}"
        );
    }
}

#[test]
fn the_defaults_are_a_minimum_of_the_fit() {
    // Moving any fitted constant by ±10 % makes the evaluation-log error worse.
    let w = windows(EVALUATION);
    let mean = |m: &CarModel| error_stats(&prediction_errors(m, &w)).mean_m;
    let best = mean(&CarModel::default());
    type Field = fn(&mut CarModel) -> &mut f64;
    let fields: [(&str, Field); 5] = [
        ("speed_time_constant_secs", |m| {
            &mut m.speed_time_constant_secs
        }),
        ("speed_gain", |m| &mut m.speed_gain),
        ("steering_time_constant_secs", |m| {
            &mut m.steering_time_constant_secs
        }),
        ("understeer_s2_per_m", |m| &mut m.understeer_s2_per_m),
        ("max_lateral_accel_mps2", |m| &mut m.max_lateral_accel_mps2),
    ];
    for (name, field) in fields {
        for factor in [0.9, 1.1] {
            let mut m = CarModel::default();
            *field(&mut m) *= factor;
            assert!(mean(&m) > best, "{name} × {factor}: {} ≤ {best}", mean(&m));
        }
    }
}
