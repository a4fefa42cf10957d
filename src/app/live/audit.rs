//! The reward audit while its window or the landscape layer is shown: the battery driven once
//! per track, action space and race, paid by the reward in use (at once for a design, by the
//! batch through the file's host for a Python reward, a few frames later in the browser); the
//! landscape over the track at the chosen speed and heading; the steering × speed grid at the
//! hovered spot.
//!
//! Each of the three is a job with a key: when what it was computed for changes, the next
//! frame starts it again (the one under way is dropped), so a slider drag re-pays the battery
//! from the kept trajectories, and a design's answers come in the same frame.

use std::sync::Arc;

use crate::analysis::audit::{self, Audit, AuditSettings, Battery};
use crate::analysis::landscape::{self, ActionGrid, LandscapeGrid, LandscapeSettings, Probe};
use crate::app::state::State;
use crate::deepracer::action_space::ActionSpace;
use crate::deepracer::objects::Race;
use crate::deepracer::params::Params;
use crate::raceline::RacingLine;
use crate::reward::host::{Calls, RewardHost, RunId, Ticket};
use crate::reward::line::LineTable;
use crate::reward::{Breakdown, RewardFailure, RewardSource};
use crate::sim::Episode;
use crate::track::Track;

/// The track, its direction, the action space and the race: what every probe and behaviour
/// is driven on.
#[derive(Clone, Debug, PartialEq)]
struct SceneKey {
    geometry: u64,
    reverse: bool,
    action_space: ActionSpace,
    race: Race,
}

/// What the battery's trajectories depend on: the scene and the racing line (its lap time and
/// length, bit for bit; none without a line).
#[derive(Clone, Debug, PartialEq)]
struct DriveKey {
    scene: SceneKey,
    line: Option<(u64, u64)>,
}

/// What a job was computed for: its inputs, the reward, and the job's own settings.
#[derive(Clone, Debug, PartialEq)]
struct PaidKey<K> {
    inputs: K,
    reward: RewardSource,
}

/// A job with the key it was started for.
type Keyed<K, T> = Option<(PaidKey<K>, Job<T>)>;

/// True when `slot` holds no job for `key`.
fn stale<K: PartialEq, T>(slot: &Keyed<K, T>, key: &PaidKey<K>) -> bool {
    slot.as_ref().is_none_or(|(k, _)| k != key)
}

/// Calls sent to a host, waiting for the answer.
struct HostJob {
    host: Box<dyn RewardHost>,
    runs: Vec<RunId>,
    ticket: Ticket,
    started: web_time::Instant,
}

impl HostJob {
    /// Each list of calls in a run of its own.
    fn start(
        mut host: Box<dyn RewardHost>,
        calls: Vec<Vec<Params>>,
        started: web_time::Instant,
    ) -> Self {
        let runs: Vec<RunId> = calls.iter().map(|_| host.open_run()).collect();
        let batch = runs
            .iter()
            .zip(calls)
            .map(|(run, params)| Calls { run: *run, params })
            .collect();
        let ticket = host.submit(batch);
        Self {
            host,
            runs,
            ticket,
            started,
        }
    }

    fn poll(&mut self) -> Option<Result<Vec<Vec<Breakdown>>, RewardFailure>> {
        let scored = self.host.poll(self.ticket)?;
        for run in self.runs.drain(..) {
            self.host.close_run(run);
        }
        Some(scored.into_result())
    }
}

/// A job's answer, or the job under way.
enum Job<T> {
    Waiting(HostJob, Box<dyn FnOnce(Vec<Vec<Breakdown>>) -> T>),
    Done(Result<T, RewardFailure>, f64),
}

impl<T> Job<T> {
    fn advance(&mut self) -> bool {
        let Job::Waiting(job, _) = self else {
            return false;
        };
        let Some(answer) = job.poll() else {
            return true;
        };
        let ms = job.started.elapsed().as_secs_f64() * 1e3;
        let Job::Waiting(_, finish) = std::mem::replace(self, Job::Done(Err(no_answer()), ms))
        else {
            return false;
        };
        *self = Job::Done(answer.map(finish), ms);
        false
    }

    fn done(&self) -> Option<&Result<T, RewardFailure>> {
        match self {
            Job::Done(result, _) => Some(result),
            Job::Waiting(..) => None,
        }
    }
}

