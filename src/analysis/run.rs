//! A whole run read as racers read it after training: the learning curves per iteration
//! (episodes, laps, completion, progress, reward as logged and as the reward being designed
//! would have paid it, lap times), the same per start position, every episode in a list, and
//! the evaluation's lap times from the step timestamps beside the metrics file's.
//!
//! Definitions (the Python check in `tests/python/check_run.py` recomputes them from the CSVs):
//! an episode's *progress* is the largest logged progress of its rows; it is a *complete lap*
//! when its last row's status is `lap_complete`; its *lap time* is its last row's `tstamp`
//! less its first's; its *logged reward* is the sum of its rows' `reward`; its *re-scored
//! reward* the sum of the reward's answers on its rows but the prepare and pause ones (those
//! the simulator never passes to the reward function). Iteration means are over episodes.

use std::collections::BTreeMap;
use std::rc::Rc;

use glam::DVec2;

use crate::deepracer::params::Params;
use crate::deepracer::run::{MetricsEntry, Phase, Run, RunEpisode};
use crate::deepracer::simtrace::LogRow;
use crate::reward::host::{Calls, RewardHost, RunId, Scored, SyncHost, Ticket};
use crate::reward::{Breakdown, RewardProgram};
use crate::sim::replay::{replay_in, replay_scene, round_robin_starts};
use crate::track::Track;

/// One episode of the run, summed up.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// Into [`Run::episodes`].
    pub index: usize,
    pub phase: Phase,
    pub worker: usize,
    pub iteration: Option<usize>,
    pub episode: i64,
    /// Where it started, % of the lap (the round-robin start the replay inferred).
    pub start_pct: f64,
    pub steps: usize,
    pub progress: f64,
    /// The last row's status (`lap_complete`, `off_track`, …).
    pub status: String,
    pub lap_secs: Option<f64>,
    pub reward_logged: f64,
    /// `None` without a reward, or after the reward failed.
    pub reward_rescored: Option<f64>,
}

impl EpisodeRecord {
    pub fn complete(&self) -> bool {
        self.status == "lap_complete"
    }
}

/// The learning curve's row for one training iteration (serialised as `analyze --json` writes
/// it: times in `_s`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct IterationRow {
    pub iteration: usize,
    pub episodes: usize,
    pub laps_complete: usize,
    /// Episodes that ended `crashed` (into a box, or into the back of a bot).
    pub crashes: usize,
    pub completion_rate: f64,
    pub mean_progress: f64,
    pub mean_reward_logged: f64,
    pub mean_reward_rescored: Option<f64>,
    #[serde(rename = "best_lap_s")]
    pub best_lap_secs: Option<f64>,
    #[serde(rename = "mean_lap_s")]
    pub mean_lap_secs: Option<f64>,
    pub steps: usize,
}

/// Training episodes by where they started.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartRow {
    pub start_pct: f64,
    pub episodes: usize,
    pub laps_complete: usize,
    pub completion_rate: f64,
    pub mean_progress: f64,
    #[serde(rename = "best_lap_s")]
    pub best_lap_secs: Option<f64>,
}

/// One evaluation trial: the lap time from the steps and from the metrics file.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EvaluationRow {
    /// 1-based, as the metrics file counts.
    pub trial: usize,
    /// From the step timestamps (the first and last rows the simtrace holds).
    #[serde(rename = "lap_s")]
    pub lap_secs: Option<f64>,
    /// `elapsed_time_in_milliseconds` of the metrics file's trial (the job's own clock).
    #[serde(rename = "lap_s_metrics")]
    pub metrics_lap_secs: Option<f64>,
    pub status: String,
    pub progress: f64,
    pub off_track_count: Option<u64>,
    pub reset_count: Option<u64>,
}

/// The analysis of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunAnalysis {
    pub episodes: Vec<EpisodeRecord>,
    pub iterations: Vec<IterationRow>,
    pub starts: Vec<StartRow>,
    pub evaluation: Vec<EvaluationRow>,
    /// The reward failed part way: what it said; the episodes after have no re-scored reward.
    pub reward_failure: Option<String>,
    /// The training steps on the track.
    pub heatmaps: Heatmaps,
    /// How the run's objects were replayed, when it had any.
    pub objects_note: Option<String>,
}

