//! The racing line of the track in use: the one the track view draws, the racing-line driver
//! follows and the design's line terms measure against. Computed when first asked for, for the
//! track, the action space's speed range and the design's line settings (margin, method), and
//! kept until one of them changes (the last two kept, so that B's and A's lines do not evict
//! each other).

use std::sync::Arc;

use crate::app::state::{DriverKind, State};
use crate::deepracer::MIN_SPEED_MPS;
use crate::drivers::racing_line::{LineActions, line_action_space};
use crate::raceline::{self, CarLimits, LineMethod, LineSettings, Plan, RacingLine};
use crate::reward::line::LineTable;
use crate::sim::car::CarModel;
use crate::track::Track;

/// What the line was computed for.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key {
    track: u64,
    floor_mps: f64,
    top_mps: f64,
    margin_m: f64,
    method: LineMethod,
}

impl Key {
    fn of(track: &Track, state: &State) -> Self {
        Self {
            track: track.geometry_digest(),
            floor_mps: state.action_space.min_speed_mps(),
            top_mps: state.action_space.max_speed_mps(),
            margin_m: state.design.line.margin_m,
            method: state.design.line.method,
        }
    }

    fn limits(&self) -> CarLimits {
        CarModel::default().limits(self.floor_mps, self.top_mps)
    }
}

/// How many lines are kept.
const KEPT: usize = 2;

/// The line of the track in use, or why none fits; with the milliseconds it took.
pub struct LiveRacingLine {
    pub plan: Result<Plan, String>,
    pub compute_ms: f64,
    /// For the plots: the line's points sorted along the centre line.
    pub along_centre: Vec<LinePoint>,
    /// The line terms' table at a grip share, once asked for.
    table: Option<(f64, Arc<LineTable>)>,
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

/// The lines computed last, the newest first, with their keys.
#[derive(Default)]
pub struct RacingLineCache {
    kept: Vec<(Key, LiveRacingLine)>,
}

impl RacingLineCache {
    /// The line of `track` for `state`'s action-space speed range, the design's line settings
    /// and the calibrated car, computed now unless it is kept.
    pub fn get(&mut self, track: &Track, state: &State) -> &LiveRacingLine {
        self.get_key(track, Key::of(track, state))
    }

    fn get_key(&mut self, track: &Track, key: Key) -> &LiveRacingLine {
        match self.kept.iter().position(|(k, _)| *k == key) {
            Some(at) => {
                let entry = self.kept.remove(at);
                self.kept.insert(0, entry);
            }
            None => {
                let limits = key.limits();
                let settings = LineSettings {
                    margin_m: key.margin_m,
                    method: key.method,
                    ..LineSettings::default()
                };
                let started = web_time::Instant::now();
                let plan = raceline::plan(track, &settings, &limits).map_err(|e| e.to_string());
                let compute_ms = started.elapsed().as_secs_f64() * 1e3;
                let along_centre = plan
                    .as_ref()
                    .map(|plan| along_centre(track, plan, &limits))
                    .unwrap_or_default();
                let line = LiveRacingLine {
                    plan,
                    compute_ms,
                    along_centre,
                    table: None,
                };
                self.kept.insert(0, (key, line));
                self.kept.truncate(KEPT);
            }
        }
        &self.kept[0].1
    }

    /// Whether the line for `track` and `state` is the one asked for last (so that
    /// [`Self::get`] computes nothing).
    pub fn is_current(&self, track: &Track, state: &State) -> bool {
        self.kept
            .first()
            .is_some_and(|(key, _)| *key == Key::of(track, state))
    }

    /// The line asked for last, without computing one.
    pub fn last(&self) -> Option<&LiveRacingLine> {
        self.kept.first().map(|(_, line)| line)
    }

    /// The line for `state`'s racing-line driver, when it is the one driving and a line fits.
    pub fn line_for(&mut self, track: &Track, state: &State) -> Option<&RacingLine> {
        if state.driver.kind != DriverKind::RacingLine {
            return None;
        }
        self.get(track, state)
            .plan
            .as_ref()
            .ok()
            .map(|plan| &plan.line)
    }

    /// The line `state`'s line terms are paid against: [`Self::reward_line`], none when no
    /// line fits (the terms then pay 0, and the export says why).
    pub fn paying_line(&mut self, track: &Track, state: &State) -> Option<Arc<LineTable>> {
        self.reward_line(track, state).ok().flatten()
    }

