//! Reading a run — one simtrace CSV or log, several files, a folder, or an archive as
//! downloaded — a piece per frame, so that a large one shows its progress and can be cancelled
//! while the app stays responsive.

use std::collections::VecDeque;
use std::rc::Rc;

use crate::deepracer::archive::{DEFAULT_UNPACK_LIMIT_BYTES, Unpacked, Unpacker};
use crate::deepracer::run::track_match::TrackMatch;
use crate::deepracer::run::{Run, RunReader, StepFile};
use crate::deepracer::simtrace::LogRow;

/// A run loaded for replay and analysis (kept in memory only: runs can be large).
#[derive(Clone, Debug)]
pub struct LoadedLog {
    /// The file's name (or the first of them, "and N more").
    pub file: String,
    pub run: Rc<Run>,
    /// The built-in track it was found to be recorded on.
    pub found: Option<TrackMatch>,
}

impl PartialEq for LoadedLog {
    fn eq(&self, other: &Self) -> bool {
        self.file == other.file && Rc::ptr_eq(&self.run, &other.run)
    }
}

impl LoadedLog {
    pub fn new(file: String, run: Run, found: Option<TrackMatch>) -> Self {
        Self {
            file,
            run: Rc::new(run),
            found,
        }
    }

    pub fn rows(&self) -> &[LogRow] {
        &self.run.rows
    }

    /// Episodes (in the run's order: training, then evaluation).
    pub fn episode_count(&self) -> usize {
        self.run.episodes.len()
    }

    /// Episode `k`'s rows.
    pub fn episode_rows(&self, k: usize) -> Option<&[LogRow]> {
        self.run.episodes.get(k).map(|e| self.run.rows_of(e))
    }

    pub fn episode_label(&self, k: usize) -> String {
        match self.run.episodes.get(k) {
            Some(episode) => {
                let rows = self.run.rows_of(episode);
                let last = &rows[rows.len() - 1];
                let iteration = episode
                    .iteration
                    .map_or(String::new(), |i| format!("iteration {i}, "));
                let phase = match episode.phase {
                    crate::deepracer::run::Phase::Training => "",
                    crate::deepracer::run::Phase::Evaluation => "evaluation ",
                };
                format!(
                    "{k}: {phase}{iteration}episode {}, {} steps, {}",
                    episode.episode,
                    rows.len(),
                    if last.status.is_empty() {
                        "?"
                    } else {
                        &last.status
                    }
                )
            }
            None => "none".to_owned(),
        }
    }
}

/// How much one frame reads: bytes of archive members, or of a step file's text.
pub const BYTES_PER_FRAME: usize = 1 << 20;

/// A run being read: the files given, each opened as an archive (or a plain file), their
/// members sorted into the run, files of steps parsed a piece at a time.
pub struct LogJob {
    /// What the progress bar names.
    pub file: String,
    inputs: VecDeque<(String, Vec<u8>)>,
    total_bytes: u64,
    /// Bytes of the inputs finished.
    done_bytes: u64,
    /// The input being unpacked: its size and its unpacker.
    current: Option<(u64, Unpacker)>,
    /// The unpacker's progress before the member being parsed was read.
    member_start: f64,
    /// Where the member being unpacked began.
    next_member_start: f64,
    steps: Option<StepFile>,
    reader: RunReader,
    /// Room for the run's steps was made from an estimate of its size.
    reserved: bool,
    /// The most one input may unpack to.
    limit_bytes: u64,
}

impl LogJob {
    /// Start reading `files` (name, bytes) as one run.
    pub fn start(files: Vec<(String, Vec<u8>)>) -> Self {
        // A folder's files share its name as their first path component.
        let folder = files
            .first()
            .and_then(|(path, _)| path.split_once('/'))
            .map(|(top, _)| top)
            .filter(|top| files.iter().all(|(p, _)| p.starts_with(&format!("{top}/"))));
        let file = match (files.len(), folder) {
            (0, _) => String::new(),
            (1, _) => files[0].0.clone(),
            (n, Some(folder)) => format!("{folder} ({n} files)"),
            (n, None) => format!("{} and {} more", files[0].0, n - 1),
        };
        let total_bytes = files.iter().map(|(_, b)| b.len() as u64).sum();
        Self {
            file,
            inputs: files.into(),
            total_bytes,
            done_bytes: 0,
            current: None,
            member_start: 0.0,
            next_member_start: 0.0,
            steps: None,
            reader: RunReader::default(),
            reserved: false,
            limit_bytes: DEFAULT_UNPACK_LIMIT_BYTES,
        }
    }

    /// Each input unpacks to at most `limit_bytes` ([`DEFAULT_UNPACK_LIMIT_BYTES`] unless set).
    pub fn with_limit(mut self, limit_bytes: u64) -> Self {
        self.limit_bytes = limit_bytes;
        self
    }

