//! The reference lap: pure pursuit on the racing line at the line's speed profile, and the
//! action space fitted to the commands it sends.

use crate::deepracer::MAX_STEERING_DEG;
use crate::deepracer::action_fit::{self, Coverage, FitError};
use crate::deepracer::action_space::{Action, ActionSpace};
use crate::drivers::pure_pursuit::profile_commands;
use crate::drivers::{PurePursuit, SpeedPlan};
use crate::geom::polyline::Polyline;
use crate::raceline::{self, CarLimits, LineSettings, RacelineError, RacingLine};
use crate::reward::host::Recorder;
use crate::sim::{EpisodeSummary, Simulator};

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

/// `line` when given (callers that run many episodes find it once), else the default line of
/// `sim` ([`line_of`]); `None` where no line fits.
pub fn given_or_own<'a>(
    sim: &Simulator<'_>,
    line: Option<&'a RacingLine>,
) -> Option<std::borrow::Cow<'a, RacingLine>> {
    match line {
        Some(line) => Some(std::borrow::Cow::Borrowed(line)),
        None => line_of(sim).ok().map(std::borrow::Cow::Owned),
    }
}

/// Pure pursuit `lookahead_m` ahead on `line`, commanding its profile at `grip_share` of the
/// grip ([`RacingLine::profile_at_grip`]). It yields to boxes
/// ([`PurePursuit::avoid_objects`]).
pub fn racing_line_driver(
    line: &RacingLine,
    limits: &CarLimits,
    lookahead_m: f64,
    grip_share: f64,
) -> PurePursuit {
    let at_grip = limits.at_grip_share(grip_share);
    let closed = line.closed_points_m();
    // A line has at least three points (the planner's corridor has many more).
    let speed_mps = profile_commands(&closed, &at_grip).unwrap_or_default();
    let mut driver = PurePursuit::new(
        lookahead_m,
        SpeedPlan::Profile {
            speed_mps,
            preview_secs: PROFILE_PREVIEW_SECS,
        },
    )
    .with_line(Polyline::new(closed));
    driver.steering_lead = STEERING_LEAD;
    // Round boxes it yields, at a profile of its own under the same limits.
    driver.profile_limits = Some(at_grip);
    driver
}

/// How an action space is fitted to the racing line's commands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionFit {
    /// N discrete actions ([`action_fit::discrete_fit`]).
    Discrete { count: usize },
    /// The continuous ranges holding every command ([`action_fit::continuous_fit`]).
    Continuous,
}

impl ActionFit {
    /// Continuous ranges, or `count` discrete actions.
    pub fn new(continuous: bool, count: usize) -> Self {
        if continuous {
            Self::Continuous
        } else {
            Self::Discrete { count }
        }
    }
}

/// An action space fitted to the commands the racing-line driver sends over a lap, and what
/// it does to that driver's lap.
#[derive(Clone, Debug, PartialEq)]
pub struct LineActions {
    pub space: ActionSpace,
    /// The commands of the lap the space was fitted to (one per step).
    pub commands: Vec<Action>,
    /// How the space covers them.
    pub coverage: Coverage,
    /// How many of them each discrete action is the nearest to (empty for continuous).
    pub usage: Vec<usize>,
    /// The lap the commands came from: the driver free to command any speed of the car's
    /// range and any steering.
    pub free_lap: EpisodeSummary,
    /// The same driver with its commands snapped to the space (the drive check).
    pub fitted_lap: EpisodeSummary,
}

