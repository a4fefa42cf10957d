//! Rebuilding the `params` of every row of a real log from the track and the logged state
//! (DEEPRACER.md §10.2): position, heading, steps, speed, steering and all_wheels_on_track are
//! copied as logged; everything else is recomputed as the simulator computes it.

use std::sync::Arc;

use glam::DVec2;

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::deepracer::clip_steering_deg;
use crate::deepracer::objects::{ObstacleLayout, Scenario, Scene};
use crate::deepracer::params::{BasePose, Params, ParamsBuilder};
use crate::deepracer::simtrace::LogRow;
use crate::reward::RewardFunction;
use crate::sim::car::CarState;
use crate::sim::{Episode, Status, TraceStep};
use crate::track::Track;

/// How far (as a lap fraction) the start moves each episode in training (`CHANGE_START_POSITION`,
/// `round_robin_advance_dist`).
pub const ROUND_ROBIN_ADVANCE: f64 = 0.05;

/// One replayed row.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayedStep {
    /// Index into the log's rows.
    pub row: usize,
    pub params: Params,
    /// The episode's start s0 (lap fraction) the replay inferred.
    pub start_fraction: f64,
}

/// The starts a worker goes through: s0_0 = 0, s0_{k+1} = (s0_k + 0.05) mod 1, accumulated (not
/// multiplied) to stay bit-exact with the simulator.
pub fn round_robin_starts(count: usize) -> Vec<f64> {
    let mut starts = Vec::with_capacity(count);
    let mut s0 = 0.0f64;
    for _ in 0..count {
        starts.push(s0);
        s0 = (s0 + ROUND_ROBIN_ADVANCE) % 1.0;
    }
    starts
}

/// Replay every row of `rows` (in order; an episode is a run of rows with the same episode
/// number). Each episode's start is inferred from its first row: the logged progress there is
/// 100·(nd − s0), so s0 = nd − progress/100, snapped to the round-robin start it matches
/// (training) or to 0 (evaluation).
pub fn replay(track: &Track, rows: &[LogRow]) -> Vec<ReplayedStep> {
    let max_episode = rows.iter().map(|r| r.episode.max(0)).max().unwrap_or(0) as usize;
    replay_with_starts(track, rows, &round_robin_starts(max_episode + 2))
}

/// [`replay`] with the round-robin starts given (`round_robin_starts` of at least the largest
/// episode number + 1): a caller replaying a long run an episode at a time makes them once.
pub fn replay_with_starts(track: &Track, rows: &[LogRow], starts: &[f64]) -> Vec<ReplayedStep> {
    replay_in(track, rows, starts, None)
}

/// The boxes a replay can put back where the run had them: a fixed layout only. The logs do
/// not hold the objects' poses, an evenly spaced layout drifts with the simulator's count of
/// resets (OBJECTS.md §4.5), a random one is drawn anew every episode, and bots move; `Err`
/// says which of these it is. `Ok(None)`: nothing was on the track.
pub fn replay_scene(track: &Track, scenario: &Scenario) -> Result<Option<Arc<Scene>>, String> {
    if let Some(bots) = &scenario.bots {
        return Err(format!(
            "its {} bot car(s) moved, and the logs do not hold their poses",
            bots.count
        ));
    }
    let Some(obstacles) = &scenario.obstacles else {
        return Ok(None);
    };
    match obstacles.layout {
        ObstacleLayout::Fixed { .. } => Ok(Some(Arc::new(obstacles.scene(track, 0)))),
        ObstacleLayout::Even => Err(
            "its evenly spaced boxes drift towards the start line with every reset the \
             simulator made, which the logs do not count"
                .to_owned(),
        ),
        ObstacleLayout::Random => {
            Err("its random boxes moved every episode, and the logs do not say where".to_owned())
        }
    }
}

/// [`replay_with_starts`] with `scene`'s objects on the track: every row's object keys then
/// describe them, and `is_crashed` is true on a row the log says crashed.
pub fn replay_in(
    track: &Track,
    rows: &[LogRow],
    starts: &[f64],
    scene: Option<&Arc<Scene>>,
) -> Vec<ReplayedStep> {
    let mut out = Vec::with_capacity(rows.len());
    for range in crate::deepracer::simtrace::episode_ranges(rows) {
        let (i, end) = (range.start, range.end);
        let first = &rows[i];
        let start_fraction = infer_start(track, first, starts);
        let mut builder = ParamsBuilder::new(track, start_fraction).with_scene(scene.cloned());
        for (k, row) in rows[i..end].iter().enumerate() {
            let mut params = builder.params_at_front_point(
                DVec2::new(row.x_m, row.y_m),
                row.yaw_deg,
                row.speed_mps,
                row.steering_deg,
                row.steps,
                row.all_wheels_on_track,
                row.status == "off_track",
            );
            params.is_crashed = row.status == "crashed";
            out.push(ReplayedStep {
                row: i + k,
                params,
                start_fraction,
            });
        }
    }
    out
}

