//! Fitting the car model to a real log: from each logged state, replay the logged actions
//! open loop for one second and compare where the model ends with where the car really was.
//!
//! Timing (DEEPRACER.md §5.1): row k's pose is read at the end of the previous action's
//! interval; action a_k then acts from `tstamp[k−1]` to `tstamp[k]`, and row k+1 shows the
//! result. A window from row i over H steps therefore applies a_i … a_{i+H−1}, each for its
//! logged interval, and is compared with row i+H. The start speed is measured from the rear
//! axle's motion between rows i−1 and i; the start wheel angle is the model's own steering
//! response to the episode's earlier commands.
//!
//! The fit is a Nelder–Mead search (deterministic) of the mean 1-s position error over the
//! speed lag, speed gain, steering lag, understeer gradient and grip limit.

use glam::DVec2;

use crate::deepracer::params::BasePose;
use crate::deepracer::simtrace::LogRow;
use crate::sim::car::{CarModel, CarState, REAR_AXLE_IN_CAR_M};

/// One second of driving at 15 Hz.
pub const HORIZON_STEPS: usize = 15;

/// A logged interval's length outside this range (pauses, resets) is not physics.
const DT_RANGE_SECS: (f64, f64) = (0.02, 0.2);

/// One open-loop prediction to check.
#[derive(Clone, Debug)]
pub struct Window {
    /// Earlier commands of the episode, with their intervals (for the start wheel angle).
    pub history: Vec<(f64, f64)>,
    pub start_pose: BasePose,
    pub start_speed_mps: f64,
    /// (speed command, steering command in degrees, interval in seconds).
    pub actions: Vec<(f64, f64, f64)>,
    /// The logged front point after the window.
    pub target_front_m: DVec2,
}

fn rear_axle_m(pose: &BasePose) -> DVec2 {
    pose.world_from_car(DVec2::new(REAR_AXLE_IN_CAR_M, 0.0))
}

fn pose_of(row: &LogRow) -> BasePose {
    BasePose::from_front_point(DVec2::new(row.x_m, row.y_m), row.yaw_deg.to_radians())
}

/// Every window of `horizon` steps inside one episode whose intervals are all plain physics
/// steps (no pause, reset or terminal row inside).
pub fn windows_from_log(rows: &[LogRow], horizon: usize) -> Vec<Window> {
    crate::deepracer::simtrace::episode_ranges(rows)
        .into_iter()
        .flat_map(|range| episode_windows(&rows[range], horizon))
        .collect()
}

fn episode_windows(rows: &[LogRow], horizon: usize) -> Vec<Window> {
    let dt = |k: usize| rows[k].tstamp_secs - rows[k - 1].tstamp_secs;
    let plain = |k: usize| {
        let d = dt(k);
        (DT_RANGE_SECS.0..=DT_RANGE_SECS.1).contains(&d)
            && rows[k].status != "pause"
            && rows[k].pause_duration_secs == 0.0
    };
    let mut out = Vec::new();
    for i in 2..rows.len().saturating_sub(horizon) {
        if rows[i].is_prepare_or_pause() || !(i - 1..i + horizon).all(plain) {
            continue;
        }
        let previous = pose_of(&rows[i - 1]);
        let start_pose = pose_of(&rows[i]);
        let start_speed_mps = rear_axle_m(&start_pose).distance(rear_axle_m(&previous)) / dt(i - 1);
        // Commands the car has already responded to: the moving steps before i (PREPARE sends
        // zeros, so rows with steps ≤ 1 count as straight).
        let history = (1..i)
            .map(|k| {
                let steering = if rows[k].steps <= 1.0 {
                    0.0
                } else {
                    rows[k].steering_deg
                };
                (steering, dt(k).clamp(DT_RANGE_SECS.0, DT_RANGE_SECS.1))
            })
            .collect();
        let actions = (i..i + horizon)
            .map(|k| (rows[k].speed_mps, rows[k].steering_deg, dt(k + 1)))
            .collect();
        let target = &rows[i + horizon];
        out.push(Window {
            history,
            start_pose,
            start_speed_mps,
            actions,
            target_front_m: DVec2::new(target.x_m, target.y_m),
        });
    }
    out
}

/// The model's position error (m) at the end of each window.
pub fn prediction_errors(model: &CarModel, windows: &[Window]) -> Vec<f64> {
    windows
        .iter()
        .map(|w| {
            let steering_rad = w.history.iter().fold(0.0, |delta, &(command_deg, dt)| {
                model.steering_response(delta, command_deg, dt)
            });
            let mut car = CarState {
                pose: w.start_pose,
                speed_mps: w.start_speed_mps,
                steering_rad,
            };
            for &(speed, steering, dt) in &w.actions {
                car = model.step(&car, speed, steering, dt);
            }
            car.pose.front_point_m().distance(w.target_front_m)
        })
        .collect()
}

/// Mean and 95th percentile of the errors.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    pub windows: usize,
    pub mean_m: f64,
    pub p95_m: f64,
}

pub fn error_stats(errors: &[f64]) -> ErrorStats {
    let mut sorted: Vec<f64> = errors.iter().copied().filter(|e| e.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return ErrorStats {
            windows: 0,
            mean_m: f64::NAN,
            p95_m: f64::NAN,
        };
    }
    let rank = (0.95 * (n - 1) as f64).round() as usize;
    ErrorStats {
        windows: n,
        mean_m: sorted.iter().sum::<f64>() / n as f64,
        p95_m: sorted[rank],
    }
}

