//! Reading DeepRacer step logs: simtrace CSVs (17, 18 or 19 columns, laid out by their header)
//! and robomaker / simulation logs (`SIM_TRACE_LOG:` lines behind any prefix; 15, 17, 18 or
//! 19 fields; the legacy 15-field form in radians). DEEPRACER.md §10.
//!
//! Logged values are kept exactly as logged (parsed to `f64`); a malformed line is reported
//! with its line number and skipped, never silently.
//!
//! ```
//! use reward_studio::deepracer::simtrace::{parse_log, Action};
//! let text = "episode,steps,X,Y,yaw,steer,throttle,action,reward,done,all_wheels_on_track,\
//! progress,closest_waypoint,track_len,tstamp,episode_status,pause_duration\n\
//! 0,1.0,3.19,0.68,0.18,-30.0,1.0,0,0.0,False,True,0.79,1,17.7,6.2,prepare,0.0\n";
//! let log = parse_log(text).unwrap();
//! assert_eq!(log.rows.len(), 1);
//! assert_eq!(log.rows[0].action, Action::Index(0));
//! assert_eq!(log.rows[0].status, "prepare");
//! ```

use std::fmt;

/// The action column: a discrete index, or `[steer speed]` of a continuous action space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    Index(usize),
    Continuous { steering_deg: f64, speed_mps: f64 },
}

/// One step of a log, as logged.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRow {
    /// 1-based line number in the file.
    pub line: usize,
    pub episode: i64,
    pub steps: f64,
    /// The front point P (m).
    pub x_m: f64,
    pub y_m: f64,
    /// Body yaw in degrees (legacy radians are converted).
    pub yaw_deg: f64,
    /// Commanded steering (degrees, unclipped).
    pub steering_deg: f64,
    /// Commanded speed (m/s, unclipped).
    pub speed_mps: f64,
    pub action: Action,
    pub reward: f64,
    pub done: bool,
    pub all_wheels_on_track: bool,
    pub progress: f64,
    pub closest_waypoint: usize,
    pub track_len_m: f64,
    /// Sim seconds at the end of the step (wall time in legacy logs).
    pub tstamp_secs: f64,
    /// `prepare`, `in_progress`, `off_track`, `lap_complete`, … (empty in legacy logs).
    pub status: LogStatus,
    pub pause_duration_secs: f64,
    pub obstacle_crash_counter: Option<i64>,
    pub wall_clock_secs: Option<f64>,
}

impl LogRow {
    /// Rows the simulator never passes to the reward function.
    pub fn is_prepare_or_pause(&self) -> bool {
        self.status == "prepare" || self.status == "pause"
    }
}

/// A logged `episode_status`: the statuses DeepRacer writes are kept without an allocation
/// each (a million-row run holds a million of them); any other text as it was logged.
///
/// ```
/// use reward_studio::deepracer::simtrace::LogStatus;
/// assert_eq!(LogStatus::new("off_track"), "off_track");
/// assert_eq!(&*LogStatus::new("warming_up"), "warming_up");
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LogStatus {
    Known(&'static str),
    Other(Box<str>),
}

/// The statuses of DEEPRACER.md §10 (and the empty one of legacy logs).
const KNOWN_STATUSES: [&str; 9] = [
    "prepare",
    "in_progress",
    "off_track",
    "lap_complete",
    "reversed",
    "crashed",
    "immobilized",
    "pause",
    "",
];

impl LogStatus {
    pub fn new(text: &str) -> Self {
        match KNOWN_STATUSES.iter().find(|k| **k == text) {
            Some(known) => Self::Known(known),
            None => Self::Other(text.into()),
        }
    }

    pub fn as_str(&self) -> &str {
        match self {
            Self::Known(s) => s,
            Self::Other(s) => s,
        }
    }
}

impl std::ops::Deref for LogStatus {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl PartialEq<&str> for LogStatus {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<str> for LogStatus {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl fmt::Display for LogStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The rows of each episode: maximal runs of consecutive rows with the same episode number.
///
/// ```
/// # use reward_studio::deepracer::simtrace::{episode_ranges, parse_log};
/// # let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"),
/// #     "/../shared/logs/console-evaluation-simtrace-0-iteration.csv")).unwrap();
/// let log = parse_log(&text).unwrap();
/// let ranges = episode_ranges(&log.rows);
/// assert_eq!(ranges.len(), 3);
/// assert_eq!(ranges.last().unwrap().end, log.rows.len());
/// ```
pub fn episode_ranges(rows: &[LogRow]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < rows.len() {
        let episode = rows[start].episode;
        let end = rows[start..]
            .iter()
            .position(|r| r.episode != episode)
            .map_or(rows.len(), |n| start + n);
        out.push(start..end);
        start = end;
    }
    out
}

/// A `Training> … Worker=W, Episode=E, Total reward=R, Steps=S, …` summary line.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeSummary {
    pub line: usize,
    pub worker: i64,
    /// Simtrace episode + 1.
    pub episode: i64,
    pub total_reward: f64,
    /// Cumulative step count of the worker.
    pub cumulative_steps: i64,
    /// `Training iteration=N`: the policy iteration the episode was driven by.
    pub iteration: Option<i64>,
}

/// Which layout the file had.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// A simtrace CSV with a header of this many columns.
    SimtraceCsv { columns: usize },
    /// `SIM_TRACE_LOG:` lines in a robomaker or simulation log.
    SimTraceLog,
}

/// A line that could not be read, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct SkippedLine {
    pub line: usize,
    pub reason: String,
}

impl fmt::Display for SkippedLine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.reason)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    pub format: LogFormat,
    pub rows: Vec<LogRow>,
    pub summaries: Vec<EpisodeSummary>,
    /// Malformed lines, reported and skipped.
    pub skipped: Vec<SkippedLine>,
}