    /// The share read, 0 to 1.
    pub fn progress(&self) -> f32 {
        if self.total_bytes == 0 {
            return 1.0;
        }
        let current = self.current.as_ref().map_or(0.0, |(size, unpacker)| {
            // The member being parsed counts by the share of it parsed.
            let within = self.steps.as_ref().map_or(1.0, StepFile::progress);
            let now = unpacker.progress();
            *size as f64 * (self.member_start + (now - self.member_start) * within)
        });
        ((self.done_bytes as f64 + current) / self.total_bytes as f64).min(1.0) as f32
    }

    /// Once a tenth of a large run is read, make room for all of its steps: the rows read
    /// so far scaled by the share of the bytes they came from, and a tenth more.
    fn reserve(&mut self) {
        let progress = f64::from(self.progress());
        let rows = self.reader.rows_read();
        if self.reserved || progress < 0.1 || rows < 20_000 {
            return;
        }
        self.reserved = true;
        self.reader
            .reserve_rows((rows as f64 / progress * 1.1) as usize);
    }

    /// Read about `budget_bytes` more; the run once every file is read (an error names the
    /// files when they hold no steps).
    pub fn advance(&mut self, budget_bytes: usize) -> Option<Result<Run, String>> {
        let mut spent = 0usize;
        while spent < budget_bytes {
            if let Some(steps) = self.steps.as_mut() {
                if !steps.advance(budget_bytes - spent) {
                    return None;
                }
                // Its bytes were counted when the member was read.
                let steps = self.steps.take().expect("checked above");
                self.reader.add_steps(steps);
                self.reserve();
                continue;
            }
            if let Some((size, unpacker)) = self.current.as_mut() {
                // Bytes inflated count, whether a member is kept, read past or not yet whole.
                let before = unpacker.unpacked_bytes();
                let budget = (budget_bytes - spent) as u64;
                let unpacked = unpacker.advance_under_name(budget);
                spent += (unpacker.unpacked_bytes() - before) as usize;
                let now = unpacker.progress();
                match unpacked {
                    Unpacked::Partial => continue,
                    Unpacked::Member(member) => {
                        self.member_start = self.next_member_start;
                        self.steps = self.reader.open(member);
                    }
                    Unpacked::Skipped(path) => self.reader.add_skipped(path),
                    Unpacked::Failed(e) => self.reader.add_error(&e),
                    Unpacked::End => {
                        self.done_bytes += *size;
                        self.current = None;
                    }
                }
                self.next_member_start = now;
                continue;
            }
            match self.inputs.pop_front() {
                Some((name, bytes)) => {
                    let size = bytes.len() as u64;
                    match Unpacker::with_limit(&name, bytes, self.limit_bytes) {
                        Ok(unpacker) => {
                            self.next_member_start = 0.0;
                            self.current = Some((size, unpacker.keeping(RunReader::wants)));
                        }
                        Err(e) => {
                            self.done_bytes += size;
                            self.reader.add_error(&e);
                        }
                    }
                }
                None => {
                    let reader = std::mem::take(&mut self.reader);
                    return Some(reader.finish().map_err(|e| format!("{}: {e}", self.file)));
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A real robomaker log, repeated to over 3 MiB, with a line of multi-byte characters
    /// (and bytes that decode to U+FFFD, three bytes each) after every trace line: the chunk
    /// boundaries land inside characters, and the log still loads whole, over several frames.
    #[test]
    fn a_large_log_with_multi_byte_characters_at_the_chunk_boundaries_loads() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/logs/console-evaluation-robomaker-SIM_TRACE_LOG-lines.log"
        );
        let original = std::fs::read_to_string(path).unwrap();
        let trace_lines = original
            .lines()
            .filter(|l| l.contains("SIM_TRACE_LOG:"))
            .count();
        let mut bytes = Vec::new();
        let mut copies = 0;
        while bytes.len() < 3 << 20 {
            for (k, line) in original.lines().enumerate() {
                bytes.extend_from_slice(line.as_bytes());
                bytes.extend_from_slice(b"\n[INFO] \xff\xfe ");
                bytes.extend_from_slice("é€".repeat(1 + k % 7).as_bytes());
                bytes.push(b'\n');
            }
            copies += 1;
        }
        // Not UTF-8 as a whole (the \xff\xfe): the job reads it as this text.
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let boundaries_inside = (1..text.len() / BYTES_PER_FRAME)
            .filter(|k| !text.is_char_boundary(k * BYTES_PER_FRAME))
            .count();
        assert!(
            boundaries_inside >= 1,
            "no boundary fell inside a character"
        );
        let mut job = LogJob::start(vec![("big.log".to_owned(), bytes)]);
        let mut frames = 0;
        let result = loop {
            frames += 1;
            if let Some(result) = job.advance(BYTES_PER_FRAME) {
                break result;
            }
            assert!(job.progress() < 1.0);
        };
        assert!(frames >= 3, "read in {frames} frames");
        let run = result.unwrap();
        assert_eq!(run.rows.len(), copies * trace_lines);
    }
}