    /// The line the reward in use pays against: [`Self::paying_line`] for the design, none for
    /// a Python file (it carries its own).
    pub fn line_of_reward(&mut self, track: &Track, state: &State) -> Option<Arc<LineTable>> {
        match state.active_python() {
            Some(_) => None,
            None => self.paying_line(track, state),
        }
    }

    /// The line `state`'s design measures its line terms against (its speeds at the design's
    /// grip share): `Ok(None)` when no line term is on, `Err` when no line fits.
    pub fn reward_line(
        &mut self,
        track: &Track,
        state: &State,
    ) -> Result<Option<Arc<LineTable>>, String> {
        if !state.design.uses_line() {
            return Ok(None);
        }
        let grip_share = state.design.line.grip_share;
        let limits = Key::of(track, state).limits();
        let live = self.get(track, state);
        let line = &live.plan.as_ref().map_err(Clone::clone)?.line;
        let cached = live.table.as_ref().filter(|(grip, _)| *grip == grip_share);
        if let Some((_, table)) = cached {
            return Ok(Some(table.clone()));
        }
        let table = Arc::new(
            LineTable::of_line(line, &limits, grip_share)
                .ok_or("the line's numbers are not finite")?,
        );
        self.kept[0].1.table = Some((grip_share, table.clone()));
        Ok(Some(table))
    }
}

impl RacingLineCache {
    /// Fit an action space to the racing-line driver's lap on `track` (the action-space
    /// panel's fit and report) as `state.action_fit` says: the line for DeepRacer's lowest command up to the settings' top
    /// speed (and the design's line settings), driven at the driver's grip share.
    pub fn fit_actions(&mut self, track: &Track, state: &State) -> Result<LineActions, String> {
        let key = Key {
            floor_mps: MIN_SPEED_MPS,
            top_mps: state.action_fit.top_speed_mps,
            ..Key::of(track, state)
        };
        let limits = key.limits();
        let line = match &self.get_key(track, key).plan {
            Ok(plan) => &plan.line,
            Err(why) => return Err(format!("no racing line to fit: {why}")),
        };
        line_action_space(
            &super::simulator(track, state),
            line,
            &limits,
            state.driver.racing_line_grip_share,
            state.action_fit.fit(),
        )
        .map_err(|e| format!("the fit failed: {e}"))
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
        let state = State::default();
        let mut cache = RacingLineCache::default();
        let rows = cache.get(&track, &state).along_centre.clone();
        let plan = cache.get(&track, &state).plan.as_ref().unwrap();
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
        let first_ms = cache.get(&track, &state).compute_ms;
        // The same key: kept, not recomputed (the same timing comes back).
        assert_eq!(cache.get(&track, &state).compute_ms, first_ms);
        // Another margin is another line; the first is kept beside it.
        let mut wider = state.clone();
        wider.design.line.margin_m = 0.2;
        let wider_ms = cache.get(&track, &wider).compute_ms;
        assert_eq!(cache.get(&track, &state).compute_ms, first_ms);
        assert_eq!(cache.get(&track, &wider).compute_ms, wider_ms);
    }

    #[test]
    fn the_reward_line_is_there_only_for_a_line_design_and_follows_its_grip_share() {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let mut state = State::default();
        let mut cache = RacingLineCache::default();
        assert_eq!(cache.reward_line(&track, &state), Ok(None));
        state.design = crate::reward::presets::preset("raceline").unwrap();
        // Up to 4 m/s, where the grip decides how fast a corner is.
        state.action_space =
            crate::deepracer::action_space::ActionSpace::continuous(0.5, 4.0, 30.0);
        let line = |cache: &mut RacingLineCache, state: &State| {
            cache.reward_line(&track, state).unwrap().unwrap()
        };
        let half = line(&mut cache, &state);
        assert!(Arc::ptr_eq(&half, &line(&mut cache, &state)));
        state.design.line.grip_share = 1.0;
        let full = line(&mut cache, &state);
        assert_eq!(full.len(), half.len());
        // More grip: faster corners, a shorter lap.
        assert!(full.lap_from_rest_secs() < half.lap_from_rest_secs());
        let plan = cache.get(&track, &state).plan.as_ref().unwrap();
        assert_eq!(full.len(), plan.line.points_m.len());
        // No line fits 0.5 m from both borders: why, in words.
        state.design.line.margin_m = 0.5;
        let why = cache.reward_line(&track, &state).unwrap_err();
        assert!(why.contains("too narrow"), "{why}");
    }
}