impl RunAnalysis {
    pub fn training(&self) -> impl Iterator<Item = &EpisodeRecord> {
        self.episodes.iter().filter(|e| e.phase == Phase::Training)
    }

    pub fn laps_complete(&self, phase: Phase) -> usize {
        self.episodes
            .iter()
            .filter(|e| e.phase == phase && e.complete())
            .count()
    }
}

/// Analyse `run` on `track`, re-scoring every episode with `reward` when given (one run of the
/// reward per worker and phase, its state carried from episode to episode as a worker's
/// process carries it).
pub fn analyze(run: &Run, track: &Track, reward: Option<Rc<dyn RewardProgram>>) -> RunAnalysis {
    let host = reward.map(|program| Box::new(SyncHost::new(program)) as Box<dyn RewardHost>);
    let mut analyzer = Analyzer::new(run, track, host);
    while !analyzer.advance(run, track, usize::MAX) {}
    analyzer.finish(run)
}

/// [`analyze`] a few episodes at a time ([`Analyzer::advance`]), for a page that must stay
/// responsive on a run of a million rows; the re-scoring goes to a [`RewardHost`] in batches
/// (a Python file in the browser answers a few frames later).
pub struct Analyzer {
    host: Option<Box<dyn RewardHost>>,
    /// The host's run for each (phase, worker).
    runs: BTreeMap<(Phase, usize), RunId>,
    failure: Option<String>,
    episodes: Vec<EpisodeRecord>,
    rows_done: usize,
    heatmaps: Heatmaps,
    /// The round-robin starts of every episode number in the run, made once.
    starts: Vec<f64>,
    /// A batch the host has not answered yet: its ticket and its episodes.
    pending: Option<(Ticket, Vec<Replayed>)>,
    /// The run's boxes, put back on the track when its logs place them (a fixed layout).
    scene: Option<std::sync::Arc<crate::deepracer::objects::Scene>>,
    objects_note: Option<String>,
}

/// An episode replayed, waiting for its re-scored rewards.
struct Replayed {
    start_fraction: f64,
    /// Whether its calls are in the batch (the host's run for its worker is open and the
    /// reward has not failed).
    scored: bool,
}

impl Analyzer {
    pub fn new(run: &Run, track: &Track, host: Option<Box<dyn RewardHost>>) -> Self {
        let (scene, objects_note) = match run.facts.scenario().map_err(|e| {
            format!("its object settings are unreadable ({e}): replayed without objects")
        }) {
            Err(note) => (None, Some(note)),
            Ok(scenario) => match replay_scene(track, &scenario) {
                Ok(Some(scene)) => {
                    let note = format!(
                        "replayed with its {} box(es) where its OBJECT_POSITIONS put them",
                        scene.objects().len()
                    );
                    (Some(scene), Some(note))
                }
                Ok(None) => (None, None),
                Err(why) => (
                    None,
                    Some(format!(
                        "{why}: replayed without objects, so a reward that reads them is \
                         paid as in a time trial"
                    )),
                ),
            },
        };
        Self {
            scene,
            objects_note,
            host,
            runs: BTreeMap::new(),
            failure: None,
            episodes: Vec::with_capacity(run.episodes.len()),
            rows_done: 0,
            heatmaps: Heatmaps::new(track),
            starts: round_robin_starts(
                run.episodes
                    .iter()
                    .map(|e| e.episode.max(0) as usize)
                    .max()
                    .unwrap_or(0)
                    + 2,
            ),
            pending: None,
        }
    }

