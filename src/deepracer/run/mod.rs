//! A whole training or evaluation run, as downloaded: the members of its archive (or the files
//! and folders a user picked) sorted into what they are — simtrace CSVs by phase, worker and
//! iteration; robomaker / simulation logs, split by worker when several are interleaved; the
//! SageMaker log; metrics JSON; `model_metadata.json`, `hyperparameters.json`,
//! `reward_function.py` — and assembled into the run's episodes and facts.
//!
//! Steps come from the simtrace CSVs when the run has them (full precision), else from the
//! logs' `SIM_TRACE_LOG` lines; the logs always give the facts ([`facts`]).
//!
//! ```
//! use reward_studio::deepracer::archive::Member;
//! use reward_studio::deepracer::run::{Phase, RunReader};
//! let csv = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"),
//!     "/../shared/logs/console-training-simtrace-2-iteration.csv")).unwrap();
//! let mut reader = RunReader::default();
//! reader.add(Member { path: "training-simtrace/2-iteration.csv".into(), bytes: csv });
//! let run = reader.finish().unwrap();
//! assert_eq!(run.episodes.len(), 20); // episodes 40–59
//! assert!(run.episodes.iter().all(|e| e.phase == Phase::Training && e.iteration == Some(2)));
//! ```

pub mod facts;
pub mod track_match;

use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;

use crate::deepracer::action_space::ModelMetadata;
use crate::deepracer::archive::{ArchiveError, Member};
use crate::deepracer::simtrace::{
    EpisodeSummary, Log, LogError, LogParser, LogRow, SkippedLine, episode_ranges,
};

pub use facts::{MetricsEntry, RunFacts};

/// Training episodes, or evaluation trials.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase {
    Training,
    Evaluation,
}

impl Phase {
    pub fn label(self) -> &'static str {
        match self {
            Self::Training => "training",
            Self::Evaluation => "evaluation",
        }
    }

    /// From a path: `evaluation` anywhere in it (`sim-trace/evaluation/…`,
    /// `…-evaluation-…-simulation.log`) is an evaluation, anything else training.
    fn of_path(path: &str) -> Self {
        if path.to_lowercase().contains("evaluation") {
            Self::Evaluation
        } else {
            Self::Training
        }
    }
}

/// What one file of the run was, and what was read from it.
#[derive(Clone, Debug, PartialEq)]
pub enum FileKind {
    /// A simtrace CSV (`N-iteration.csv`).
    Simtrace {
        phase: Phase,
        iteration: Option<usize>,
        rows: usize,
    },
    /// A robomaker or simulation log with `SIM_TRACE_LOG` lines; `steps_used` when its rows
    /// are the run's steps (no simtrace CSV of its phase).
    StepLog {
        phase: Phase,
        workers: usize,
        rows: usize,
        steps_used: bool,
    },
    /// A log without steps (SageMaker's, say): read for facts.
    Log,
    Metrics {
        phase: Phase,
        entries: usize,
    },
    ModelMetadata,
    Hyperparameters,
    RewardFunction,
    /// `training_params.yaml`: the job's parameters.
    TrainingParams,
    /// Not a file the analysis reads (a checkpoint, a video…).
    NotUsed,
    /// A file the analysis would read, with why it could not.
    Unreadable(String),
}

/// One file of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFile {
    pub path: String,
    pub kind: FileKind,
}

/// One episode: a run of rows of one worker with the same episode number.
#[derive(Clone, Debug, PartialEq)]
pub struct RunEpisode {
    pub phase: Phase,
    /// 0-based, in the order the workers' files or log prefixes sort.
    pub worker: usize,
    /// The training iteration (the simtrace file's, or the log's `Training iteration=`).
    pub iteration: Option<usize>,
    /// As logged.
    pub episode: i64,
    /// Into [`Run::rows`].
    pub rows: Range<usize>,
}

