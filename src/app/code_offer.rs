//! Python from elsewhere waits for the user's yes. A share link, or a file the user did not
//! write (a run's `reward_function.py`), opens everything else at once; its Python file is
//! held here as an offer, shown in a prompt with where it would run, and nothing starts a
//! Python for it (no Pyodide fetched, no `python3`) until the user accepts. Declining keeps the
//! user's Python as it was; accepting can be undone, which brings the previous file back.

use crate::reward::{CodeOrigin, PythonSource};

/// A Python file waiting for the user's answer.
#[derive(Clone, Debug, PartialEq)]
pub struct CodeOffer {
    /// The file, with its origin ([`CodeOrigin::Foreign`]).
    pub source: PythonSource,
}

impl CodeOffer {
    /// Where the file came from, for the prompt ("a link", "run.tar.gz").
    pub fn from(&self) -> &str {
        match &self.source.origin {
            CodeOrigin::Foreign { from } => from,
            CodeOrigin::Own => "you",
        }
    }
}

/// What an accepted offer replaced, for its undo (saved with the state: a reload keeps it).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Replaced {
    /// The Python file before (`None`: there was none).
    pub python: Option<PythonSource>,
    /// Whether it paid the car.
    pub use_python: bool,
    /// The accepted file's name.
    pub accepted: String,
}

impl Replaced {
    /// What undoing brings back, for a button and a message.
    pub fn restores(&self) -> String {
        match (&self.python, self.use_python) {
            (Some(python), true) => python.short_name().to_owned(),
            (Some(python), false) => format!("the design (keeping {})", python.short_name()),
            (None, _) => "the design".to_owned(),
        }
    }
}

/// Where an accepted file's code runs, in a few words (the prompt adds [`WHAT_IT_MAY_DO`]).
pub const WHERE_IT_RUNS: &str = if cfg!(target_arch = "wasm32") {
    "in this page's sandbox"
} else {
    "on this computer, as you, with your files"
};

/// What the code may do there.
pub const WHAT_IT_MAY_DO: &str = if cfg!(target_arch = "wasm32") {
    "a Python (Pyodide) worker of its own, apart from your files, that may reach no other site"
} else {
    "python3 can read and change what you can, and start programs"
};
