//! The reference lap: pure pursuit on the racing line at the line's speed profile.

use crate::drivers::{PurePursuit, SpeedPlan};
use crate::geom::polyline::Polyline;
use crate::raceline::{self, CarLimits, LineSettings, RacelineError, RacingLine, SpeedProfile};
use crate::sim::Simulator;

/// How far ahead the profile's speed is read, in seconds at the car's speed: about the speed
/// lag's time constant, so that the car brakes before a corner.
pub const PROFILE_PREVIEW_SECS: f64 = 0.3;

/// The driver's look-ahead: shorter than on the centre line, since the line runs a margin
/// from the borders and cutting it runs wide.
pub const DEFAULT_LOOKAHEAD_M: f64 = 0.35;

/// The driver's steering lead (1: none). Pure pursuit on the centre line leads by 1.5; on the
/// racing line's faster, tighter profile that saw-tooths the steering (a mean |Δsteering| of
/// 36° a step over the built-in tracks, against 1.8° with none).
pub const STEERING_LEAD: f64 = 1.0;

/// The share of the car's grip the driver corners at. The line's estimated lap assumes a
/// driver that holds the line exactly; pure pursuit with the car's slow steering
/// (τ ≈ 0.55 s) does not, and at the full profile it leaves the road on most tracks. With
/// the full DeepRacer speed range (0.5–4 m/s) and the defaults here, this share laps 86 of
/// the 91 built-in tracks from the start line (55 %: 85; docs/measurements.md).
pub const DEFAULT_GRIP_SHARE: f64 = 0.5;

/// The car limits of a simulator: its car, with its action space's speed range.
pub fn limits_of(sim: &Simulator<'_>) -> CarLimits {
    sim.model.limits(
        sim.action_space.min_speed_mps(),
        sim.action_space.max_speed_mps(),
    )
}

/// The default racing line of a simulator's track, car and action space.
pub fn line_of(sim: &Simulator<'_>) -> Result<RacingLine, RacelineError> {
    raceline::plan(sim.track, &LineSettings::default(), &limits_of(sim)).map(|plan| plan.line)
}

/// The profile the driver commands: the line's, with corners at `grip_share` of the grip.
pub fn driven_profile(line: &RacingLine, limits: &CarLimits, grip_share: f64) -> SpeedProfile {
    let limits = CarLimits {
        max_lateral_accel_mps2: limits.max_lateral_accel_mps2 * grip_share.clamp(0.05, 1.0),
        ..limits.clone()
    };
    SpeedProfile::of_loop(&line.points_m, &limits)
}

/// Pure pursuit `lookahead_m` ahead on `line`, commanding its [`driven_profile`] (the commands
/// that hold it under `limits`).
pub fn racing_line_driver(
    line: &RacingLine,
    limits: &CarLimits,
    lookahead_m: f64,
    grip_share: f64,
) -> PurePursuit {
    let mut speed_mps: Vec<f64> = driven_profile(line, limits, grip_share)
        .speed_mps
        .iter()
        .map(|v| limits.command_for_speed_mps(*v))
        .collect();
    speed_mps.extend(speed_mps.first().copied());
    let mut driver = PurePursuit::new(
        lookahead_m,
        SpeedPlan::Profile {
            speed_mps,
            preview_secs: PROFILE_PREVIEW_SECS,
        },
    )
    .with_line(Polyline::new(line.closed_points_m()));
    driver.steering_lead = STEERING_LEAD;
    driver
}