/// Why a file is not a log at all.
#[derive(Clone, Debug, PartialEq)]
pub enum LogError {
    Empty,
    /// Neither a simtrace header nor any `SIM_TRACE_LOG:` line.
    NotALog,
    /// A CSV header without a required column.
    MissingColumn(&'static str),
    /// Every step line was malformed; the first reasons are kept.
    NoRows {
        skipped: Vec<SkippedLine>,
    },
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "the file is empty"),
            Self::NotALog => write!(
                f,
                "not a DeepRacer log: no simtrace header (episode,steps,X,Y,…) and no \
                 SIM_TRACE_LOG: lines"
            ),
            Self::MissingColumn(c) => write!(f, "the simtrace header has no {c:?} column"),
            Self::NoRows { skipped } => {
                write!(f, "no readable step rows")?;
                if let Some(first) = skipped.first() {
                    write!(f, " ({first}")?;
                    if skipped.len() > 1 {
                        write!(f, ", and {} more", skipped.len() - 1)?;
                    }
                    write!(f, ")")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for LogError {}

/// The largest episode number a row may carry. A worker's episodes are numbered from 0, and
/// replaying a log makes a round-robin start for every number up to the largest
/// ([`crate::sim::replay::round_robin_starts`]): a day of training is some thousands of
/// episodes a worker, so a million is far above any real run and costs 8 MB of starts.
pub const MAX_EPISODE: i64 = 1_000_000;

/// The 17 columns every simtrace layout starts with, in order.
const COLUMNS_17: [&str; 17] = [
    "episode",
    "steps",
    "X",
    "Y",
    "yaw",
    "steer",
    "throttle",
    "action",
    "reward",
    "done",
    "all_wheels_on_track",
    "progress",
    "closest_waypoint",
    "track_len",
    "tstamp",
    "episode_status",
    "pause_duration",
];

/// Parse a simtrace CSV or a log with `SIM_TRACE_LOG:` lines, detected from the content.
pub fn parse_log(text: &str) -> Result<Log, LogError> {
    let (mut parser, start) = LogParser::new(text)?;
    parser.feed(&text[start..], parser.first_line_no);
    parser.finish()
}

/// A log parsed a piece at a time (so that a large file can show progress and be cancelled):
/// [`LogParser::new`] reads the layout, then [`LogParser::feed`] takes whole lines in order.
///
/// ```
/// use reward_studio::deepracer::simtrace::{LogParser, parse_log};
/// let text = "episode,steps,X,Y,yaw,steer,throttle,action,reward,done,all_wheels_on_track,\
///     progress,closest_waypoint,track_len,tstamp,episode_status,pause_duration\n\
///     0,1,3.0,0.7,0.0,0.0,0.0,0,0.0,False,True,0.5,1,17.7,1.0,prepare,0.0\n\
///     0,2,3.1,0.7,0.0,0.0,1.0,0,1.0,False,True,1.0,1,17.7,1.1,in_progress,0.0\n";
/// let (mut parser, start) = LogParser::new(text).unwrap();
/// let body = &text[start..];
/// let cut = body.find('\n').unwrap() + 1; // two pieces, each of whole lines
/// parser.feed(&body[..cut], 2);
/// parser.feed(&body[cut..], 3);
/// assert_eq!(parser.finish().unwrap(), parse_log(text).unwrap());
/// ```
#[derive(Clone, Debug)]
pub struct LogParser {
    layout: Layout,
    /// The line number (1-based) of the first line after the header.
    pub first_line_no: usize,
    rows: Vec<LogRow>,
    summaries: Vec<EpisodeSummary>,
    skipped: Vec<SkippedLine>,
}

#[derive(Clone, Debug)]
enum Layout {
    Csv {
        columns: usize,
        index: [usize; 17],
        crash: Option<usize>,
        wall: Option<usize>,
    },
    SimTraceLog,
}

impl LogParser {
    /// The layout, from the header (or from the presence of `SIM_TRACE_LOG:` lines), and the
    /// byte offset in `text` where the lines to feed begin.
    pub fn new(text: &str) -> Result<(Self, usize), LogError> {
        let bom = if text.starts_with('\u{feff}') {
            '\u{feff}'.len_utf8()
        } else {
            0
        };
        let body = &text[bom..];
        if body.trim().is_empty() {
            return Err(LogError::Empty);
        }
        let header = body.lines().next().unwrap_or_default();
        let (layout, start, first_line_no) = if header.trim().starts_with("episode,") {
            let names: Vec<&str> = header.trim().split(',').map(str::trim).collect();
            let mut index = [0usize; 17];
            for (k, name) in COLUMNS_17.iter().enumerate() {
                index[k] = names
                    .iter()
                    .position(|n| n == name)
                    .ok_or(LogError::MissingColumn(name))?;
            }
            let layout = Layout::Csv {
                columns: names.len(),
                index,
                crash: names.iter().position(|n| *n == "obstacle_crash_counter"),
                wall: names.iter().position(|n| *n == "wall_clock"),
            };
            let after_header = body.find('\n').map_or(body.len(), |i| i + 1);
            (layout, bom + after_header, 2)
        } else if body.contains("SIM_TRACE_LOG:") {
            (Layout::SimTraceLog, bom, 1)
        } else {
            return Err(LogError::NotALog);
        };
        let parser = Self {
            layout,
            first_line_no,
            rows: Vec::new(),
            summaries: Vec::new(),
            skipped: Vec::new(),
        };
        Ok((parser, start))
    }

    /// Whole lines, the first of them being line `first_line_no` of the file.
    pub fn feed(&mut self, text: &str, first_line_no: usize) {
        for (k, line) in text.lines().enumerate() {
            self.line(first_line_no + k, line);
        }
    }

    /// Rows read so far.
    pub fn rows_read(&self) -> usize {
        self.rows.len()
    }

    pub fn finish(self) -> Result<Log, LogError> {
        let format = match self.layout {
            Layout::Csv { columns, .. } => LogFormat::SimtraceCsv { columns },
            Layout::SimTraceLog => LogFormat::SimTraceLog,
        };
        finish(format, self.rows, self.summaries, self.skipped)
    }

    fn line(&mut self, line_no: usize, line: &str) {
        let parsed = match &self.layout {
            Layout::Csv {
                columns,
                index,
                crash,
                wall,
            } => {
                let line = line.trim();
                if line.is_empty() {
                    return;
                }
                let fields: Vec<&str> = line.split(',').collect();
                if fields.len() != *columns {
                    Err(format!(
                        "{} fields, the header has {columns} columns",
                        fields.len()
                    ))
                } else {
                    let ordered: Vec<&str> = index.iter().map(|&k| fields[k]).collect();
                    let extra = Extra {
                        crash: crash.map(|k| fields[k]),
                        wall: wall.map(|k| fields[k]),
                    };
                    row_from_fields(line_no, &ordered, extra, false)
                }
            }
            Layout::SimTraceLog => {
                if let Some(at) = line.find("SIM_TRACE_LOG:") {
                    let payload = line[at + "SIM_TRACE_LOG:".len()..].trim();
                    let fields: Vec<&str> = payload.split(',').collect();
                    match fields.len() {
                        15 => legacy_row(line_no, &fields),
                        17..=19 => {
                            let extra = Extra {
                                crash: fields.get(17).copied(),
                                wall: fields.get(18).copied(),
                            };
                            row_from_fields(line_no, &fields[..17], extra, false)
                        }
                        n => Err(format!(
                            "SIM_TRACE_LOG line with {n} fields (expected 15, 17, 18 or 19)"
                        )),
                    }
                } else if let Some(at) = line.find("Training>") {
                    match summary(line_no, &line[at..]) {
                        Some(s) => self.summaries.push(s),
                        None => self.skipped.push(SkippedLine {
                            line: line_no,
                            reason: "unreadable Training> summary line".to_owned(),
                        }),
                    }
                    return;
                } else {
                    return;
                }
            }
        };
        match parsed {
            Ok(row) => self.rows.push(row),
            Err(reason) => self.skipped.push(SkippedLine {
                line: line_no,
                reason,
            }),
        }
    }
}

fn finish(
    format: LogFormat,
    rows: Vec<LogRow>,
    summaries: Vec<EpisodeSummary>,
    skipped: Vec<SkippedLine>,
) -> Result<Log, LogError> {
    if rows.is_empty() {
        return Err(LogError::NoRows { skipped });
    }
    Ok(Log {
        format,
        rows,
        summaries,
        skipped,
    })
}

/// The columns after the first 17, when present.
#[derive(Clone, Copy, Default)]
struct Extra<'a> {
    crash: Option<&'a str>,
    wall: Option<&'a str>,
}

/// Build a row from the 17 standard fields in CSV order.
fn row_from_fields(
    line: usize,
    f: &[&str],
    extra: Extra<'_>,
    legacy_radians: bool,
) -> Result<LogRow, String> {
    let num = |k: usize| -> Result<f64, String> {
        let s = f[k].trim();
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{} is {s:?}, expected a finite number", COLUMNS_17[k]))
    };
    let int = |k: usize| -> Result<i64, String> {
        let s = f[k].trim();
        s.parse::<i64>()
            .ok()
            .or_else(|| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.fract() == 0.0 && v.abs() < 1e15)
                    .map(|v| v as i64)
            })
            .ok_or_else(|| format!("{} is {s:?}, expected a whole number", COLUMNS_17[k]))
    };
    let boolean = |k: usize| -> Result<bool, String> {
        match f[k].trim() {
            "True" | "true" | "1" => Ok(true),
            "False" | "false" | "0" => Ok(false),
            s => Err(format!(
                "{} is {s:?}, expected True or False",
                COLUMNS_17[k]
            )),
        }
    };
    let mut yaw_deg = num(4)?;
    let mut steering_deg = num(5)?;
    if legacy_radians {
        yaw_deg = yaw_deg.to_degrees();
        steering_deg = steering_deg.to_degrees();
    }
    let closest = int(12)?;
    let episode = int(0)?;
    if episode > MAX_EPISODE {
        return Err(format!(
            "episode is {episode}, more than the {MAX_EPISODE} a log can number"
        ));
    }
    Ok(LogRow {
        line,
        episode,
        steps: num(1)?,
        x_m: num(2)?,
        y_m: num(3)?,
        yaw_deg,
        steering_deg,
        speed_mps: num(6)?,
        action: parse_action(f[7])?,
        reward: num(8)?,
        done: boolean(9)?,
        all_wheels_on_track: boolean(10)?,
        progress: num(11)?,
        closest_waypoint: usize::try_from(closest)
            .map_err(|_| format!("closest_waypoint is {closest}, expected ≥ 0"))?,
        track_len_m: num(13)?,
        tstamp_secs: num(14)?,
        status: LogStatus::new(f[15].trim()),
        pause_duration_secs: if f[16].trim().is_empty() {
            0.0
        } else {
            num(16)?
        },
        obstacle_crash_counter: extra
            .crash
            .map(|s| {
                s.trim()
                    .parse::<i64>()
                    .map_err(|_| format!("obstacle_crash_counter is {s:?}, expected an integer"))
            })
            .transpose()?,
        wall_clock_secs: extra
            .wall
            .map(|s| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("wall_clock is {s:?}, expected a number"))
            })
            .transpose()?,
    })
}