    /// Analyse whole episodes, about `row_budget` rows (one episode at least) in one batch to
    /// the host; `true` once every episode is. While the host has not answered, nothing moves.
    pub fn advance(&mut self, run: &Run, track: &Track, row_budget: usize) -> bool {
        if let Some((ticket, _)) = &self.pending {
            let ticket = *ticket;
            let Some(scored) = self.host.as_mut().and_then(|h| h.poll(ticket)) else {
                return false;
            };
            let (_, replayed) = self.pending.take().expect("checked above");
            self.record_batch(run, replayed, Some(scored));
        }
        if self.episodes.len() >= run.episodes.len() {
            return true;
        }
        // The next batch: whole episodes up to the budget.
        let first = self.episodes.len();
        let mut rows_now = 0usize;
        let mut replayed = Vec::new();
        let mut calls: Vec<Calls> = Vec::new();
        for episode in &run.episodes[first..] {
            if rows_now > 0 && rows_now >= row_budget {
                break;
            }
            let rows = run.rows_of(episode);
            rows_now += rows.len();
            let steps = replay_in(track, rows, &self.starts, self.scene.as_ref());
            let start_fraction = steps.first().map_or(0.0, |s| s.start_fraction);
            let run_id = self.run_for(episode);
            let scored = run_id.is_some();
            if let Some(run_id) = run_id {
                let params: Vec<Params> = steps
                    .into_iter()
                    .filter(|s| !rows[s.row].is_prepare_or_pause())
                    .map(|s| s.params)
                    .collect();
                calls.push(Calls {
                    run: run_id,
                    params,
                });
            }
            replayed.push(Replayed {
                start_fraction,
                scored,
            });
        }
        let answer = match self.host.as_mut().filter(|_| !calls.is_empty()) {
            Some(host) => {
                let ticket = host.submit(calls);
                // A host that answers at once (a design) is recorded now.
                match host.poll(ticket) {
                    Some(scored) => Ok(Some(scored)),
                    None => Err(ticket),
                }
            }
            None => Ok(None),
        };
        match answer {
            Ok(scored) => self.record_batch(run, replayed, scored),
            Err(ticket) => self.pending = Some((ticket, replayed)),
        }
        self.pending.is_none() && self.episodes.len() >= run.episodes.len()
    }

    /// The host's run for an episode's worker (opened on its first episode), `None` without a
    /// host or after a failure.
    fn run_for(&mut self, episode: &RunEpisode) -> Option<RunId> {
        if self.failure.is_some() {
            return None;
        }
        let host = self.host.as_mut()?;
        Some(
            *self
                .runs
                .entry((episode.phase, episode.worker))
                .or_insert_with(|| host.open_run()),
        )
    }

    /// Record a batch's episodes with their answers (in the order their calls were sent).
    fn record_batch(&mut self, run: &Run, replayed: Vec<Replayed>, scored: Option<Scored>) {
        let (mut answers, failed_at) = match scored {
            Some(scored) => {
                let failed_at = scored.failure.as_ref().map(|(k, _)| *k);
                if let Some((_, failure)) = scored.failure {
                    self.failure = Some(failure.to_string());
                }
                (scored.rewards.into_iter(), failed_at)
            }
            None => (Vec::new().into_iter(), None),
        };
        let mut call_index = 0usize;
        for r in replayed {
            let index = self.episodes.len();
            let episode = &run.episodes[index];
            let rows = run.rows_of(episode);
            let rewards = if r.scored {
                let k = call_index;
                call_index += 1;
                let rewards = answers.next();
                // The failed episode and those after it are not re-scored.
                match (rewards, failed_at) {
                    (Some(_), Some(at)) if k >= at => None,
                    (Some(rewards), _) => Some(per_row(rows, &rewards)),
                    (None, _) => None,
                }
            } else {
                None
            };
            let rescored = rewards.as_ref().map(|r| r.iter().sum());
            self.heatmaps.add(rows, episode.phase, rewards.as_deref());
            self.rows_done += rows.len();
            self.episodes.push(record(
                index,
                episode,
                rows,
                r.start_fraction * 100.0,
                rescored,
            ));
        }
    }

    /// Rows analysed so far.
    pub fn rows_done(&self) -> usize {
        self.rows_done
    }

    /// Whether the host has a batch to answer.
    pub fn is_waiting(&self) -> bool {
        self.pending.is_some()
    }

    pub fn finish(self, run: &Run) -> RunAnalysis {
        let training: Vec<&EpisodeRecord> = self
            .episodes
            .iter()
            .filter(|e| e.phase == Phase::Training)
            .collect();
        RunAnalysis {
            iterations: iterations(&training),
            starts: starts(&training),
            evaluation: evaluation(&self.episodes, &run.evaluation_metrics),
            episodes: self.episodes,
            reward_failure: self.failure,
            heatmaps: self.heatmaps,
            objects_note: self.objects_note,
        }
    }
}

