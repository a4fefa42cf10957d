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

use std::collections::{BTreeMap, HashMap};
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

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = match self {
            FileKind::Simtrace {
                phase,
                iteration,
                rows,
            } => format!(
                "{} simtrace{}, {rows} rows",
                phase.label(),
                iteration.map_or(String::new(), |i| format!(" (iteration {i})"))
            ),
            FileKind::StepLog {
                phase,
                workers,
                rows,
                steps_used,
            } => format!(
                "{} log, {workers} worker(s), {rows} SIM_TRACE_LOG rows{}",
                phase.label(),
                if *steps_used {
                    ""
                } else {
                    " (the simtrace CSVs were used)"
                }
            ),
            FileKind::Log => "log (facts only)".to_owned(),
            FileKind::Metrics { phase, entries } => {
                format!("{} metrics, {entries} entries", phase.label())
            }
            FileKind::ModelMetadata => "model_metadata.json".to_owned(),
            FileKind::Hyperparameters => "hyperparameters".to_owned(),
            FileKind::RewardFunction => "reward function".to_owned(),
            FileKind::TrainingParams => "training parameters".to_owned(),
            FileKind::NotUsed => "not used".to_owned(),
            FileKind::Unreadable(why) => format!("unreadable: {why}"),
        };
        f.write_str(&text)
    }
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

/// A simtrace CSV read: its rows are already in the reader's rows (so that a large run is
/// never held twice), its episodes are ranges of them.
struct SimtraceFile {
    path: String,
    phase: Phase,
    iteration: Option<usize>,
    episodes: Vec<Range<usize>>,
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
    /// The simtrace CSVs' rows, file after file (the logs' join them at the end, when used).
    rows: Vec<LogRow>,
}

impl RunReader {
    /// Sort one file into the run and read what it holds.
    pub fn add(&mut self, member: Member) {
        if let Some(mut steps) = self.open(member) {
            while !steps.advance(usize::MAX) {}
            self.add_steps(steps);
        }
    }

    /// Sort one file into the run: a file of steps (a simtrace CSV, a log with
    /// `SIM_TRACE_LOG` lines) comes back to be parsed a piece at a time
    /// ([`StepFile::advance`]) and then handed to [`RunReader::add_steps`]; any other file is
    /// read now.
    pub fn open(&mut self, member: Member) -> Option<StepFile> {
        let path = member.path;
        match self.read(&path, member.bytes) {
            Read::Done(kind) => {
                self.files.push(RunFile { path, kind });
                None
            }
            Read::Steps {
                text,
                phase,
                iteration,
                csv,
            } => match StepParser::new(&text, csv) {
                Ok((parser, offset)) => Some(StepFile {
                    line_no: parser.first_line_no(),
                    path,
                    text,
                    phase,
                    iteration,
                    parser,
                    offset,
                }),
                Err(e) => {
                    self.files.push(RunFile {
                        path,
                        kind: FileKind::Unreadable(e.to_string()),
                    });
                    None
                }
            },
        }
    }