/// Fit an action space to the racing-line driver's commands: drive `line` once with the
/// speeds of `limits` free (a continuous space over the limits' command range, ±30°), fit
/// `fit` to the commands it sent, and drive it again within the fitted space. `sim` gives
/// the track, the car and the start; its action space is not used.
pub fn line_action_space(
    sim: &Simulator<'_>,
    line: &RacingLine,
    limits: &CarLimits,
    grip_share: f64,
    fit: ActionFit,
) -> Result<LineActions, FitError> {
    let lap = |space: ActionSpace| {
        let mut sim = sim.clone();
        sim.action_space = space;
        let mut driver = racing_line_driver(line, limits, DEFAULT_LOOKAHEAD_M, grip_share);
        // No reward steers this driver; a recorder answers the calls.
        sim.run_episode(&mut driver, &mut Recorder::default(), 0.0)
    };
    // The command range back from the limits' speeds (rounded: it was a command once).
    let command = |speed_mps: f64| (limits.command_for_speed_mps(speed_mps) * 1e6).round() / 1e6;
    let free = ActionSpace::continuous(
        command(limits.floor_speed_mps),
        command(limits.top_speed_mps),
        MAX_STEERING_DEG,
    );
    let free_lap = lap(free);
    let commands: Vec<Action> = free_lap.steps.iter().map(|s| s.action).collect();
    let space = match fit {
        ActionFit::Discrete { count } => action_fit::discrete_fit(&commands, count)?,
        ActionFit::Continuous => action_fit::continuous_fit(&commands)?,
    };
    let fitted_lap = lap(space.clone()).summary();
    Ok(LineActions {
        coverage: action_fit::coverage(&space, &commands),
        usage: action_fit::usage(&space, &commands),
        space,
        commands,
        free_lap: free_lap.summary(),
        fitted_lap,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Status;
    use crate::track::catalog;

    #[test]
    fn an_action_space_fitted_to_the_line_covers_its_commands_and_laps() {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let mut sim = Simulator::new(&track);
        sim.action_space = ActionSpace::continuous(0.5, 4.0, 30.0);
        let limits = limits_of(&sim);
        let line = line_of(&sim).unwrap();
        let fit = |fit| {
            line_action_space(&sim, &line, &limits, raceline::DEFAULT_GRIP_SHARE, fit).unwrap()
        };
        let nine = fit(ActionFit::Discrete { count: 9 });
        let ActionSpace::Discrete { actions } = &nine.space else {
            panic!("{:?}", nine.space)
        };
        assert_eq!(actions.len(), 9);
        assert_eq!(nine.space.validate(), Ok(()));
        assert_eq!(nine.free_lap.status, Status::LapComplete);
        assert_eq!(nine.coverage.commands, nine.free_lap.steps);
        // The top speed straight ahead and the tightest turn each way are actions.
        let round = |a: &Action| Action {
            steering_angle_deg: (a.steering_angle_deg * 10.0).round() / 10.0,
            speed_mps: (a.speed_mps * 100.0).round() / 100.0,
        };
        let top = nine
            .commands
            .iter()
            .map(|c| c.speed_mps)
            .fold(0.0, f64::max);
        assert!(actions.contains(&round(&Action {
            steering_angle_deg: 0.0,
            speed_mps: top
        })));
        let by_steering =
            |a: &&Action, b: &&Action| a.steering_angle_deg.total_cmp(&b.steering_angle_deg);
        let left = nine.commands.iter().max_by(by_steering).unwrap();
        let right = nine.commands.iter().min_by(by_steering).unwrap();
        assert!(left.steering_angle_deg > 10.0 && right.steering_angle_deg < -10.0);
        assert!(actions.contains(&round(left)) && actions.contains(&round(right)));
        // Nine actions still lap, within 5 % of the free lap (measured: 166 steps against
        // 162); the coverage is partial (the commands spread over a continuum).
        assert_eq!(nine.fitted_lap.status, Status::LapComplete);
        assert!((nine.fitted_lap.steps as f64) < 1.05 * nine.free_lap.steps as f64);
        assert!((0.2..0.9).contains(&nine.coverage.share()));
        // More actions cover more.
        let twenty_one = fit(ActionFit::Discrete { count: 21 });
        assert!(twenty_one.coverage.share() > nine.coverage.share());
        // The continuous fit holds every command: the ranges are the commands' extremes,
        // rounded out, and the lap is the free lap.
        let continuous = fit(ActionFit::Continuous);
        assert_eq!(continuous.coverage.covered, continuous.coverage.commands);
        let ActionSpace::Continuous {
            speed_mps,
            steering_angle_deg,
        } = continuous.space
        else {
            panic!()
        };
        assert_eq!(steering_angle_deg.low, right.steering_angle_deg.floor());
        assert_eq!(steering_angle_deg.high, left.steering_angle_deg.ceil());
        assert!(speed_mps.high >= top && speed_mps.high < top + 0.1);
        assert_eq!(continuous.fitted_lap, continuous.free_lap);
    }
}
