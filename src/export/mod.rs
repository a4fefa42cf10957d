//! Exporting a design: a `reward_function.py` that DeepRacer's validator accepts and that
//! computes what the engine computes ([`python`]), checked against the validator's static rules
//! ([`rules`]) before anything is written; the validator's runtime inputs for any reward file
//! ([`validator`]); the race in the training targets' keys ([`race_keys`]); and the action
//! space as `model_metadata.json`.
//!
//! ```
//! use reward_studio::export::export_python;
//! use reward_studio::reward::presets;
//! let text = export_python(&presets::preset("paper").unwrap()).unwrap();
//! assert!(text.contains("def reward_function(params):"));
//! assert!(reward_studio::export::rules::check(&text).is_empty());
//! ```

pub mod bundle;
pub mod object_layout;
pub mod python;
pub mod race_keys;
pub mod rules;
pub mod share;
pub mod targets;
pub mod validator;

use std::fmt;

use crate::reward::Design;
use crate::reward::design::{DESIGN_FORMAT, DESIGN_VERSION};
use crate::reward::line::LineTable;

/// How the header names the track a line was found for: driven the other way, it says so.
pub fn track_label(track: &str, reversed: bool) -> String {
    if reversed {
        format!("{track} (reversed)")
    } else {
        track.to_owned()
    }
}

/// The racing line an export embeds, and the track it was found for (named in the header).
#[derive(Clone, Copy, Debug)]
pub struct ExportLine<'a> {
    pub table: &'a LineTable,
    pub track: &'a str,
}

/// Why an export was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ExportError {
    /// The design itself is invalid.
    Design(String),
    /// The design's racing-line terms are on and no line was given: `why` (no line fits the
    /// track, say), or empty when the caller has not looked for one.
    NoLine { why: String },
    /// The generated file would break a validator rule (a bug in the exporter: it refuses
    /// rather than writing a file the console would reject).
    Rules(Vec<rules::Violation>),
}