fn no_answer() -> RewardFailure {
    RewardFailure::new(crate::reward::FailureKind::Runtime, "no answer")
}

/// The battery paid: the audit, and each behaviour's calls' breakdowns (to play it).
pub struct PaidBattery {
    pub audit: Audit,
    pub rewards: Vec<Vec<Breakdown>>,
}

/// The landscape as drawn over the track.
pub struct PaidLandscape {
    pub grid: LandscapeGrid,
    pub values: Vec<f64>,
    pub settings: LandscapeSettings,
}

/// The steering × speed grid at a spot.
pub struct PaidActions {
    pub grid: ActionGrid,
    pub values: Vec<f64>,
    /// The spot: station (m) and share of the half width.
    pub spot: (f64, f64),
}

/// What the audit window and the landscape layer show.
#[derive(Default)]
pub struct LiveAudit {
    drive: Option<(DriveKey, Arc<Battery>)>,
    battery: Keyed<DriveKey, PaidBattery>,
    landscape: Keyed<(SceneKey, LandscapeSettings), PaidLandscape>,
    /// The spot (station m, share, both to the tenth) and the heading offset.
    actions: Keyed<(SceneKey, [f64; 3]), PaidActions>,
}

/// What the audit is asked for this frame.
pub struct Wanted<'a> {
    pub battery: bool,
    pub landscape: Option<LandscapeSettings>,
    /// The hovered spot for the steering × speed grid (station m, share).
    pub spot: Option<(f64, f64)>,
    pub line: Option<&'a RacingLine>,
    pub reward_line: Option<Arc<LineTable>>,
}

impl LiveAudit {
    /// Start what is wanted and out of date, and take the answers that came; true while an
    /// answer is awaited.
    pub fn advance(&mut self, track: &Track, state: &State, wanted: Wanted<'_>) -> bool {
        let started = web_time::Instant::now();
        let sim = crate::app::live::simulator(track, state);
        let reward = state.reward();
        let scene = SceneKey {
            geometry: track.geometry_digest(),
            reverse: state.reverse,
            action_space: state.action_space.clone(),
            race: state.race.clone(),
        };
        let mut waiting = false;
        if wanted.battery {
            let key = DriveKey {
                scene: scene.clone(),
                line: wanted
                    .line
                    .map(|l| (l.lap_time_secs().to_bits(), l.length_m().to_bits())),
            };
            if self.drive.as_ref().is_none_or(|(k, _)| *k != key) {
                let battery = audit::drive_battery(&sim, wanted.line, &AuditSettings::default());
                self.drive = Some((key.clone(), Arc::new(battery)));
                self.battery = None;
            }
            let key = PaidKey {
                inputs: key,
                reward: reward.clone(),
            };
            if stale(&self.battery, &key)
                && let Some((_, battery)) = &self.drive
            {
                let battery = battery.clone();
                let job = start(
                    started,
                    &reward,
                    &wanted.reward_line,
                    battery.calls(),
                    move |r| PaidBattery {
                        audit: battery.score(&totals(&r), AuditSettings::default().gamma),
                        rewards: r,
                    },
                );
                self.battery = Some((key, job));
            }
        }
        if let Some(settings) = wanted.landscape {
            let heading = settings.heading_offset_deg;
            let key = PaidKey {
                inputs: (scene.clone(), settings.clone()),
                reward: reward.clone(),
            };
            if stale(&self.landscape, &key) {
                let grid = landscape::landscape_grid(&sim, &settings);
                let calls = probe_calls(&reward, &grid.probes);
                let job = start(started, &reward, &wanted.reward_line, calls, move |r| {
                    let values = probe_values(&r);
                    PaidLandscape {
                        grid,
                        values,
                        settings,
                    }
                });
                self.landscape = Some((key, job));
            }
            if let Some((s_m, share)) = wanted.spot {
                // To the landscape's tenths: a pointer's every move is not a new grid.
                let (s_m, share) = ((s_m * 10.0).round() / 10.0, (share * 10.0).round() / 10.0);
                let key = PaidKey {
                    inputs: (scene, [s_m, share, heading]),
                    reward: reward.clone(),
                };
                if stale(&self.actions, &key) {
                    let grid = landscape::action_grid(&sim, s_m, share, heading, &sim.action_space);
                    let calls = probe_calls(&reward, &grid.probes);
                    let job = start(started, &reward, &wanted.reward_line, calls, move |r| {
                        PaidActions {
                            values: probe_values(&r),
                            grid,
                            spot: (s_m, share),
                        }
                    });
                    self.actions = Some((key, job));
                }
            }
        }
        for job in [
            self.battery.as_mut().map(|(_, j)| j.advance()),
            self.landscape.as_mut().map(|(_, j)| j.advance()),
            self.actions.as_mut().map(|(_, j)| j.advance()),
        ]
        .into_iter()
        .flatten()
        {
            waiting |= job;
        }
        waiting
    }

