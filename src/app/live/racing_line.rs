//! The racing line the track view draws: computed when the overlay is first shown for a
//! track and an action space's speed range, and kept until either changes.

use crate::app::{DriverKind, State};
use crate::deepracer::action_space::ActionSpace;
use crate::raceline::{self, CarLimits, LineSettings, Plan, RacingLine};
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
    /// For the plots: the line's points sorted along the centre line.
    pub along_centre: Vec<LinePoint>,
}

/// A point of the racing line as the plots show it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinePoint {
    /// Where it projects on the centre line.
    pub along_centre_m: f64,
    pub command_mps: f64,
    pub curvature_per_m: f64,
}

/// Each point of the line as the plots show it: where it projects on the centre line, its
/// speed command, its curvature; sorted by the first.
fn along_centre(track: &Track, plan: &Plan, limits: &CarLimits) -> Vec<LinePoint> {
    let centre = track.centre_line();
    let profile = &plan.line.profile;
    let mut hint = 0;
    let mut rows: Vec<LinePoint> = plan
        .line
        .points_m
        .iter()
        .zip(profile.speed_mps.iter().zip(&profile.curvature_per_m))
        .map(|(p, (v, k))| {
            let projection = centre.project_near(*p, hint);
            hint = projection.segment;
            LinePoint {
                along_centre_m: projection.s_m,
                command_mps: limits.command_for_speed_mps(*v),
                curvature_per_m: *k,
            }
        })
        .collect();
    rows.sort_by(|a, b| a.along_centre_m.total_cmp(&b.along_centre_m));
    rows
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
            let along_centre = plan
                .as_ref()
                .map(|plan| along_centre(track, plan, &limits))
                .unwrap_or_default();
            self.last = Some((
                key,
                LiveRacingLine {
                    plan,
                    compute_ms,
                    along_centre,
                },
            ));
        }
        &self.last.as_ref().expect("just set").1
    }

    /// The last line computed, without computing one.
    pub fn last(&self) -> Option<&LiveRacingLine> {
        self.last.as_ref().map(|(_, line)| line)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plots_get_the_line_sorted_along_the_centre_line_and_the_cache_holds() {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let space = ActionSpace::default();
        let mut cache = RacingLineCache::default();
        let rows = cache.get(&track, &space).along_centre.clone();
        let plan = cache.get(&track, &space).plan.as_ref().unwrap();
        assert_eq!(rows.len(), plan.line.points_m.len());
        assert!(
            rows.windows(2)
                .all(|w| w[0].along_centre_m <= w[1].along_centre_m)
        );
        assert!(
            rows.iter()
                .all(|r| (0.0..=track.length_m()).contains(&r.along_centre_m))
        );
        // Commands: the default action space tops at 1 m/s.
        assert!(
            rows.iter()
                .all(|r| r.command_mps <= 1.0 + 1e-9 && r.command_mps > 0.0)
        );
        let first_ms = cache.get(&track, &space).compute_ms;
        // The same key: kept, not recomputed (the same timing comes back).
        assert_eq!(cache.get(&track, &space).compute_ms, first_ms);
    }
}