/// The re-scored reward of each row: the answers on the called rows, 0 on the prepare and
/// pause rows the simulator does not pay.
fn per_row(rows: &[LogRow], answers: &[Breakdown]) -> Vec<f64> {
    let mut answers = answers.iter();
    rows.iter()
        .map(|r| {
            if r.is_prepare_or_pause() {
                0.0
            } else {
                answers.next().map_or(0.0, |b| b.total)
            }
        })
        .collect()
}

/// What a heatmap shows in each cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum HeatLayer {
    /// How many steps the car spent there.
    #[default]
    Density,
    /// The mean logged reward of the steps there.
    RewardLogged,
    /// The mean re-scored reward.
    RewardRescored,
    /// The mean commanded speed (m/s).
    Speed,
    /// Where episodes left the track (their last step).
    OffTrack,
    /// Where episodes ended in a crash (their last step).
    Crashes,
}

impl HeatLayer {
    pub const ALL: [Self; 6] = [
        Self::Density,
        Self::RewardLogged,
        Self::RewardRescored,
        Self::Speed,
        Self::OffTrack,
        Self::Crashes,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Self::Density => "Where the car went",
            Self::RewardLogged => "Reward, as logged",
            Self::RewardRescored => "Reward, re-scored",
            Self::Speed => "Commanded speed",
            Self::OffTrack => "Off-track exits",
            Self::Crashes => "Crashes",
        }
    }
}

/// Training steps binned on a square grid over the track (cells about 1 % of its larger
/// side): per cell the step count, the sums of logged and re-scored reward and of commanded
/// speed, and where episodes left the track or crashed.
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmaps {
    /// The grid's lower-left corner (m).
    pub origin_m: DVec2,
    pub cell_m: f64,
    pub columns: usize,
    pub rows: usize,
    steps: Vec<u32>,
    rescored_steps: Vec<u32>,
    reward_logged: Vec<f64>,
    reward_rescored: Vec<f64>,
    speed: Vec<f64>,
    exits: Vec<u32>,
    crashes: Vec<u32>,
}

/// Cells along the track's larger side.
const HEAT_CELLS: f64 = 100.0;

impl Heatmaps {
    pub fn new(track: &Track) -> Self {
        let (low, high) = track.bounds_m();
        let extent = (high - low).max_element().max(1e-3);
        let cell_m = extent / HEAT_CELLS;
        let margin = DVec2::splat(2.0 * cell_m);
        let origin_m = low - margin;
        let size = high - low + 2.0 * margin;
        let columns = (size.x / cell_m).ceil() as usize;
        let rows = (size.y / cell_m).ceil() as usize;
        let n = columns * rows;
        Self {
            origin_m,
            cell_m,
            columns,
            rows,
            steps: vec![0; n],
            rescored_steps: vec![0; n],
            reward_logged: vec![0.0; n],
            reward_rescored: vec![0.0; n],
            speed: vec![0.0; n],
            exits: vec![0; n],
            crashes: vec![0; n],
        }
    }

    /// The cell of a point, `None` off the grid.
    pub fn cell(&self, p: DVec2) -> Option<usize> {
        let q = (p - self.origin_m) / self.cell_m;
        if !(q.x >= 0.0 && q.y >= 0.0) {
            return None;
        }
        let (c, r) = (q.x as usize, q.y as usize);
        // Lazily: a point far off the grid (a logged y of 1e308) saturates `r`, and the index
        // would overflow.
        (c < self.columns && r < self.rows).then(|| r * self.columns + c)
    }

    /// The centre of cell `k`.
    pub fn centre_m(&self, k: usize) -> DVec2 {
        let (r, c) = (k / self.columns, k % self.columns);
        self.origin_m + DVec2::new(c as f64 + 0.5, r as f64 + 0.5) * self.cell_m
    }

    fn add(&mut self, rows: &[LogRow], phase: Phase, rescored: Option<&[f64]>) {
        if phase != Phase::Training {
            return;
        }
        for (k, row) in rows.iter().enumerate() {
            if row.is_prepare_or_pause() {
                continue;
            }
            let Some(cell) = self.cell(DVec2::new(row.x_m, row.y_m)) else {
                continue;
            };
            self.steps[cell] += 1;
            self.reward_logged[cell] += row.reward;
            self.speed[cell] += row.speed_mps;
            if let Some(r) = rescored.and_then(|r| r.get(k)) {
                self.rescored_steps[cell] += 1;
                self.reward_rescored[cell] += r;
            }
        }
        if let Some(last) = rows.last()
            && let Some(cell) = self.cell(DVec2::new(last.x_m, last.y_m))
        {
            match last.status.as_str() {
                "off_track" => self.exits[cell] += 1,
                "crashed" => self.crashes[cell] += 1,
                _ => {}
            }
        }
    }

