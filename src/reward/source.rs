//! [`RewardSource`]: where a run's reward comes from — a [`Design`] (evaluated by the
//! [`RewardEngine`]) or a user's own `reward_function.py` ([`PythonSource`], run by CPython
//! natively or Pyodide in the browser; the runtimes live above the pure core).

use serde::{Deserialize, Serialize};

use crate::reward::Design;

/// A user's `reward_function.py`: the file's name (for tracebacks and the UI), its text, and
/// where it came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PythonSource {
    pub file_name: String,
    pub code: String,
    /// The user's own file, or one from elsewhere (saved as such: a reload keeps it apart).
    #[serde(default, skip_serializing_if = "CodeOrigin::is_own")]
    pub origin: CodeOrigin,
}

/// Where a Python file came from. The user's own — opened, dropped, typed — runs as soon as it
/// is set; one from elsewhere (a share link, a run's archive) runs only once the user has said
/// yes to it, and in the browser in a Python worker of its own, apart from the user's files.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CodeOrigin {
    #[default]
    Own,
    /// `from` says where, for the UI: "a link", "run.tar.gz".
    Foreign { from: String },
}

impl CodeOrigin {
    pub fn is_own(&self) -> bool {
        *self == Self::Own
    }
}

impl PythonSource {
    /// The user's own file.
    pub fn new(file_name: impl Into<String>, code: impl Into<String>) -> Self {
        Self {
            file_name: file_name.into(),
            code: code.into(),
            origin: CodeOrigin::Own,
        }
    }

    /// A file from elsewhere (`from`: "a link", an archive's name).
    pub fn foreign(file_name: impl Into<String>, code: impl Into<String>, from: &str) -> Self {
        Self {
            origin: CodeOrigin::Foreign {
                from: from.to_owned(),
            },
            ..Self::new(file_name, code)
        }
    }

    /// The same name and text, whatever the origins.
    pub fn same_file(&self, other: &Self) -> bool {
        self.file_name == other.file_name && self.code == other.code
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

    /// The user's own file saves as it always did; a foreign one says so, and reads back so.
    #[test]
    fn the_origin_is_saved_only_for_a_file_from_elsewhere() {
        let own = PythonSource::new("a.py", "x = 1");
        let json = serde_json::to_string(&own).unwrap();
        assert_eq!(json, r#"{"file_name":"a.py","code":"x = 1"}"#);
        let foreign = PythonSource::foreign("a.py", "x = 1", "a link");
        let json = serde_json::to_string(&foreign).unwrap();
        assert_eq!(
            json,
            r#"{"file_name":"a.py","code":"x = 1","origin":{"foreign":{"from":"a link"}}}"#
        );
        assert_eq!(
            serde_json::from_str::<PythonSource>(&json).unwrap(),
            foreign
        );
        assert!(own.same_file(&foreign) && own != foreign);
    }
}
