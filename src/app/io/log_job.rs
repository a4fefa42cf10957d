//! Reading a log a piece per frame, so that a large file shows its progress and can be
//! cancelled while the app stays responsive.

use crate::deepracer::simtrace::{Log, LogParser, LogRow};

/// A simtrace CSV or log, loaded for replay (kept in memory only: logs can be large).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedLog {
    pub file: String,
    pub rows: Vec<LogRow>,
    /// Each episode's rows.
    pub episodes: Vec<std::ops::Range<usize>>,
}

impl LoadedLog {
    pub fn episode_label(&self, k: usize) -> String {
        match self.episodes.get(k) {
            Some(range) => {
                let first = &self.rows[range.start];
                let last = &self.rows[range.end - 1];
                format!(
                    "{k}: episode {}, {} steps, {}",
                    first.episode,
                    range.len(),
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

/// How much of the file one frame parses.
pub const BYTES_PER_FRAME: usize = 1 << 20;

pub struct LogJob {
    pub file: String,
    text: String,
    /// Taken when the file is read.
    parser: Option<LogParser>,
    offset: usize,
    line_no: usize,
}

impl LogJob {
    /// Start reading `bytes` (a simtrace CSV or a log); an error names the file.
    pub fn start(file: String, bytes: &[u8]) -> Result<Self, String> {
        let text = String::from_utf8_lossy(bytes).into_owned();
        let (parser, offset) = LogParser::new(&text).map_err(|e| format!("{file}: {e}"))?;
        let line_no = parser.first_line_no;
        Ok(Self {
            file,
            text,
            parser: Some(parser),
            offset,
            line_no,
        })
    }

    /// The share of the file read, 0 to 1.
    pub fn progress(&self) -> f32 {
        if self.text.is_empty() {
            1.0
        } else {
            self.offset as f32 / self.text.len() as f32
        }
    }

    /// Parse about `budget_bytes` more (whole lines); the log once the file is read.
    pub fn advance(&mut self, budget_bytes: usize) -> Option<Result<Log, String>> {
        let parser = self.parser.as_mut()?;
        if self.offset < self.text.len() {
            // Search the bytes: `wanted` may fall inside a multi-byte character, and a '\n'
            // byte never does, so the piece always ends on a character boundary.
            let wanted = (self.offset + budget_bytes.max(1)).min(self.text.len());
            let end = self.text.as_bytes()[wanted..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(self.text.len(), |i| wanted + i + 1);
            let piece = &self.text[self.offset..end];
            parser.feed(piece, self.line_no);
            self.line_no += piece.lines().count();
            self.offset = end;
        }
        if self.offset < self.text.len() {
            return None;
        }
        let parser = self.parser.take()?;
        Some(parser.finish().map_err(|e| format!("{}: {e}", self.file)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A real robomaker log, repeated to over 3 MiB, with a line of multi-byte characters
    /// (and bytes that decode to U+FFFD, three bytes each) after every trace line: the chunk
    /// boundaries land inside characters, and the log still loads whole.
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
        let mut job = LogJob::start("big.log".to_owned(), &bytes).unwrap();
        let mut inside_a_character = 0;
        let result = loop {
            let wanted = job.offset + BYTES_PER_FRAME;
            if wanted < job.text.len() && !job.text.is_char_boundary(wanted) {
                inside_a_character += 1;
            }
            if let Some(result) = job.advance(BYTES_PER_FRAME) {
                break result;
            }
        };
        assert!(
            inside_a_character >= 1,
            "no boundary fell inside a character"
        );
        let log = result.unwrap();
        assert_eq!(log.rows.len(), copies * trace_lines);
        assert_eq!(job.progress(), 1.0);
    }
}