/// The pre-2020 15-field layout: episode, step, x, y, heading, steering, speed, action, reward,
/// done, all_wheels_on_track, progress, closest_waypoint, track_length, wall time — with heading
/// and steering in radians.
fn legacy_row(line: usize, f: &[&str]) -> Result<LogRow, String> {
    let mut standard: Vec<&str> = f[..14].to_vec();
    standard.push(f[14]); // time → tstamp
    standard.push(""); // no status
    standard.push(""); // no pause duration
    let mut row = row_from_fields(line, &standard, Extra::default(), true)?;
    row.wall_clock_secs = Some(row.tstamp_secs);
    Ok(row)
}

fn parse_action(s: &str) -> Result<Action, String> {
    let s = s.trim();
    if let Some(inner) = s.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
        let mut parts = inner.split_whitespace();
        let (Some(a), Some(b), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(format!(
                "action is {s:?}, expected [steer speed] with two numbers"
            ));
        };
        match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(steering_deg), Ok(speed_mps))
                if steering_deg.is_finite() && speed_mps.is_finite() =>
            {
                Ok(Action::Continuous {
                    steering_deg,
                    speed_mps,
                })
            }
            _ => Err(format!(
                "action is {s:?}, expected [steer speed] with two numbers"
            )),
        }
    } else {
        s.parse::<usize>()
            .ok()
            .or_else(|| {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.fract() == 0.0 && *v >= 0.0 && *v < 1e9)
                    .map(|v| v as usize)
            })
            .map(Action::Index)
            .ok_or_else(|| format!("action is {s:?}, expected an index or [steer speed]"))
    }
}