fn infer_start(track: &Track, first: &LogRow, starts: &[f64]) -> f64 {
    let nd = track
        .centre_line()
        .project(DVec2::new(first.x_m, first.y_m))
        .s_m
        / track.length_m();
    let estimate = (nd - first.progress / 100.0).rem_euclid(1.0);
    let lap_distance = |a: f64, b: f64| {
        let d = (a - b).rem_euclid(1.0);
        d.min(1.0 - d)
    };
    // The episode's own round-robin start first, then any start of the schedule (evaluation
    // always starts at 0), then the estimate itself.
    let own = usize::try_from(first.episode)
        .ok()
        .and_then(|e| starts.get(e))
        .copied();
    const TOLERANCE: f64 = 1e-3;
    if let Some(s0) = own.filter(|s0| lap_distance(*s0, estimate) < TOLERANCE) {
        return s0;
    }
    starts
        .iter()
        .copied()
        .min_by(|a, b| lap_distance(*a, estimate).total_cmp(&lap_distance(*b, estimate)))
        .filter(|s0| lap_distance(*s0, estimate) < TOLERANCE)
        .unwrap_or(estimate)
}

/// A log as episodes, the way the simulator reports its own: every row's logged pose and
/// action, the params rebuilt ([`replay`]), and `reward`'s answer on every row the simulator
/// called the reward function on (not PREPARE or pause rows). One reward function for the whole
/// log: one worker process. A failed call ends the replay at its row ([`Status::RewardError`]). The car's speed is measured from the logged motion; an unknown status reads
/// as in progress (legacy logs have none), the last row of an episode as its end.
///
/// ```
/// # let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"),
/// #     "/../shared/logs/console-evaluation-simtrace-0-iteration.csv")).unwrap();
/// use reward_studio::{deepracer::simtrace::parse_log, sim::replay::replay_episodes, track::catalog};
/// use reward_studio::reward::{RewardEngine, presets};
/// let track = catalog::find("reinvent_base").unwrap().load().unwrap();
/// let log = parse_log(&text).unwrap();
/// let mut engine = RewardEngine::new(presets::preset("centerline").unwrap());
/// let episodes = replay_episodes(&track, &log.rows, &mut engine);
/// assert_eq!(episodes.len(), 3); // three evaluation laps
/// assert!(episodes.iter().all(|e| e.lap_time_secs().is_some()));
/// ```
pub fn replay_episodes(
    track: &Track,
    rows: &[LogRow],
    reward: &mut dyn RewardFunction,
) -> Vec<Episode> {
    replay_episodes_in(track, rows, reward, None)
}

/// [`replay_episodes`] with `scene`'s objects on the track ([`replay_in`]).
pub fn replay_episodes_in(
    track: &Track,
    rows: &[LogRow],
    reward: &mut dyn RewardFunction,
    scene: Option<&Arc<Scene>>,
) -> Vec<Episode> {
    let max_episode = rows.iter().map(|r| r.episode.max(0)).max().unwrap_or(0) as usize;
    let replayed = replay_in(track, rows, &round_robin_starts(max_episode + 2), scene);
    let mut episodes: Vec<Episode> = Vec::new();
    for (k, step) in replayed.iter().enumerate() {
        let row = &rows[step.row];
        let first_of_episode = k == 0 || rows[replayed[k - 1].row].episode != row.episode;
        if first_of_episode {
            episodes.push(Episode {
                start_fraction: step.start_fraction,
                steps: Vec::new(),
                status: Status::InProgress,
                failure: None,
            });
        }
        let episode = episodes.last_mut().expect("pushed above");
        let previous = episode.steps.last();
        let pose =
            BasePose::from_front_point(DVec2::new(row.x_m, row.y_m), row.yaw_deg.to_radians());
        let (speed_mps, time_secs) = match previous {
            Some(p) => {
                let dt = row.tstamp_secs - rows[replayed[k - 1].row].tstamp_secs;
                let dt = if dt > 0.0 && dt < 1.0 { dt } else { STEP_SECS };
                let moved = pose.position_m.distance(p.car.pose.position_m);
                (moved / dt, p.time_secs + dt)
            }
            None => (0.0, 0.0),
        };
        let mut status = Status::from_log(&row.status).unwrap_or(Status::InProgress);
        let (breakdown, failure) = if row.is_prepare_or_pause() {
            (None, None)
        } else {
            match reward.call(&step.params) {
                Ok(breakdown) => (Some(breakdown), None),
                Err(failure) => {
                    status = Status::RewardError;
                    (None, Some(failure.at_call(&step.params)))
                }
            }
        };
        episode.steps.push(TraceStep {
            car: CarState {
                pose,
                speed_mps,
                steering_rad: clip_steering_deg(row.steering_deg).to_radians(),
            },
            action: Action {
                steering_angle_deg: row.steering_deg,
                speed_mps: row.speed_mps,
            },
            params: step.params.clone(),
            reward: breakdown,
            status,
            time_secs,
            scene: scene.cloned(),
        });
        episode.status = status;
        if failure.is_some() {
            // The run stops here, as the job would: the rows after it are not replayed.
            episode.failure = failure;
            break;
        }
    }
    episodes
}