/// The plain kinematic bicycle: no lags, no understeer, no grip limit, the command's speed.
pub fn kinematic_model() -> CarModel {
    CarModel {
        speed_time_constant_secs: 1e-6,
        speed_gain: 1.0,
        steering_time_constant_secs: 1e-6,
        understeer_s2_per_m: 0.0,
        max_lateral_accel_mps2: 1e6,
        max_yaw_rate_radps: 1e6,
        ..CarModel::default()
    }
}

/// Where the fit starts: DEEPRACER.md §9's suggested model (τ_v 0.2 s, τ_δ 0.1 s, no
/// understeer) with a loose grip limit (4 m/s²) and no yaw-rate limit. (Started with a yaw-rate
/// limit of 2 rad/s, the search ends in a worse minimum: 0.105 m with ω_max ≈ 1.19 rad/s.)
pub fn fit_start() -> CarModel {
    CarModel {
        speed_time_constant_secs: 0.2,
        speed_gain: 1.0,
        steering_time_constant_secs: 0.1,
        understeer_s2_per_m: 0.0,
        max_lateral_accel_mps2: 4.0,
        max_yaw_rate_radps: 100.0,
        ..CarModel::default()
    }
}

/// The six fitted constants as an unconstrained vector (logs of the positive ones).
fn to_vector(m: &CarModel) -> [f64; 6] {
    [
        m.speed_time_constant_secs.ln(),
        m.speed_gain,
        m.steering_time_constant_secs.ln(),
        m.understeer_s2_per_m,
        m.max_lateral_accel_mps2.ln(),
        m.max_yaw_rate_radps.ln(),
    ]
}

fn from_vector(x: &[f64; 6], base: &CarModel) -> CarModel {
    CarModel {
        speed_time_constant_secs: x[0].exp().clamp(1e-3, 5.0),
        speed_gain: x[1].clamp(0.5, 2.0),
        steering_time_constant_secs: x[2].exp().clamp(1e-3, 5.0),
        understeer_s2_per_m: x[3].clamp(0.0, 5.0),
        max_lateral_accel_mps2: x[4].exp().clamp(0.1, 100.0),
        max_yaw_rate_radps: x[5].exp().clamp(0.1, 100.0),
        ..base.clone()
    }
}

/// The result of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub model: CarModel,
    pub before: ErrorStats,
    pub after: ErrorStats,
    pub evaluations: usize,
}

/// Fit the model to the windows, starting from `start`; `before` is the plain kinematic model.
pub fn fit(windows: &[Window], start: &CarModel, max_evaluations: usize) -> Fit {
    let objective = |x: &[f64; 6]| {
        let errors = prediction_errors(&from_vector(x, start), windows);
        let stats = error_stats(&errors);
        if stats.mean_m.is_finite() {
            stats.mean_m
        } else {
            f64::INFINITY
        }
    };
    let (best, evaluations) = nelder_mead(objective, to_vector(start), 0.2, max_evaluations);
    let model = from_vector(&best, start);
    Fit {
        before: error_stats(&prediction_errors(&kinematic_model(), windows)),
        after: error_stats(&prediction_errors(&model, windows)),
        model,
        evaluations,
    }
}

/// Minimise `f` from `x0` (initial simplex steps of `step`); returns the best point and the
/// number of evaluations.
fn nelder_mead<const N: usize>(
    f: impl Fn(&[f64; N]) -> f64,
    x0: [f64; N],
    step: f64,
    max_evaluations: usize,
) -> ([f64; N], usize) {
    let mut simplex: Vec<([f64; N], f64)> = Vec::with_capacity(N + 1);
    simplex.push((x0, f(&x0)));
    for i in 0..N {
        let mut x = x0;
        x[i] += step;
        simplex.push((x, f(&x)));
    }
    let mut evaluations = N + 1;
    let combine = |a: &[f64; N], b: &[f64; N], t: f64| -> [f64; N] {
        std::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
    };
    while evaluations < max_evaluations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0].1, simplex[N].1);
        if (worst - best).abs() <= 1e-9 * best.abs().max(1e-12) {
            break;
        }
        let centroid: [f64; N] =
            std::array::from_fn(|i| simplex[..N].iter().map(|(x, _)| x[i]).sum::<f64>() / N as f64);
        let worst_x = simplex[N].0;
        let reflected = combine(&centroid, &worst_x, -1.0);
        let fr = f(&reflected);
        evaluations += 1;
        if fr < simplex[0].1 {
            let expanded = combine(&centroid, &worst_x, -2.0);
            let fe = f(&expanded);
            evaluations += 1;
            simplex[N] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < simplex[N - 1].1 {
            simplex[N] = (reflected, fr);
        } else {
            let contracted = combine(&centroid, &worst_x, 0.5);
            let fc = f(&contracted);
            evaluations += 1;
            if fc < simplex[N].1 {
                simplex[N] = (contracted, fc);
            } else {
                let best_x = simplex[0].0;
                for entry in simplex.iter_mut().skip(1) {
                    let x = combine(&best_x, &entry.0, 0.5);
                    *entry = (x, f(&x));
                    evaluations += 1;
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    (simplex[0].0, evaluations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum() {
        let (x, _) = nelder_mead(
            |x: &[f64; 2]| (x[0] - 1.0).powi(2) + 10.0 * (x[1] + 2.0).powi(2),
            [0.0, 0.0],
            0.5,
            500,
        );
        assert!(
            (x[0] - 1.0).abs() < 1e-3 && (x[1] + 2.0).abs() < 1e-3,
            "{x:?}"
        );
    }

    #[test]
    fn stats_mean_and_p95() {
        let errors: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = error_stats(&errors);
        assert_eq!(s.mean_m, 50.5);
        assert_eq!(s.p95_m, 95.0);
    }
}
