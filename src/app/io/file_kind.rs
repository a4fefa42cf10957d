//! What a dropped or opened file is, told from its content.

/// What a dropped or opened file is, from its content (and, for logs, its name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// Named `.py`: a reward function.
    Python,
    /// A JSON object with an `action_space`.
    ModelMetadata,
    /// A JSON object whose "format" is the policy format.
    Policy,
    /// JSON whose "format" is ours, or a versioned object without the track format's
    /// polylines.
    Design,
    /// Named `.csv`/`.log`/`.txt`, or text that is neither JSON nor `.npy`.
    Log,
    /// A `.tar.gz`, `.tgz`, `.tar`, `.zip` or `.gz` (by its first bytes): a run as downloaded.
    Archive,
    /// A run's metrics JSON (`{"metrics": [...]}`): read with the run it belongs to.
    Metrics,
    /// Anything else: a `.npy` route file or our JSON track (the track loader says what is
    /// wrong with it otherwise).
    Track,
}

impl FileKind {
    pub fn of(file: &str, bytes: &[u8]) -> Self {
        if file.to_lowercase().ends_with(".py") {
            return Self::Python;
        }
        let tar = bytes.len() > 262 && &bytes[257..262] == b"ustar";
        if bytes.starts_with(&[0x1f, 0x8b]) || bytes.starts_with(b"PK\x03\x04") || tar {
            return Self::Archive;
        }
        // The content is parsed once; the loader of the kind then parses it for real.
        if let Ok(value) = serde_json::from_slice::<serde_json::Value>(bytes) {
            let format = value.get("format").and_then(|f| f.as_str());
            if value.get("action_space").is_some() {
                return Self::ModelMetadata;
            }
            // Before the design test: DeepRacer-on-AWS's metrics carry a "version" too.
            if value
                .get("metrics")
                .is_some_and(serde_json::Value::is_array)
            {
                return Self::Metrics;
            }
            if format == Some(crate::policy::POLICY_FORMAT) {
                return Self::Policy;
            }
            let is_design = match format {
                Some(format) => format == crate::reward::design::DESIGN_FORMAT,
                None => value.get("version").is_some() && value.get("centre").is_none(),
            };
            if is_design {
                return Self::Design;
            }
        }
        let lower = file.to_lowercase();
        let log_named = [".csv", ".log", ".txt"].iter().any(|e| lower.ends_with(e));
        let plain_text = !bytes.starts_with(b"\x93NUMPY")
            && !bytes.trim_ascii_start().starts_with(b"{")
            && std::str::from_utf8(bytes).is_ok();
        if log_named || plain_text {
            Self::Log
        } else {
            Self::Track
        }
    }
}
