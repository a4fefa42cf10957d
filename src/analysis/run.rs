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

use crate::deepracer::params::Params;
use crate::deepracer::run::{MetricsEntry, Phase, Run, RunEpisode};
use crate::deepracer::simtrace::LogRow;
use crate::reward::{RewardFunction, RewardProgram};
use crate::sim::replay::replay;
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

/// The learning curve's row for one training iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct IterationRow {
    pub iteration: usize,
    pub episodes: usize,
    pub laps_complete: usize,
    pub completion_rate: f64,
    pub mean_progress: f64,
    pub mean_reward_logged: f64,
    pub mean_reward_rescored: Option<f64>,
    pub best_lap_secs: Option<f64>,
    pub mean_lap_secs: Option<f64>,
    pub steps: usize,
}

/// Training episodes by where they started.
#[derive(Clone, Debug, PartialEq)]
pub struct StartRow {
    pub start_pct: f64,
    pub episodes: usize,
    pub laps_complete: usize,
    pub completion_rate: f64,
    pub mean_progress: f64,
    pub best_lap_secs: Option<f64>,
}

/// One evaluation trial: the lap time from the steps and from the metrics file.
#[derive(Clone, Debug, PartialEq)]
pub struct EvaluationRow {
    /// 1-based, as the metrics file counts.
    pub trial: usize,
    /// From the step timestamps (the first and last rows the simtrace holds).
    pub lap_secs: Option<f64>,
    /// `elapsed_time_in_milliseconds` of the metrics file's trial (the job's own clock).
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
pub fn analyze(run: &Run, track: &Track, reward: Option<&dyn RewardProgram>) -> RunAnalysis {
    let mut failure: Option<String> = None;
    let mut runs: BTreeMap<(Phase, usize), Box<dyn RewardFunction>> = BTreeMap::new();
    let mut episodes = Vec::with_capacity(run.episodes.len());
    for (index, episode) in run.episodes.iter().enumerate() {
        let rows = run.rows_of(episode);
        let replayed = replay(track, rows);
        let start_pct = replayed.first().map_or(0.0, |s| s.start_fraction * 100.0);
        let mut reward_rescored = None;
        if let (Some(program), None) = (reward, &failure) {
            let key = (episode.phase, episode.worker);
            if let std::collections::btree_map::Entry::Vacant(slot) = runs.entry(key) {
                match program.start() {
                    Ok(function) => {
                        slot.insert(function);
                    }
                    Err(f) => failure = Some(f.to_string()),
                }
            }
            if let Some(function) = runs.get_mut(&key) {
                let called: Vec<&Params> = replayed
                    .iter()
                    .filter(|s| !rows[s.row].is_prepare_or_pause())
                    .map(|s| &s.params)
                    .collect();
                let (answers, failed) = function.call_many(&called);
                match failed {
                    None => reward_rescored = Some(answers.iter().map(|b| b.total).sum()),
                    Some(f) => failure = Some(f.to_string()),
                }
            }
        }
        episodes.push(record(index, episode, rows, start_pct, reward_rescored));
    }
    let training: Vec<&EpisodeRecord> = episodes
        .iter()
        .filter(|e| e.phase == Phase::Training)
        .collect();
    RunAnalysis {
        iterations: iterations(&training),
        starts: starts(&training),
        evaluation: evaluation(&episodes, &run.evaluation_metrics),
        episodes,
        reward_failure: failure,
    }
}

fn record(
    index: usize,
    episode: &RunEpisode,
    rows: &[LogRow],
    start_pct: f64,
    reward_rescored: Option<f64>,
) -> EpisodeRecord {
    let status = rows.last().map_or(String::new(), |r| r.status.clone());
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
    mean_progress: f64,
    best_lap_secs: Option<f64>,
    mean_lap_secs: Option<f64>,
}

fn group(episodes: &[&EpisodeRecord]) -> Group {
    let laps: Vec<f64> = episodes.iter().filter_map(|e| e.lap_secs).collect();
    Group {
        episodes: episodes.len(),
        laps_complete: episodes.iter().filter(|e| e.complete()).count(),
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