    /// The layer's value in every cell that has one (cell index, value): counts for
    /// [`HeatLayer::Density`], [`HeatLayer::OffTrack`] and [`HeatLayer::Crashes`], means for
    /// the others.
    pub fn values(&self, layer: HeatLayer) -> Vec<(usize, f64)> {
        let mean = |sums: &[f64], counts: &[u32]| -> Vec<(usize, f64)> {
            counts
                .iter()
                .enumerate()
                .filter(|(_, n)| **n > 0)
                .map(|(k, n)| (k, sums[k] / f64::from(*n)))
                .collect()
        };
        let counts = |counts: &[u32]| -> Vec<(usize, f64)> {
            counts
                .iter()
                .enumerate()
                .filter(|(_, n)| **n > 0)
                .map(|(k, n)| (k, f64::from(*n)))
                .collect()
        };
        match layer {
            HeatLayer::Density => counts(&self.steps),
            HeatLayer::RewardLogged => mean(&self.reward_logged, &self.steps),
            HeatLayer::RewardRescored => mean(&self.reward_rescored, &self.rescored_steps),
            HeatLayer::Speed => mean(&self.speed, &self.steps),
            HeatLayer::OffTrack => counts(&self.exits),
            HeatLayer::Crashes => counts(&self.crashes),
        }
    }
}

