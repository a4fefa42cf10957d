//! The DeepRacer side, as `DEEPRACER.md` specifies it: the `params` dict the simulator builds
//! ([`params`]), action spaces ([`action_space`]), the simtrace log format ([`simtrace`]), and
//! the console's fixed numbers: the step time and the command limits.

pub mod action_fit;
pub mod action_space;
pub mod archive;
pub mod objects;
pub mod params;
pub mod run;
pub mod simtrace;

/// One simulator step: the camera frame rate (15 Hz).
pub const STEP_SECS: f64 = 1.0 / 15.0;
/// Steps per second (what a lap time in seconds is multiplied by for its steps).
pub const STEPS_PER_SEC: f64 = 15.0;

/// DeepRacer's command clip (DEEPRACER.md §5.1).
pub const MAX_STEERING_DEG: f64 = 30.0;
pub const MIN_SPEED_MPS: f64 = 0.1;
pub const MAX_SPEED_MPS: f64 = 4.0;

/// Commands as the simulator applies them: speed clipped to [0.1, 4] m/s, steering to ±30°.
///
/// Non-finite commands are treated as the lowest speed and straight steering.
pub fn clip_command(speed_mps: f64, steering_deg: f64) -> (f64, f64) {
    let speed = if speed_mps.is_finite() {
        speed_mps.clamp(MIN_SPEED_MPS, MAX_SPEED_MPS)
    } else {
        MIN_SPEED_MPS
    };
    (speed, clip_steering_deg(steering_deg))
}

/// The steering half of [`clip_command`].
pub fn clip_steering_deg(steering_deg: f64) -> f64 {
    if steering_deg.is_finite() {
        steering_deg.clamp(-MAX_STEERING_DEG, MAX_STEERING_DEG)
    } else {
        0.0
    }
}