fn summary(line: usize, text: &str) -> Option<EpisodeSummary> {
    let value = |key: &str| -> Option<&str> {
        let at = text.find(&format!("{key}="))? + key.len() + 1;
        Some(text[at..].split(',').next()?.trim())
    };
    Some(EpisodeSummary {
        line,
        worker: value("Worker")?.parse().ok()?,
        episode: value("Episode")?.parse().ok()?,
        total_reward: value("Total reward")?.parse().ok()?,
        cumulative_steps: value("Steps")?.parse().ok()?,
        iteration: value("Training iteration").and_then(|v| v.parse().ok()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_lines_are_reported_with_their_numbers() {
        let text = "SIM_TRACE_LOG:0,1,3.1999,0.6831,0.1858,-30.00,1.00,0,0.0000,False,True,0.7913,1,17.71,6.211,prepare,0.00\n\
                    noise\n\
                    SIM_TRACE_LOG:0,2,3.1997,oops,0.1833,-30.00,1.00,0,1.0000,False,True,0.7906,1,17.71,6.279,in_progress,0.00\n\
                    SIM_TRACE_LOG:0,3,1,2\n";
        let log = parse_log(text).unwrap();
        assert_eq!(log.rows.len(), 1);
        assert_eq!(
            log.skipped
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>(),
            [
                "line 3: Y is \"oops\", expected a finite number",
                "line 4: SIM_TRACE_LOG line with 4 fields (expected 15, 17, 18 or 19)"
            ]
        );
    }

    #[test]
    fn legacy_lines_are_in_radians() {
        let text = "SIM_TRACE_LOG:3,12,2.5,0.7,-0.2606,-0.26,1.0,4,0.5,False,True,5.2,11,17.6,1560000000.5\n";
        let log = parse_log(text).unwrap();
        let row = &log.rows[0];
        assert!((row.yaw_deg - (-0.2606f64).to_degrees()).abs() < 1e-12);
        assert!((row.steering_deg - (-0.26f64).to_degrees()).abs() < 1e-12);
        assert_eq!(row.status, "");
        assert_eq!(row.wall_clock_secs, Some(1560000000.5));
    }

    #[test]
    fn continuous_actions_and_summaries() {
        let text = "[node] [agent-9] SIM_TRACE_LOG:0,2,-1.4432,-1.7133,178.9998,4.99,2.00,[4.987387227077111 2.0],0.8433,False,True,0.8433,1,16.60,36.231,in_progress,0.00,0,1773215987.7159\n\
                    [node] [agent-9] Training> Name=main_level/agent, Worker=0, Episode=3, Total reward=7.04, Steps=58, Training iteration=0\n";
        let log = parse_log(text).unwrap();
        assert_eq!(
            log.rows[0].action,
            Action::Continuous {
                steering_deg: 4.987387227077111,
                speed_mps: 2.0
            }
        );
        assert_eq!(log.rows[0].obstacle_crash_counter, Some(0));
        assert_eq!(log.rows[0].wall_clock_secs, Some(1773215987.7159));
        assert_eq!(
            log.summaries,
            [EpisodeSummary {
                line: 2,
                worker: 0,
                episode: 3,
                total_reward: 7.04,
                cumulative_steps: 58,
                iteration: Some(0)
            }]
        );
    }

    #[test]
    fn not_a_log() {
        assert_eq!(parse_log(""), Err(LogError::Empty));
        assert_eq!(parse_log("a,b,c\n1,2,3\n"), Err(LogError::NotALog));
        assert_eq!(
            parse_log("episode,steps,X\n0,1,2\n"),
            Err(LogError::MissingColumn("Y"))
        );
    }
}
