//! The reference lap: pure pursuit on the racing line at the line's speed profile.

use crate::drivers::{PurePursuit, SpeedPlan};
use crate::geom::polyline::Polyline;
use crate::raceline::{self, CarLimits, LineSettings, RacelineError, RacingLine};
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

/// Pure pursuit `lookahead_m` ahead on `line`, commanding its profile at `grip_share` of the
/// grip ([`RacingLine::profile_at_grip`]).
pub fn racing_line_driver(
    line: &RacingLine,
    limits: &CarLimits,
    lookahead_m: f64,
    grip_share: f64,
) -> PurePursuit {
    let mut speed_mps: Vec<f64> = line
        .profile_at_grip(limits, grip_share)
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
