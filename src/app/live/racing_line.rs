//! The racing line the track view draws: computed when the overlay is first shown for a
//! track and an action space's speed range, and kept until either changes.

use crate::app::{DriverKind, State};
use crate::deepracer::action_space::ActionSpace;
use crate::raceline::{self, LineSettings, Plan, RacingLine};
use crate::sim::car::CarModel;
use crate::track::Track;

/// What the line was computed for.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key {
    track: u64,
    floor_mps: f64,
    top_mps: f64,
}

/// The line of the track in use, or why none fits; with the milliseconds it took.
pub struct LiveRacingLine {
    pub plan: Result<Plan, String>,
    pub compute_ms: f64,
}

/// The last line computed and its key.
#[derive(Default)]
pub struct RacingLineCache {
    last: Option<(Key, LiveRacingLine)>,
}

impl RacingLineCache {
    /// The line of `track` for `action_space`'s speed range and the calibrated car, computed
    /// now unless it is the one kept.
    pub fn get(&mut self, track: &Track, action_space: &ActionSpace) -> &LiveRacingLine {
        let key = Key {
            track: track.geometry_digest(),
            floor_mps: action_space.min_speed_mps(),
            top_mps: action_space.max_speed_mps(),
        };
        if self.last.as_ref().is_none_or(|(k, _)| *k != key) {
            let limits = CarModel::default().limits(key.floor_mps, key.top_mps);
            let started = web_time::Instant::now();
            let plan =
                raceline::plan(track, &LineSettings::default(), &limits).map_err(|e| e.to_string());
            let compute_ms = started.elapsed().as_secs_f64() * 1e3;
            self.last = Some((key, LiveRacingLine { plan, compute_ms }));
        }
        &self.last.as_ref().expect("just set").1
    }

    /// The line for `state`'s racing-line driver, when it is the one driving and a line fits.
    pub fn line_for(&mut self, track: &Track, state: &State) -> Option<&RacingLine> {
        if state.driver.kind != DriverKind::RacingLine {
            return None;
        }
        self.get(track, &state.action_space)
            .plan
            .as_ref()
            .ok()
            .map(|plan| &plan.line)
    }
}