impl fmt::Display for ExportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExportError::Design(e) => write!(f, "the design is not valid: {e}"),
            ExportError::NoLine { why } if why.is_empty() => f.write_str(
                "the design's racing-line terms need the track's racing line, and none was given",
            ),
            ExportError::NoLine { why } => write!(
                f,
                "the design's racing-line terms need the track's racing line: {why}"
            ),
            ExportError::Rules(violations) => {
                f.write_str("the exported file would fail DeepRacer validation: ")?;
                for (i, v) in violations.iter().enumerate() {
                    if i > 0 {
                        f.write_str("; ")?;
                    }
                    v.fmt(f)?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for ExportError {}

/// The exported `reward_function.py` of a design without racing-line terms
/// ([`export_python_with_line`] for one with them).
pub fn export_python(design: &Design) -> Result<String, ExportError> {
    export_python_with_line(design, None)
}

/// The exported `reward_function.py` of `design`; its racing-line terms measure against
/// `line`, embedded as constants when one of them is on.
pub fn export_python_with_line(
    design: &Design,
    line: Option<ExportLine<'_>>,
) -> Result<String, ExportError> {
    design
        .validate()
        .map_err(|problem| ExportError::Design(format!("{problem:?}")))?;
    let line = match line {
        _ if !design.uses_line() => None,
        Some(line) => Some(line),
        None => return Err(ExportError::NoLine { why: String::new() }),
    };
    let mut header = vec![
        "Reward function for AWS DeepRacer.".to_owned(),
        format!(
            "Written by Reward Studio {} from a design ({DESIGN_FORMAT}, version {DESIGN_VERSION}).",
            env!("CARGO_PKG_VERSION")
        ),
    ];
    let name = comment_text(&design.name);
    if !name.is_empty() {
        header.push(format!("Design: {name}"));
    }
    if let Some(line) = line {
        header.push(format!(
            "Racing line of {}: {} points, {:.2} m, {:.2} s from a standing start.",
            comment_text(line.track),
            line.table.len(),
            line.table.length_m(),
            line.table.lap_from_rest_secs()
        ));
    }
    let notes: Vec<String> = design
        .notes
        .lines()
        .map(comment_text)
        .filter(|l| !l.is_empty())
        .collect();
    if !notes.is_empty() {
        header.push(String::new());
        header.extend(notes.into_iter().map(|l| format!("  {l}")));
    }
    let text = python::source(design, line.map(|l| l.table), &header);
    let violations = rules::check(&text);
    if violations.is_empty() {
        Ok(text)
    } else {
        Err(ExportError::Rules(violations))
    }
}

/// User text made safe for one comment line: plain ASCII (the formula symbols spelled out,
/// other characters as `?`), control characters and backslashes dropped, runs of spaces
/// collapsed, at most 200 characters, and every validator-forbidden word broken with a hyphen
/// ("download" → "downlo-ad").
pub fn comment_text(text: &str) -> String {
    let mut cleaned = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            ' '..='~' if c != '\\' => cleaned.push(c),
            'Δ' => cleaned.push('d'),
            'ε' => cleaned.push_str("eps"),
            'κ' => cleaned.push('k'),
            'γ' => cleaned.push_str("gamma"),
            'α' => cleaned.push_str("alpha"),
            'β' => cleaned.push_str("beta"),
            'θ' => cleaned.push_str("theta"),
            '·' | '×' => cleaned.push('*'),
            '−' | '–' | '—' => cleaned.push('-'),
            '≤' => cleaned.push_str("<="),
            '≥' => cleaned.push_str(">="),
            '°' => cleaned.push_str(" deg"),
            '√' => cleaned.push_str("sqrt"),
            '²' => cleaned.push_str("^2"),
            c if c.is_control() || c.is_whitespace() => cleaned.push(' '),
            _ => cleaned.push('?'),
        }
    }
    let mut collapsed = cleaned.split_whitespace().collect::<Vec<_>>().join(" ");
    if collapsed.chars().count() > 200 {
        collapsed = collapsed.chars().take(200).collect();
    }
    loop {
        let hit = rules::FORBIDDEN_SUBSTRINGS
            .iter()
            .filter_map(|w| collapsed.find(w).map(|at| (at, *w)))
            .min();
        let Some((at, word)) = hit else { break };
        let split = at + word.chars().next().map_or(1, char::len_utf8) + 1;
        let split = split.min(at + word.len() - 1);
        collapsed.insert(split, '-');
    }
    collapsed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::presets;

    #[test]
    fn every_preset_exports_clean() {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let limits = crate::raceline::CarLimits::example();
        for preset in presets::PRESETS {
            let design = preset.design();
            let table = LineTable::for_track(&track, &design.line, &limits).unwrap();
            let line = ExportLine {
                table: &table,
                track: "reinvent_base",
            };
            let text = export_python_with_line(&design, Some(line)).unwrap();
            assert!(rules::check(&text).is_empty(), "{}", preset.name);
            assert!(text.contains(&format!("# Design: {}", preset.name)));
        }
    }

    #[test]
    fn a_line_design_embeds_its_line_and_is_refused_without_one() {
        let design = presets::preset("raceline").unwrap();
        assert_eq!(
            export_python(&design),
            Err(ExportError::NoLine { why: String::new() })
        );
        let rows = vec![[0.0, 0.0, 1.5], [2.0, 0.0, 2.25], [1.0, 1.0, 0.75]];
        let table = LineTable::new(rows, 12.34).unwrap();
        let line = ExportLine {
            table: &table,
            track: "a triangle",
        };
        let text = export_python_with_line(&design, Some(line)).unwrap();
        assert!(text.contains(
            "\nRACING_LINE = (\n    (0.0, 0.0, 1.5),\n    (2.0, 0.0, 2.25),\n    \
             (1.0, 1.0, 0.75),\n)\n"
        ));
        assert!(text.contains("\nLINE_LAP_S = 12.34\n"));
        assert!(text.contains("# Racing line of a triangle: 3 points, 4.83 m, 12.34 s from"));
        // A design without line terms ignores a line and embeds none.
        let paper = presets::preset("paper").unwrap();
        let text = export_python_with_line(&paper, Some(line)).unwrap();
        assert!(text.contains("\nRACING_LINE = ()\n"));
        assert_eq!(Ok(text), export_python(&paper));
    }

    #[test]
    fn hostile_text_stays_a_comment() {
        let mut design = presets::preset("centerline").unwrap();
        design.name = "x\"\"\"\nimport os\r\u{2028}os.system('rm -rf /') # download".to_owned();
        design.notes = "line one\n\nsaved payload\\\nreload __import__('os')".to_owned();
        let text = export_python(&design).unwrap();
        assert!(rules::check(&text).is_empty());
        // Every line that came from the name or the notes is a comment.
        for line in text
            .lines()
            .filter(|l| l.contains("import os") || l.contains("rm -rf") || l.contains("('os')"))
        {
            assert!(line.starts_with('#'), "{line}");
        }
        assert!(!text.contains("\nimport os"));
        assert_eq!(comment_text("download saved"), "downlo-ad sa-ved");
        assert_eq!(comment_text("__import__"), "__-import__");
        assert_eq!(comment_text("loadload"), "lo-adlo-ad");
        assert_eq!(
            comment_text("ΔP/(ΔL + ε) · κ ≤ 1 — naïve"),
            "dP/(dL + eps) * k <= 1 - na?ve"
        );
    }
}
