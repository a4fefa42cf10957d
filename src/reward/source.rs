//! [`RewardSource`]: where a run's reward comes from — a [`Design`] (evaluated by the
//! [`RewardEngine`]) or a user's own `reward_function.py` ([`PythonSource`], run by CPython
//! natively or Pyodide in the browser; the runtimes live above the pure core).

use serde::{Deserialize, Serialize};

use crate::reward::Design;

/// A user's `reward_function.py`: the file's name (for tracebacks and the UI) and its text.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PythonSource {
    pub file_name: String,
    pub code: String,
}

impl PythonSource {
    pub fn new(file_name: impl Into<String>, code: impl Into<String>) -> Self {
        Self {
            file_name: file_name.into(),
            code: code.into(),
        }
    }

    /// The file name without its folders (what a traceback and a table show).
    pub fn short_name(&self) -> &str {
        self.file_name
            .rsplit(['/', '\\'])
            .next()
            .unwrap_or(&self.file_name)
    }
}

/// A design or a Python file: what the user chose to be paid by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RewardSource {
    Design(Box<Design>),
    Python(PythonSource),
}

impl RewardSource {
    /// The design's name, or the Python file's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Design(design) => &design.name,
            Self::Python(python) => python.short_name(),
        }
    }

    pub fn design(&self) -> Option<&Design> {
        match self {
            Self::Design(design) => Some(design),
            Self::Python(_) => None,
        }
    }

    pub fn python(&self) -> Option<&PythonSource> {
        match self {
            Self::Design(_) => None,
            Self::Python(python) => Some(python),
        }
    }
}

impl From<Design> for RewardSource {
    fn from(design: Design) -> Self {
        Self::Design(Box::new(design))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_come_from_the_design_or_the_file_without_its_folders() {
        let python = RewardSource::Python(PythonSource::new("runs/a\\b/my_reward.py", "x = 1"));
        assert_eq!(python.name(), "my_reward.py");
        assert!(python.design().is_none());
        let design = RewardSource::from(crate::reward::presets::preset("paper").unwrap());
        assert_eq!(design.name(), "paper");
        assert!(design.design().is_some());
    }
}
