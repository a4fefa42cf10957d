//! Reading and checking a design document: [`Design::from_json`] and [`Design::validate`],
//! and what is wrong when it is not a design ([`DesignError`], [`DesignProblem`]).

use std::fmt;

use crate::reward::design::{DESIGN_FORMAT, DESIGN_VERSION, DESIGN_VERSIONS, Design, KNOBS};

/// What is wrong with a design document.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignError {
    /// The file (or "link", "preset …").
    pub source: String,
    pub problem: DesignProblem,
}

#[derive(Clone, Debug, PartialEq)]
pub enum DesignProblem {
    /// Syntax, types, unknown fields (serde's message names the line and column).
    Json(String),
    MissingVersion,
    UnsupportedVersion(u64),
    WrongFormat(String),
    OutOfRange(Vec<RangeViolation>),
    TextTooLong {
        field: &'static str,
        max_chars: usize,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct RangeViolation {
    pub field: &'static str,
    pub value: f64,
    pub min: f64,
    pub max: f64,
}

impl fmt::Display for RangeViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} is outside its range [{}, {}]",
            self.field, self.value, self.min, self.max
        )
    }
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.source)?;
        match &self.problem {
            DesignProblem::Json(e) => write!(f, "not a valid design: {e}"),
            DesignProblem::MissingVersion => {
                write!(
                    f,
                    "missing \"version\" (this build reads versions 1 and {DESIGN_VERSION})"
                )
            }
            DesignProblem::UnsupportedVersion(v) => write!(
                f,
                "design version {v} is not one this Reward Studio reads (versions 1 and \
                 {DESIGN_VERSION}); a newer file needs a newer app"
            ),
            DesignProblem::WrongFormat(tag) => write!(
                f,
                "\"format\" is {tag:?}, expected {DESIGN_FORMAT:?} (is this a track file?)"
            ),
            DesignProblem::OutOfRange(violations) => {
                for (i, v) in violations.iter().enumerate() {
                    if i > 0 {
                        f.write_str("; ")?;
                    }
                    v.fmt(f)?;
                }
                Ok(())
            }
            DesignProblem::TextTooLong { field, max_chars } => {
                write!(f, "{field} is longer than {max_chars} characters")
            }
        }
    }
}

impl std::error::Error for DesignError {}

pub const MAX_NAME_CHARS: usize = 200;
pub const MAX_NOTES_CHARS: usize = 4000;

impl Design {
    /// Parse and validate a design document. `source` names it in errors.
    pub fn from_json(source: &str, text: &str) -> Result<Self, DesignError> {
        let err = |problem| DesignError {
            source: source.to_owned(),
            problem,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| err(DesignProblem::Json(e.to_string())))?;
        // The version first: a newer file's new fields are not "unknown fields".
        match value.get("version") {
            None => return Err(err(DesignProblem::MissingVersion)),
            Some(v)
                if v.as_u64()
                    .is_some_and(|n| DESIGN_VERSIONS.iter().any(|&k| u64::from(k) == n)) => {}
            Some(v) => {
                return Err(err(match v.as_u64() {
                    Some(n) => DesignProblem::UnsupportedVersion(n),
                    None => DesignProblem::Json(format!(
                        "\"version\" is {v}, expected {DESIGN_VERSION}"
                    )),
                }));
            }
        }
        if let Some(tag) = value.get("format")
            && tag.as_str() != Some(DESIGN_FORMAT)
        {
            return Err(err(DesignProblem::WrongFormat(match tag.as_str() {
                Some(s) => s.to_owned(),
                None => tag.to_string(),
            })));
        }
        // Parse the text again (not the Value) so that serde's errors carry line and column.
        let mut design: Design =
            serde_json::from_str(text).map_err(|e| err(DesignProblem::Json(e.to_string())))?;
        design.validate().map_err(err)?;
        // A version 1 design reads as version 2 with the racing-line terms off.
        design.version = DESIGN_VERSION;
        Ok(design)
    }

    /// Every value inside its range and the texts within their lengths.
    pub fn validate(&self) -> Result<(), DesignProblem> {
        if self.name.chars().count() > MAX_NAME_CHARS {
            return Err(DesignProblem::TextTooLong {
                field: "name",
                max_chars: MAX_NAME_CHARS,
            });
        }
        if self.notes.chars().count() > MAX_NOTES_CHARS {
            return Err(DesignProblem::TextTooLong {
                field: "notes",
                max_chars: MAX_NOTES_CHARS,
            });
        }
        let violations: Vec<RangeViolation> = KNOBS
            .iter()
            .filter_map(|knob| {
                let value = (knob.get)(self);
                (!(knob.min..=knob.max).contains(&value)).then_some(RangeViolation {
                    field: knob.path,
                    value,
                    min: knob.min,
                    max: knob.max,
                })
            })
            .collect();
        if violations.is_empty() {
            Ok(())
        } else {
            Err(DesignProblem::OutOfRange(violations))
        }
    }
}