fn record(
    index: usize,
    episode: &RunEpisode,
    rows: &[LogRow],
    start_pct: f64,
    reward_rescored: Option<f64>,
) -> EpisodeRecord {
    let status = rows.last().map_or(String::new(), |r| r.status.to_string());
    let lap_secs = match (rows.first(), rows.last()) {
        (Some(first), Some(last)) if status == "lap_complete" => {
            Some(last.tstamp_secs - first.tstamp_secs)
        }
        _ => None,
    };
    EpisodeRecord {
        index,
        phase: episode.phase,
        worker: episode.worker,
        iteration: episode.iteration,
        episode: episode.episode,
        start_pct,
        steps: rows.len(),
        progress: rows.iter().map(|r| r.progress).fold(0.0, f64::max),
        status,
        lap_secs,
        reward_logged: rows.iter().map(|r| r.reward).sum(),
        reward_rescored,
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// What a group of episodes comes to (an iteration's, a start's).
struct Group {
    episodes: usize,
    laps_complete: usize,
    crashes: usize,
    mean_progress: f64,
    best_lap_secs: Option<f64>,
    mean_lap_secs: Option<f64>,
}

fn group(episodes: &[&EpisodeRecord]) -> Group {
    let laps: Vec<f64> = episodes.iter().filter_map(|e| e.lap_secs).collect();
    Group {
        episodes: episodes.len(),
        laps_complete: episodes.iter().filter(|e| e.complete()).count(),
        crashes: episodes.iter().filter(|e| e.status == "crashed").count(),
        mean_progress: mean(episodes.iter().map(|e| e.progress)).unwrap_or(0.0),
        best_lap_secs: laps.iter().copied().reduce(f64::min),
        mean_lap_secs: mean(laps.iter().copied()),
    }
}

fn iterations(training: &[&EpisodeRecord]) -> Vec<IterationRow> {
    let mut by_iteration: BTreeMap<usize, Vec<&EpisodeRecord>> = BTreeMap::new();
    for e in training {
        if let Some(i) = e.iteration {
            by_iteration.entry(i).or_default().push(e);
        }
    }
    by_iteration
        .into_iter()
        .map(|(iteration, episodes)| {
            let g = group(&episodes);
            let rescored = if episodes.iter().all(|e| e.reward_rescored.is_some()) {
                mean(episodes.iter().filter_map(|e| e.reward_rescored))
            } else {
                None
            };
            IterationRow {
                iteration,
                episodes: g.episodes,
                laps_complete: g.laps_complete,
                crashes: g.crashes,
                completion_rate: g.laps_complete as f64 / g.episodes as f64,
                mean_progress: g.mean_progress,
                mean_reward_logged: mean(episodes.iter().map(|e| e.reward_logged)).unwrap_or(0.0),
                mean_reward_rescored: rescored,
                best_lap_secs: g.best_lap_secs,
                mean_lap_secs: g.mean_lap_secs,
                steps: episodes.iter().map(|e| e.steps).sum(),
            }
        })
        .collect()
}

fn starts(training: &[&EpisodeRecord]) -> Vec<StartRow> {
    // Keyed to 0.1 % of the lap: the round-robin starts are 5 % apart.
    let mut by_start: BTreeMap<i64, Vec<&EpisodeRecord>> = BTreeMap::new();
    for e in training {
        by_start
            .entry((e.start_pct * 10.0).round() as i64)
            .or_default()
            .push(e);
    }
    by_start
        .into_iter()
        .map(|(key, episodes)| {
            let g = group(&episodes);
            StartRow {
                start_pct: key as f64 / 10.0,
                episodes: g.episodes,
                laps_complete: g.laps_complete,
                completion_rate: g.laps_complete as f64 / g.episodes as f64,
                mean_progress: g.mean_progress,
                best_lap_secs: g.best_lap_secs,
            }
        })
        .collect()
}

fn evaluation(episodes: &[EpisodeRecord], metrics: &[MetricsEntry]) -> Vec<EvaluationRow> {
    let trials: Vec<&EpisodeRecord> = episodes
        .iter()
        .filter(|e| e.phase == Phase::Evaluation)
        .collect();
    let count = trials.len().max(metrics.len());
    (0..count)
        .map(|k| {
            let trial = trials.get(k);
            let entry = metrics
                .iter()
                .find(|m| m.trial == Some(k as u64 + 1))
                .or_else(|| metrics.get(k));
            EvaluationRow {
                trial: k + 1,
                lap_secs: trial.and_then(|t| t.lap_secs),
                metrics_lap_secs: entry
                    .filter(|m| m.episode_status.as_deref() == Some("Lap complete"))
                    .and_then(|m| m.elapsed_time_in_milliseconds)
                    .map(|ms| ms / 1000.0),
                status: trial.map_or_else(
                    || {
                        entry
                            .and_then(|m| m.episode_status.clone())
                            .unwrap_or_default()
                    },
                    |t| t.status.clone(),
                ),
                progress: trial.map_or_else(
                    || entry.and_then(|m| m.completion_percentage).unwrap_or(0.0),
                    |t| t.progress,
                ),
                off_track_count: entry.and_then(|m| m.off_track_count),
                reset_count: entry.and_then(|m| m.reset_count),
            }
        })
        .collect()
}

/// A value for a table cell at `decimals`, "–" when there is none (or it is not finite).
///
/// ```
/// use reward_studio::analysis::run::number_or_dash;
/// assert_eq!((number_or_dash(Some(30.8249), 2), number_or_dash(None, 2)), ("30.82".into(), "–".into()));
/// ```
pub fn number_or_dash(v: Option<f64>, decimals: usize) -> String {
    v.filter(|x| x.is_finite())
        .map_or_else(|| "–".to_owned(), |x| format!("{x:.decimals$}"))
}

/// The per-iteration table as CSV (empty cells where there is no value).
pub fn iterations_csv(analysis: &RunAnalysis) -> String {
    let mut text = String::from(
        "iteration,episodes,laps_complete,crashes,completion_rate,mean_progress,\
         mean_reward_logged,mean_reward_rescored,best_lap_s,mean_lap_s,steps\n",
    );
    let plain = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map_or(String::new(), |x| x.to_string())
    };
    for r in &analysis.iterations {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            r.iteration,
            r.episodes,
            r.laps_complete,
            r.crashes,
            r.completion_rate,
            r.mean_progress,
            r.mean_reward_logged,
            plain(r.mean_reward_rescored),
            plain(r.best_lap_secs),
            plain(r.mean_lap_secs),
            r.steps
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deepracer::archive::Member;
    use crate::deepracer::run::RunReader;

    const HEADER: &str = "episode,steps,X,Y,yaw,steer,throttle,action,reward,done,\
        all_wheels_on_track,progress,closest_waypoint,track_len,tstamp,episode_status,pause_duration\n";

    fn run_of(path: &str, rows: &[&str]) -> Run {
        let mut reader = RunReader::default();
        reader.add(Member {
            path: path.to_owned(),
            bytes: format!("{HEADER}{}\n", rows.join("\n")).into_bytes(),
        });
        reader.finish().unwrap()
    }

    /// A host that answers each batch on its third poll (as Pyodide answers frames later).
    struct LateHost {
        inner: SyncHost,
        polls: std::collections::HashMap<Ticket, u32>,
    }

    impl RewardHost for LateHost {
        fn open_run(&mut self) -> RunId {
            self.inner.open_run()
        }
        fn close_run(&mut self, run: RunId) {
            self.inner.close_run(run)
        }
        fn submit(&mut self, batch: Vec<Calls>) -> Ticket {
            self.inner.submit(batch)
        }
        fn poll(&mut self, ticket: Ticket) -> Option<Scored> {
            let n = self.polls.entry(ticket).or_insert(0);
            *n += 1;
            if *n < 3 {
                None
            } else {
                self.inner.poll(ticket)
            }
        }
    }

    /// A console training iteration re-scored through a host that answers late is
    /// the analysis a design gives at once, and it waits meanwhile.
    #[test]
    fn a_late_host_gives_the_same_analysis() {
        let text = std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/logs/console-training-simtrace-2-iteration.csv"
        ))
        .unwrap();
        let mut reader = RunReader::default();
        reader.add(Member {
            path: "training-simtrace/2-iteration.csv".to_owned(),
            bytes: text,
        });
        let run = reader.finish().unwrap();
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let design = crate::reward::presets::preset("paper").unwrap();
        let at_once = analyze(&run, &track, Some(Rc::new(design.clone())));
        let host = LateHost {
            inner: SyncHost::new(design),
            polls: Default::default(),
        };
        let mut analyzer = Analyzer::new(&run, &track, Some(Box::new(host)));
        let mut calls = 0;
        let mut waited = 0;
        while !analyzer.advance(&run, &track, 100) {
            calls += 1;
            waited += usize::from(analyzer.is_waiting());
            assert!(calls < 10_000);
        }
        let late = analyzer.finish(&run);
        assert_eq!(late, at_once);
        assert!(waited > 4, "waited {waited} times");
        assert!(at_once.iterations[0].mean_reward_rescored.is_some());
    }

    /// Two steps in one cell pay 1 and 3: the cell's mean is 2 at speeds 1 and 2 (1.5); the
    /// prepare row is not counted; the episode's last row is off track: one exit there.
    #[test]
    fn heatmaps_bin_training_steps_by_cell() {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let run = run_of(
            "training-simtrace/0-iteration.csv",
            &[
                "0,1,3.0,0.7,0.0,0.0,9.0,0,7.0,False,True,0.5,1,17.709159380834848,1.0,prepare,0.0",
                "0,2,3.001,0.7,0.0,0.0,1.0,0,1.0,False,True,0.6,1,17.709159380834848,1.1,in_progress,0.0",
                "0,3,3.002,0.7,0.0,0.0,2.0,0,3.0,True,False,0.7,1,17.709159380834848,1.2,off_track,0.0",
            ],
        );
        let analysis = analyze(&run, &track, None);
        let maps = &analysis.heatmaps;
        let cell = maps.cell(DVec2::new(3.0, 0.7)).unwrap();
        let at = |layer| {
            maps.values(layer)
                .into_iter()
                .find(|(k, _)| *k == cell)
                .map(|(_, v)| v)
        };
        assert_eq!(at(HeatLayer::Density), Some(2.0));
        assert_eq!(at(HeatLayer::RewardLogged), Some(2.0));
        assert_eq!(at(HeatLayer::Speed), Some(1.5));
        assert_eq!(at(HeatLayer::OffTrack), Some(1.0));
        assert_eq!(at(HeatLayer::RewardRescored), None); // nothing re-scored
        assert_eq!(maps.values(HeatLayer::Density).len(), 1);
        assert!(maps.centre_m(cell).distance(DVec2::new(3.0, 0.7)) < maps.cell_m);
        let record = &analysis.episodes[0];
        assert_eq!(
            (
                record.steps,
                record.progress,
                record.reward_logged,
                record.lap_secs
            ),
            (3, 0.7, 11.0, None)
        );
    }
}