    /// A file of steps, parsed: its steps join the run.
    pub fn add_steps(&mut self, file: StepFile) {
        let StepFile {
            path,
            phase,
            iteration,
            parser,
            ..
        } = file;
        let kind = match parser.finish() {
            Err(e) => FileKind::Unreadable(e.to_string()),
            Ok(Parsed::Csv(mut log)) => {
                let rows = log.rows.len();
                self.note_skipped(&path, &log.skipped);
                let offset = self.rows.len();
                let episodes = episode_ranges(&log.rows)
                    .into_iter()
                    .map(|r| offset + r.start..offset + r.end)
                    .collect();
                self.rows.append(&mut log.rows);
                self.simtraces.push(SimtraceFile {
                    path: path.clone(),
                    phase,
                    iteration,
                    episodes,
                });
                FileKind::Simtrace {
                    phase,
                    iteration,
                    rows,
                }
            }
            Ok(Parsed::Workers(workers)) => {
                let rows = workers.iter().map(|w| w.log.rows.len()).sum();
                for worker in &workers {
                    self.note_skipped(&path, &worker.log.skipped);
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
        };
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

    /// Steps read so far.
    pub fn rows_read(&self) -> usize {
        self.rows.len()
    }

    /// Make room for `total` steps in all: a caller that can estimate the run's size saves
    /// the copies a growing list makes (in the browser a copy holds both lists at once).
    pub fn reserve_rows(&mut self, total: usize) {
        self.rows
            .reserve_exact(total.saturating_sub(self.rows.len()));
    }

    /// Whether a run has a use for a file, from its path and its first bytes: text of a kind
    /// it reads (by the name), with no NUL byte in its head (text never has one). The
    /// [`Unpacker`](crate::deepracer::archive::Unpacker) filter: what is turned down is never
    /// held in memory.
    ///
    /// ```
    /// use reward_studio::deepracer::run::RunReader;
    /// assert!(RunReader::wants("logs/robomaker.log", b"[INFO] SIM_TRACE_LOG:"));
    /// assert!(!RunReader::wants("zeros", &[0; 512]));
    /// assert!(!RunReader::wants("model/model.pb", b"\x08\x01"));
    /// ```
    pub fn wants(path: &str, head: &[u8]) -> bool {
        let name = path.rsplit('/').next().unwrap_or(path);
        is_text_kind(&name.to_lowercase()) && !head.contains(&0)
    }

    /// A file the unpacker read past ([`RunReader::wants`] turned it down): listed as not used.
    pub fn add_skipped(&mut self, path: String) {
        self.files.push(RunFile {
            path,
            kind: FileKind::NotUsed,
        });
    }

    fn read(&mut self, path: &str, bytes: Vec<u8>) -> Read {
        let name = path.rsplit('/').next().unwrap_or(path);
        let lower = name.to_lowercase();
        if !is_text_kind(&lower) {
            return Read::Done(FileKind::NotUsed);
        }
        let text = match String::from_utf8(bytes) {
            Ok(text) => text,
            // Logs carry stray bytes (a process's binary output): read as text with
            // replacement characters. Anything else that is not text is not for us.
            Err(e)
                if lower.ends_with(".log")
                    || lower.ends_with(".txt")
                    || lower.ends_with(".csv")
                    || !lower.contains('.') =>
            {
                String::from_utf8_lossy(e.as_bytes()).into_owned()
            }
            Err(_) => return Read::Done(FileKind::NotUsed),
        };
        let phase = Phase::of_path(path);
        if lower.ends_with(".json") {
            return Read::Done(self.read_json(path, &lower, phase, &text));
        }
        if lower.ends_with(".py") {
            if lower == "reward_function.py" || text.contains("def reward_function") {
                self.reward_function.get_or_insert((path.to_owned(), text));
                return Read::Done(FileKind::RewardFunction);
            }
            return Read::Done(FileKind::NotUsed);
        }
        if lower.ends_with(".yaml") || lower.ends_with(".yml") {
            let facts = facts::log_facts(path, &text);
            self.file_facts.merge(facts);
            return Read::Done(FileKind::TrainingParams);
        }
        let trimmed = text.trim_start_matches('\u{feff}').trim_start();
        if trimmed.starts_with("episode,") {
            return Read::Steps {
                text,
                phase,
                iteration: iteration_of(name),
                csv: true,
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
            return Read::Done(if is_log {
                FileKind::Log
            } else {
                FileKind::NotUsed
            });
        }
        Read::Steps {
            text,
            phase,
            iteration: None,
            csv: false,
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
        let mut rows: Vec<LogRow> = std::mem::take(&mut self.rows);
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
                from_simtraces(phase, csvs, &rows, &mut episodes)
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

/// A file name (lower case) of a kind a run's files can be: CSV, log, text, JSON, Python,
/// YAML, or no extension (robomaker's logs).
fn is_text_kind(lower: &str) -> bool {
    [".csv", ".log", ".txt", ".json", ".py", ".yaml", ".yml"]
        .iter()
        .any(|ext| lower.ends_with(ext))
        || !lower.contains('.')
}

/// `12-iteration.csv` → 12.
fn iteration_of(name: &str) -> Option<usize> {
    name.strip_suffix("-iteration.csv")?.parse().ok()
}

/// The episodes of one phase's simtrace CSVs (their rows in `rows`); each folder of them is
/// one worker. Returns the number of workers.
fn from_simtraces(
    phase: Phase,
    mut files: Vec<SimtraceFile>,
    rows: &[LogRow],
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
        for range in file.episodes {
            episodes.push(RunEpisode {
                phase,
                worker,
                iteration: file.iteration,
                episode: rows[range.start].episode,
                rows: range,
            });
        }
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
    let (mut parser, offset) = StepParser::new(text, false)?;
    parser.feed(&text[offset..], parser.first_line_no());
    match parser.finish()? {
        Parsed::Workers(workers) => Ok(workers),
        Parsed::Csv(_) => unreachable!("a parser of logs gives workers"),
    }
}

/// What [`RunReader::read`] made of a file.
enum Read {
    Done(FileKind),
    /// A file of steps, to be parsed.
    Steps {
        text: String,
        phase: Phase,
        iteration: Option<usize>,
        csv: bool,
    },
}

/// A file of steps being parsed a piece at a time: its text is held once, until it is parsed.
pub struct StepFile {
    path: String,
    text: String,
    phase: Phase,
    iteration: Option<usize>,
    parser: StepParser,
    /// Bytes of `text` parsed.
    offset: usize,
    /// The line number of the next line.
    line_no: usize,
}

impl StepFile {
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Parse about `budget_bytes` more (whole lines); `true` once the whole file is parsed.
    pub fn advance(&mut self, budget_bytes: usize) -> bool {
        if self.offset < self.text.len() {
            // Search the bytes: `wanted` may fall inside a multi-byte character, and a '\n'
            // byte never does, so the piece always ends on a character boundary.
            let wanted = self
                .offset
                .saturating_add(budget_bytes.max(1))
                .min(self.text.len());
            let end = self.text.as_bytes()[wanted..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(self.text.len(), |i| wanted + i + 1);
            let piece = &self.text[self.offset..end];
            self.parser.feed(piece, self.line_no);
            self.line_no += piece.lines().count();
            self.offset = end;
        }
        if self.offset >= self.text.len() {
            // Parsed: the text is not needed any more.
            self.text = String::new();
            self.offset = 0;
            return true;
        }
        false
    }

    /// The share of the file parsed, 0 to 1.
    pub fn progress(&self) -> f64 {
        if self.text.is_empty() {
            1.0
        } else {
            self.offset as f64 / self.text.len() as f64
        }
    }
}

/// Steps parsed: a CSV's one log, or a log's lines per worker.
enum Parsed {
    Csv(Log),
    Workers(Vec<WorkerLog>),
}

/// A simtrace CSV's parser, or a log's: one parser per worker prefix, each line routed to its
/// worker's.
struct StepParser {
    template: LogParser,
    csv: bool,
    groups: Vec<(String, LogParser)>,
    /// Each prefix's index in `groups` (a log of many prefixes costs a lookup a line).
    index: HashMap<String, usize>,
    /// Lines whose prefix came after [`MAX_WORKER_PREFIXES`] others: their count and the first.
    overflow: Option<(usize, usize)>,
}

/// The most distinct line prefixes (workers) one log is split into; a line with a further
/// prefix is counted and skipped. DRfC runs a handful of workers.
pub const MAX_WORKER_PREFIXES: usize = 64;

impl StepParser {
    /// The layout, from the text's header (CSV) or its `SIM_TRACE_LOG:` lines, and where the
    /// lines to feed begin.
    fn new(text: &str, csv: bool) -> Result<(Self, usize), LogError> {
        let (template, offset) = LogParser::new(text)?;
        let groups = if csv {
            vec![(String::new(), template.clone())]
        } else {
            Vec::new()
        };
        Ok((
            Self {
                template,
                csv,
                groups,
                index: HashMap::new(),
                overflow: None,
            },
            offset,
        ))
    }

    fn first_line_no(&self) -> usize {
        self.template.first_line_no
    }

    fn feed(&mut self, text: &str, first_line_no: usize) {
        if self.csv {
            self.groups[0].1.feed(text, first_line_no);
            return;
        }
        for (k, line) in text.lines().enumerate() {
            let Some(at) = line
                .find("SIM_TRACE_LOG:")
                .or_else(|| line.find("Training>"))
            else {
                continue;
            };
            let key = worker_key(&line[..at]);
            let i = match self.index.get(&key) {
                Some(&i) => i,
                None if self.groups.len() >= MAX_WORKER_PREFIXES => {
                    let (count, _) = self.overflow.get_or_insert((0, first_line_no + k));
                    *count += 1;
                    continue;
                }
                None => {
                    self.index.insert(key.clone(), self.groups.len());
                    self.groups.push((key, self.template.clone()));
                    self.groups.len() - 1
                }
            };
            self.groups[i].1.feed(line, first_line_no + k);
        }
    }

    fn finish(self) -> Result<Parsed, LogError> {
        if self.csv {
            let (_, parser) = self.groups.into_iter().next().expect("one group");
            return parser.finish().map(Parsed::Csv);
        }
        let mut out: Vec<WorkerLog> = Vec::new();
        let mut first_error = None;
        // Lines of no worker that parsed: a worker whose every step line was malformed, and
        // the prefixes past the limit. Reported with the first worker's, never dropped.
        let mut lost: Vec<SkippedLine> = Vec::new();
        for (key, parser) in self.groups {
            match parser.finish() {
                Ok(log) => out.push(WorkerLog { key, log }),
                // A prefix with only summary lines (another node's) holds no steps.
                Err(e) => {
                    if let LogError::NoRows { skipped } = &e {
                        lost.extend(skipped.iter().map(|s| SkippedLine {
                            line: s.line,
                            reason: format!(
                                "{} (of the worker {key:?}, none of whose step lines reads)",
                                s.reason
                            ),
                        }));
                    }
                    first_error.get_or_insert(e);
                }
            }
        }
        if let Some((count, line)) = self.overflow {
            lost.push(SkippedLine {
                line,
                reason: format!(
                    "this line and {} more carry a line prefix after the first \
                     {MAX_WORKER_PREFIXES} (one worker each): skipped",
                    count - 1
                ),
            });
        }
        if out.is_empty() {
            return Err(match first_error {
                Some(LogError::NoRows { .. }) | None if !lost.is_empty() => {
                    LogError::NoRows { skipped: lost }
                }
                other => other.unwrap_or(LogError::NotALog),
            });
        }
        // The worker number the summaries state, else the prefix, orders the workers.
        out.sort_by(|a, b| (a.stated_worker(), &a.key).cmp(&(b.stated_worker(), &b.key)));
        out[0].log.skipped.extend(lost);
        Ok(Parsed::Workers(out))
    }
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
