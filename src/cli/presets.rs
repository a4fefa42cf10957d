//! `reward-studio presets` and `reward-studio design`: the built-in designs, and one of them
//! or a design file as JSON.

use std::io::Write;

use crate::cli::reward::DesignArg;
use crate::reward::presets;

/// `reward-studio presets`: each built-in design's name and summary.
pub fn run(out: &mut dyn Write) -> Result<(), String> {
    for preset in presets::PRESETS {
        writeln!(out, "{:<18} {}", preset.name, preset.summary)
            .map_err(|e| format!("could not write: {e}"))?;
    }
    Ok(())
}

/// `reward-studio design`: a preset's design JSON, or a design file checked and printed.
pub fn design(args: &DesignArg, out: &mut dyn Write) -> Result<(), String> {
    let design = args.load()?;
    writeln!(out, "{}", design.to_json()).map_err(|e| format!("could not write: {e}"))
}
