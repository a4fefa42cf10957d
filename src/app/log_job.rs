//! Reading a log a piece per frame, so that a large file shows its progress and can be
//! cancelled while the app stays responsive.

use crate::deepracer::simtrace::{Log, LogParser};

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
            let wanted = (self.offset + budget_bytes.max(1)).min(self.text.len());
            let end = self.text[wanted..]
                .find('\n')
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