    /// True while a job waits on a host's answer.
    pub fn is_waiting(&self) -> bool {
        let waiting = |job: Option<bool>| job.unwrap_or(false);
        waiting(self.battery.as_ref().map(|(_, j)| j.done().is_none()))
            || waiting(self.landscape.as_ref().map(|(_, j)| j.done().is_none()))
            || waiting(self.actions.as_ref().map(|(_, j)| j.done().is_none()))
    }

    /// The paid battery, or why it could not be paid; `None` while it is being paid.
    pub fn battery(&self) -> Option<&Result<PaidBattery, RewardFailure>> {
        self.battery.as_ref()?.1.done()
    }

    /// The reward the battery shown was paid by (or is being paid by).
    pub fn battery_reward(&self) -> Option<&RewardSource> {
        self.battery.as_ref().map(|(key, _)| &key.reward)
    }

    /// How long the battery took to be paid (ms), once it was: from the frame that started
    /// it, driving the behaviours included when they were driven again.
    pub fn battery_ms(&self) -> Option<f64> {
        match &self.battery.as_ref()?.1 {
            Job::Done(_, ms) => Some(*ms),
            Job::Waiting(..) => None,
        }
    }

    pub fn landscape(&self) -> Option<&Result<PaidLandscape, RewardFailure>> {
        self.landscape.as_ref()?.1.done()
    }

    pub fn actions(&self) -> Option<&Result<PaidActions, RewardFailure>> {
        self.actions.as_ref()?.1.done()
    }

    /// Behaviour `k` paid, to play.
    pub fn episode(&self, k: usize) -> Option<Episode> {
        let (_, battery) = self.drive.as_ref()?;
        let Some(Ok(paid)) = self.battery() else {
            return None;
        };
        let driven = battery.behaviours.get(k)?;
        Some(
            driven
                .episode
                .clone()
                .paid(paid.rewards.get(k)?.clone(), None),
        )
    }

    /// The battery's behaviour names, in battery order.
    pub fn names(&self) -> Vec<String> {
        self.drive.as_ref().map_or_else(Vec::new, |(_, b)| {
            b.behaviours.iter().map(|d| d.name.clone()).collect()
        })
    }
}

/// Start paying `calls` (one run each) with `reward`'s host.
fn start<T: 'static>(
    started: web_time::Instant,
    reward: &RewardSource,
    line: &Option<Arc<LineTable>>,
    calls: Vec<Vec<Params>>,
    finish: impl FnOnce(Vec<Vec<Breakdown>>) -> T + 'static,
) -> Job<T> {
    match crate::python::host_of(reward, line.clone()) {
        Ok(host) => Job::Waiting(HostJob::start(host, calls, started), Box::new(finish)),
        Err(failure) => Job::Done(Err(failure), 0.0),
    }
}

/// The probes' calls: a run per probe for a design, one run for them all for a Python file
/// (a module per run costs a load).
fn probe_calls(reward: &RewardSource, probes: &[Probe]) -> Vec<Vec<Params>> {
    landscape::probe_runs(probes, matches!(reward, RewardSource::Python(_)))
}

/// The probes' values from the runs' answers.
fn probe_values(runs: &[Vec<Breakdown>]) -> Vec<f64> {
    landscape::values_of_runs(&totals(runs))
}

/// Each run's totals.
fn totals(runs: &[Vec<Breakdown>]) -> Vec<Vec<f64>> {
    runs.iter()
        .map(|run| run.iter().map(|b| b.total).collect())
        .collect()
}
