//! `reward-studio fix`: what a tool can fix of what the validator refuses.

use std::io::Write;
use std::path::PathBuf;

use crate::cli::export::write_text;
use crate::export::rules;

/// The arguments of `reward-studio fix`.
#[derive(Debug, clap::Args)]
pub struct FixArgs {
    /// The reward_function.py to fix.
    pub file: PathBuf,
    /// Where to write the fixed file (`-` for standard output).
    #[arg(long)]
    pub out: PathBuf,
}

/// `reward-studio fix`: rewrite a reward file where a tool can fix what the validator refuses
/// (unused imports with autoflake, blank lines and whitespace with autopep8), print the diff,
/// write it, and name what is left for a person to fix.
pub fn run(args: &FixArgs, out: &mut dyn Write) -> Result<(), String> {
    let (file, out_path) = (&args.file, &args.out);
    use crate::python::native::{self, PythonOptions};
    use crate::util::diff::diff_lines;
    let name = file.display().to_string();
    let code = std::fs::read_to_string(file).map_err(|e| format!("{name}: {e}"))?;
    let options = PythonOptions::default();
    let source = crate::reward::PythonSource::new(name.clone(), code.clone());
    let fixed = native::fix(&source, &options).map_err(|f| format!("{name}: {f}"))?;
    let w = |e: std::io::Error| format!("could not write: {e}");
    let changes: Vec<_> = diff_lines(&code, &fixed)
        .into_iter()
        .filter(|c| c.is_change())
        .collect();
    for change in &changes {
        writeln!(out, "{}", change.unified()).map_err(w)?;
    }
    writeln!(out, "{name}: {} line(s) changed", changes.len()).map_err(w)?;
    write_text(out_path, &fixed, out)?;
    let fixed_source = crate::reward::PythonSource::new(out_path.display().to_string(), fixed);
    let mut left: Vec<String> = rules::check(&fixed_source.code)
        .iter()
        .map(ToString::to_string)
        .collect();
    left.extend(
        native::lint(&fixed_source, &options)
            .map_err(|f| format!("{name}: {f}"))?
            .iter()
            .map(|p| format!("flake8: {p}")),
    );
    if left.is_empty() {
        writeln!(
            out,
            "{}: passes flake8 with the validator's flags and its static rules",
            out_path.display()
        )
        .map_err(w)?;
        return Ok(());
    }
    for problem in &left {
        writeln!(out, "not fixed automatically: {problem}").map_err(w)?;
    }
    Err(format!(
        "{}: {} problem(s) need a hand (the rest was fixed)",
        out_path.display(),
        left.len()
    ))
}