/// A run read from its files.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub facts: RunFacts,
    pub files: Vec<RunFile>,
    /// Every step, episode after episode (training first, then evaluation).
    pub rows: Vec<LogRow>,
    pub episodes: Vec<RunEpisode>,
    /// Training workers.
    pub workers: usize,
    pub training_metrics: Vec<MetricsEntry>,
    pub evaluation_metrics: Vec<MetricsEntry>,
    /// Malformed lines, by file.
    pub skipped: Vec<(String, SkippedLine)>,
    /// `reward_function.py` when the run holds it: (path, code).
    pub reward_function: Option<(String, String)>,
}

impl Run {
    pub fn episodes_of(&self, phase: Phase) -> impl Iterator<Item = &RunEpisode> {
        self.episodes.iter().filter(move |e| e.phase == phase)
    }

    pub fn rows_of(&self, episode: &RunEpisode) -> &[LogRow] {
        &self.rows[episode.rows.clone()]
    }
}

/// Why the files are not a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunError {
    /// What each file was.
    pub files: Vec<RunFile>,
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "no steps: no simtrace CSV and no log with SIM_TRACE_LOG lines among {} file(s)",
            self.files.len()
        )?;
        for file in self.files.iter().take(8) {
            if let FileKind::Unreadable(why) = &file.kind {
                write!(f, "; {}: {why}", file.path)?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for RunError {}

/// A simtrace CSV read.
struct SimtraceFile {
    path: String,
    phase: Phase,
    iteration: Option<usize>,
    log: Log,
}

struct StepLogFile {
    phase: Phase,
    file_index: usize,
    workers: Vec<WorkerLog>,
}

/// The files of a run, added one at a time ([`RunReader::add`]), then assembled
/// ([`RunReader::finish`]).
#[derive(Default)]
pub struct RunReader {
    files: Vec<RunFile>,
    simtraces: Vec<SimtraceFile>,
    step_logs: Vec<StepLogFile>,
    /// Facts from model_metadata.json / hyperparameters.json / YAML (they outrank the logs').
    file_facts: RunFacts,
    /// Facts from the logs, by phase: the training job's outrank its evaluations' (an
    /// evaluation's log prints the simulator's default hyperparameters, not the job's).
    log_facts: [RunFacts; 2],
    training_metrics: Vec<MetricsEntry>,
    evaluation_metrics: Vec<MetricsEntry>,
    skipped: Vec<(String, SkippedLine)>,
    reward_function: Option<(String, String)>,
}

impl RunReader {
    /// Sort one file into the run and read what it holds.
    pub fn add(&mut self, member: Member) {
        let path = member.path;
        let kind = self.read(&path, member.bytes);
        self.files.push(RunFile { path, kind });
    }

    /// An archive that stopped being readable part way: noted in the file list.
    pub fn add_error(&mut self, error: &ArchiveError) {
        self.files.push(RunFile {
            path: error.archive.clone(),
            kind: FileKind::Unreadable(error.problem.clone()),
        });
    }

    /// Files read so far.
    pub fn files(&self) -> &[RunFile] {
        &self.files
    }

    fn read(&mut self, path: &str, bytes: Vec<u8>) -> FileKind {
        let name = path.rsplit('/').next().unwrap_or(path);
        let lower = name.to_lowercase();
        let text_kind = lower.ends_with(".csv")
            || lower.ends_with(".log")
            || lower.ends_with(".txt")
            || lower.ends_with(".json")
            || lower.ends_with(".py")
            || lower.ends_with(".yaml")
            || lower.ends_with(".yml")
            || !lower.contains('.');
        if !text_kind {
            return FileKind::NotUsed;
        }
        let Ok(text) = String::from_utf8(bytes) else {
            return if lower.ends_with(".csv") || lower.ends_with(".log") {
                FileKind::Unreadable("not UTF-8 text".to_owned())
            } else {
                FileKind::NotUsed
            };
        };
        let phase = Phase::of_path(path);
        if lower.ends_with(".json") {
            return self.read_json(path, &lower, phase, &text);
        }
        if lower.ends_with(".py") {
            if lower == "reward_function.py" || text.contains("def reward_function") {
                self.reward_function.get_or_insert((path.to_owned(), text));
                return FileKind::RewardFunction;
            }
            return FileKind::NotUsed;
        }
        if lower.ends_with(".yaml") || lower.ends_with(".yml") {
            let facts = facts::log_facts(path, &text);
            self.file_facts.merge(facts);
            return FileKind::TrainingParams;
        }
        let trimmed = text.trim_start_matches('\u{feff}').trim_start();
        if trimmed.starts_with("episode,") {
            return match crate::deepracer::simtrace::parse_log(&text) {
                Ok(log) => {
                    let rows = log.rows.len();
                    let iteration = iteration_of(name);
                    self.note_skipped(path, &log.skipped);
                    self.simtraces.push(SimtraceFile {
                        path: path.to_owned(),
                        phase,
                        iteration,
                        log,
                    });
                    FileKind::Simtrace {
                        phase,
                        iteration,
                        rows,
                    }
                }
                Err(e) => FileKind::Unreadable(e.to_string()),
            };
        }
        // A log: its facts, and its steps split by worker. Its phase: its path, else its
        // JOB_TYPE.
        let phase = if phase == Phase::Training && text.contains("JOB_TYPE: EVALUATION") {
            Phase::Evaluation
        } else {
            phase
        };
        let facts = facts::log_facts(path, &text);
        self.log_facts[phase as usize].merge(facts);
        if !text.contains("SIM_TRACE_LOG:") {
            let is_log = lower.ends_with(".log") || lower.ends_with(".txt");
            return if is_log {
                FileKind::Log
            } else {
                FileKind::NotUsed
            };
        }
        match split_by_worker(&text) {
            Ok(workers) => {
                let rows = workers.iter().map(|w| w.log.rows.len()).sum();
                for worker in &workers {
                    self.note_skipped(path, &worker.log.skipped);
                }
                let count = workers.len();
                self.step_logs.push(StepLogFile {
                    phase,
                    file_index: self.files.len(),
                    workers,
                });
                FileKind::StepLog {
                    phase,
                    workers: count,
                    rows,
                    steps_used: false,
                }
            }
            Err(e) => FileKind::Unreadable(e.to_string()),
        }
    }

    fn read_json(&mut self, path: &str, lower: &str, phase: Phase, text: &str) -> FileKind {
        if text.contains("\"metrics\"") {
            return match facts::read_metrics(text) {
                Ok(entries) => {
                    let count = entries.len();
                    let entries_phase = if phase == Phase::Evaluation
                        || entries
                            .iter()
                            .all(|e| e.phase.is_none() && e.episode.is_none())
                    {
                        Phase::Evaluation
                    } else {
                        Phase::Training
                    };
                    match entries_phase {
                        Phase::Training => self.training_metrics.extend(entries),
                        Phase::Evaluation => self.evaluation_metrics.extend(entries),
                    }
                    self.file_facts.merge(RunFacts {
                        started: facts::date_in_path(path),
                        ..RunFacts::default()
                    });
                    FileKind::Metrics {
                        phase: entries_phase,
                        entries: count,
                    }
                }
                Err(e) => FileKind::Unreadable(e),
            };
        }
        if text.contains("\"action_space\"") {
            return match ModelMetadata::from_json(path, text) {
                Ok(metadata) => {
                    self.file_facts.merge(RunFacts {
                        action_space: Some(metadata.action_space),
                        action_space_from: Some(path.to_owned()),
                        algorithm: Some(metadata.training_algorithm.label().to_owned()),
                        ..RunFacts::default()
                    });
                    FileKind::ModelMetadata
                }
                Err(e) => FileKind::Unreadable(e.problem),
            };
        }
        if lower.contains("hyperparameters") || text.contains("\"batch_size\"") {
            return match serde_json::from_str::<BTreeMap<String, serde_json::Value>>(text) {
                Ok(map) => {
                    self.file_facts.merge(RunFacts {
                        hyperparameters: map,
                        ..RunFacts::default()
                    });
                    FileKind::Hyperparameters
                }
                Err(e) => FileKind::Unreadable(format!("not a JSON object: {e}")),
            };
        }
        FileKind::NotUsed
    }

    fn note_skipped(&mut self, path: &str, skipped: &[SkippedLine]) {
        self.skipped
            .extend(skipped.iter().map(|s| (path.to_owned(), s.clone())));
    }

    /// The run: its episodes from the simtrace CSVs of each phase, or else from its logs.
    pub fn finish(mut self) -> Result<Run, RunError> {
        let mut rows: Vec<LogRow> = Vec::new();
        let mut episodes: Vec<RunEpisode> = Vec::new();
        let mut workers = 0;
        let per_iteration = self
            .file_facts
            .hyperparameters
            .get("num_episodes_between_training")
            .or_else(|| {
                self.log_facts[Phase::Training as usize]
                    .hyperparameters
                    .get("num_episodes_between_training")
            })
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(20)
            .max(1) as usize;
        for phase in [Phase::Training, Phase::Evaluation] {
            let mut csvs: Vec<SimtraceFile> = Vec::new();
            let mut rest = Vec::new();
            for file in self.simtraces.drain(..) {
                if file.phase == phase {
                    csvs.push(file);
                } else {
                    rest.push(file);
                }
            }
            self.simtraces = rest;
            let phase_workers = if !csvs.is_empty() {
                from_simtraces(phase, csvs, &mut rows, &mut episodes)
            } else {
                let mut count = 0;
                for file in self.step_logs.iter_mut().filter(|f| f.phase == phase) {
                    if let Some(RunFile {
                        kind: FileKind::StepLog { steps_used, .. },
                        ..
                    }) = self.files.get_mut(file.file_index)
                    {
                        *steps_used = true;
                    }
                    let logs = std::mem::take(&mut file.workers);
                    let in_file = logs.len();
                    let per_worker = per_iteration.div_ceil(in_file).max(1);
                    for (k, worker) in logs.into_iter().enumerate() {
                        from_log(
                            phase,
                            count + k,
                            worker.log,
                            per_worker,
                            &mut rows,
                            &mut episodes,
                        );
                    }
                    count += in_file;
                }
                count
            };
            if phase == Phase::Training {
                workers = phase_workers;
            }
        }
        if episodes.is_empty() {
            return Err(RunError { files: self.files });
        }
        let mut facts = self.file_facts;
        for phase_facts in self.log_facts {
            facts.merge(phase_facts);
        }
        Ok(Run {
            facts,
            files: self.files,
            rows,
            episodes,
            workers,
            training_metrics: self.training_metrics,
            evaluation_metrics: self.evaluation_metrics,
            skipped: self.skipped,
            reward_function: self.reward_function,
        })
    }
}

/// `12-iteration.csv` → 12.
fn iteration_of(name: &str) -> Option<usize> {
    name.strip_suffix("-iteration.csv")?.parse().ok()
}

/// The episodes of one phase's simtrace CSVs; each folder of them is one worker. Returns the
/// number of workers.
fn from_simtraces(
    phase: Phase,
    mut files: Vec<SimtraceFile>,
    rows: &mut Vec<LogRow>,
    episodes: &mut Vec<RunEpisode>,
) -> usize {
    let folder = |path: &str| path.rsplit_once('/').map_or("", |(dir, _)| dir).to_owned();
    files.sort_by(|a, b| {
        (folder(&a.path), a.iteration, &a.path).cmp(&(folder(&b.path), b.iteration, &b.path))
    });
    let mut folders: Vec<String> = files.iter().map(|f| folder(&f.path)).collect();
    folders.dedup();
    for file in files {
        let worker = folders
            .iter()
            .position(|f| *f == folder(&file.path))
            .unwrap_or(0);
        push_episodes(phase, worker, file.log.rows, rows, episodes, |_| {
            file.iteration
        });
    }
    folders.len()
}

/// One worker's episodes from a log; the iteration from its `Training>` lines, else from the
/// episode number and the episodes each worker drives per iteration.
fn from_log(
    phase: Phase,
    worker: usize,
    log: Log,
    per_iteration: usize,
    rows: &mut Vec<LogRow>,
    episodes: &mut Vec<RunEpisode>,
) {
    let by_episode: BTreeMap<i64, i64> = log
        .summaries
        .iter()
        .filter_map(|s: &EpisodeSummary| Some((s.episode - 1, s.iteration?)))
        .collect();
    let iteration = |episode: i64| -> Option<usize> {
        if phase == Phase::Evaluation {
            return None;
        }
        match by_episode.get(&episode) {
            Some(&i) => usize::try_from(i).ok(),
            None if by_episode.is_empty() => {
                usize::try_from(episode).ok().map(|e| e / per_iteration)
            }
            None => None,
        }
    };
    push_episodes(phase, worker, log.rows, rows, episodes, iteration);
}

fn push_episodes(
    phase: Phase,
    worker: usize,
    file_rows: Vec<LogRow>,
    rows: &mut Vec<LogRow>,
    episodes: &mut Vec<RunEpisode>,
    iteration: impl Fn(i64) -> Option<usize>,
) {
    let offset = rows.len();
    for range in episode_ranges(&file_rows) {
        let episode = file_rows[range.start].episode;
        episodes.push(RunEpisode {
            phase,
            worker,
            iteration: iteration(episode),
            episode,
            rows: offset + range.start..offset + range.end,
        });
    }
    rows.extend(file_rows);
}

/// A log's `SIM_TRACE_LOG` and `Training>` lines parsed per worker: lines belong to the worker
/// whose prefix (the text before the marker, timestamps left out) they carry. A log of one
/// worker is one group whatever its prefix.
///
/// ```
/// use reward_studio::deepracer::run::split_by_worker;
/// let line = |w: u8, step: u8| format!("robomaker-{w} | SIM_TRACE_LOG:0,{step},3.0,0.7,0.0,\
///     0.0,1.0,0,1.0,False,True,{step}.0,1,17.7,{step}.0,in_progress,0.0\n");
/// let text = [line(1, 1), line(2, 1), line(1, 2), line(2, 2), line(2, 3)].concat();
/// let workers = split_by_worker(&text).unwrap();
/// let counts: Vec<usize> = workers.iter().map(|w| w.log.rows.len()).collect();
/// assert_eq!(counts, [2, 3]);
/// assert_eq!(workers[1].log.rows[2].line, 5); // line numbers are the file's
/// ```
pub fn split_by_worker(text: &str) -> Result<Vec<WorkerLog>, LogError> {
    let (template, _) = LogParser::new(text)?;
    let mut groups: Vec<(String, LogParser)> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let Some(at) = line
            .find("SIM_TRACE_LOG:")
            .or_else(|| line.find("Training>"))
        else {
            continue;
        };
        let key = worker_key(&line[..at]);
        let parser = match groups.iter_mut().position(|(g, _)| *g == key) {
            Some(i) => &mut groups[i].1,
            None => {
                groups.push((key, template.clone()));
                &mut groups.last_mut().expect("pushed").1
            }
        };
        parser.feed(line, k + 1);
    }
    let mut out: Vec<WorkerLog> = Vec::new();
    let mut first_error = None;
    for (key, parser) in groups {
        match parser.finish() {
            Ok(log) => out.push(WorkerLog { key, log }),
            // A prefix with only summary lines (another node's) holds no steps.
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    if out.is_empty() {
        return Err(first_error.unwrap_or(LogError::NotALog));
    }
    // The worker number the summaries state, else the prefix, orders the workers.
    out.sort_by(|a, b| (a.stated_worker(), &a.key).cmp(&(b.stated_worker(), &b.key)));
    Ok(out)
}

/// One worker's part of a log.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkerLog {
    /// The prefix its lines share, timestamps left out.
    pub key: String,
    pub log: Log,
}

impl WorkerLog {
    /// `Worker=W` of its summary lines, when they all say the same.
    fn stated_worker(&self) -> Option<i64> {
        let first = self.log.summaries.first()?.worker;
        self.log
            .summaries
            .iter()
            .all(|s| s.worker == first)
            .then_some(first)
    }
}

/// A line's prefix less its timestamps: the whitespace-separated tokens more than half digits
/// are left out (`2026-03-06T20:36:57.936Z`, `[1659517639.22]`), names stay (`robomaker-1`,
/// `[agent-9]`).
fn worker_key(prefix: &str) -> String {
    prefix
        .split_whitespace()
        .filter(|token| {
            let digits = token.chars().filter(char::is_ascii_digit).count();
            digits * 2 <= token.chars().count()
        })
        .collect::<Vec<_>>()
        .join(" ")
}
