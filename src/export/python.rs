//! The text of an exported `reward_function.py`: the design's parameters as named constants,
//! one helper per component, module-level state, and `reward_function(params)` — a line-by-line
//! translation of [`crate::reward::engine::evaluate`] (keep the two in step: the parity test
//! runs CPython on this file against the engine).
//!
//! The Python lives in `reward_function.py` beside this file: a real, runnable module (with the
//! `paper` preset's values) that flake8 checks as a file; [`source`] fills its slots.
use crate::reward::Design;
use crate::reward::Term;
use crate::reward::design::{
    HeadingShape, OffTrackCondition, ProgressUnits, SpeedScale, VelocityShape,
};
use crate::reward::engine::{PROGRESS_JUMP_PCT, REWARD_LIMIT};
use crate::reward::line::LineTable;

/// A Python float literal that reads back as exactly `x` (always with a `.` or an exponent).
pub fn py_float(x: f64) -> String {
    let text = format!("{x:?}");
    if text.contains(['.', 'e', 'E']) || !x.is_finite() {
        text
    } else {
        format!("{text}.0")
    }
}

/// A mode's name as the design JSON spells it (serde's snake_case), which the Python compares.
fn mode_name(mode: &impl serde::Serialize) -> String {
    match serde_json::to_value(mode) {
        Ok(serde_json::Value::String(name)) => name,
        _ => unreachable!("modes are unit enum variants"),
    }
}

fn py_bool(b: bool) -> &'static str {
    if b { "True" } else { "False" }
}

/// The template: a runnable `reward_function.py` (the `paper` preset's values) in which the
/// exporter fills the slots — `# {header}`, the `{name}` words of the comments and the value
/// of every design constant (`NAME = value` at the top level) — and keeps the lines between
/// `# {if name}` and `# {end name}` only where the design needs them ([`sections`]). The test
/// command lints it with flake8 as a file.
pub const TEMPLATE: &str = include_str!("reward_function.py");

/// The file. `header` lines become comments (already sanitised by the caller); `line` becomes
/// `RACING_LINE` and `LINE_LAP_S` (none: an empty line, and the line terms are 0).
pub fn source(design: &Design, line: Option<&LineTable>, header: &[String]) -> String {
    fill(
        TEMPLATE,
        header,
        &words(design),
        &constants(design, line),
        &sections(design),
    )
}

/// The template's optional sections and whether `d` keeps each. The AWS sample's avoid term
/// reads `objects_distance` as a gap, as the sample does: written into every file, it would
/// make the object-key checker flag files that never use it.
fn sections(d: &Design) -> Vec<(&'static str, bool)> {
    vec![("sample_avoid", d.enabled(Term::SampleAvoid))]
}

/// `RACING_LINE`'s value: a tuple of `(x, y, speed)` tuples, one per line.
fn line_tuple(line: &LineTable) -> String {
    let mut text = String::with_capacity(line.len() * 28 + 4);
    text.push_str("(\n");
    for [x, y, v] in line.rows() {
        text.push_str(&format!(
            "    ({}, {}, {}),\n",
            py_float(*x),
            py_float(*y),
            py_float(*v)
        ));
    }
    text.push(')');
    text
}

/// The words of the template's comments: which terms and rules are on, and two engine limits.
fn words(d: &Design) -> Vec<(&'static str, String)> {
    let list = |names: Vec<&str>| {
        if names.is_empty() {
            "none".to_owned()
        } else {
            names.join(", ")
        }
    };
    let terms = Term::ALL
        .iter()
        .filter(|&&t| d.enabled(t))
        .map(|t| t.key())
        .collect();
    let rules = [
        d.zigzag.enabled.then_some("zig-zag"),
        d.offtrack.enabled.then_some("off-track"),
    ]
    .into_iter()
    .flatten()
    .collect();
    vec![
        ("terms", list(terms)),
        ("rules", list(rules)),
        ("limit", py_float(REWARD_LIMIT)),
        ("jump", py_float(PROGRESS_JUMP_PCT)),
    ]
}

/// Every design constant of the template with its value for `d` and `line`, as Python source.
fn constants(d: &Design, line: Option<&LineTable>) -> Vec<(&'static str, String)> {
    let e = &d.progress.epsilon;
    let s = &d.steering;
    let g = &s.gamma;
    let seg = &d.segments;
    let text = |mode: String| format!("\"{mode}\"");
    let triple = |f: &crate::reward::design::SegmentFactors| {
        format!(
            "({}, {}, {})",
            py_float(f.progress),
            py_float(f.steering),
            py_float(f.velocity)
        )
    };
    vec![
        ("CURVATURE_WINDOW", d.curvature.window.to_string()),
        ("PROGRESS_ON", py_bool(d.enabled(Term::Progress)).into()),
        ("PROGRESS_WEIGHT", py_float(d.progress.weight)),
        (
            "PROGRESS_IN_METRES",
            py_bool(d.progress.units == ProgressUnits::Metres).into(),
        ),
        ("EPSILON_MODE", text(mode_name(&e.mode))),
        ("EPSILON_FIXED_M", py_float(e.fixed_m)),
        ("EPSILON_ALPHA", py_float(e.alpha)),
        ("EPSILON_WINDOW", e.window.to_string()),
        ("EPSILON0_M", py_float(e.epsilon0_m)),
        ("EPSILON_BETA", py_float(e.beta)),
        ("EPSILON_GAIN_M", py_float(e.gain_m)),
        ("VELOCITY_ON", py_bool(d.enabled(Term::Velocity)).into()),
        ("VELOCITY_WEIGHT", py_float(d.velocity.weight)),
        (
            "VELOCITY_QUADRATIC",
            py_bool(d.velocity.shape == VelocityShape::Quadratic).into(),
        ),
        ("VELOCITY_ALPHA", py_float(d.velocity.alpha)),
        ("VELOCITY_TARGET_MPS", py_float(d.velocity.target_mps)),
        ("STEERING_ON", py_bool(d.enabled(Term::Steering)).into()),
        ("STEERING_WEIGHT", py_float(s.weight)),
        ("STEERING_K_PER_DEG", py_float(s.k_per_deg)),
        ("CURVE_WEIGHTING", text(mode_name(&s.curve_weighting))),
        ("GAMMA_MODE", text(mode_name(&g.mode))),
        ("GAMMA_VALUE", py_float(g.value)),
        ("GAMMA_ALPHA", py_float(g.alpha)),
        ("GAMMA_HALF_WINDOW", g.half_window.to_string()),
        (
            "SPEED_SCALE_PROPORTIONAL",
            py_bool(s.speed_scale == SpeedScale::Proportional).into(),
        ),
        ("REFERENCE_SPEED_MPS", py_float(s.reference_speed_mps)),
        (
            "STEERING_RELAX_NEAR_OBJECTS",
            py_bool(s.relax_near_objects).into(),
        ),
        ("SEGMENT_MODE", text(mode_name(&seg.mode))),
        ("SEGMENT_THRESHOLD_PER_M", py_float(seg.threshold_per_m)),
        ("STRAIGHT_FACTORS", triple(&seg.straight)),
        ("CURVE_FACTORS", triple(&seg.curve)),
        ("CENTERLINE_ON", py_bool(d.enabled(Term::Centerline)).into()),
        ("CENTERLINE_WEIGHT", py_float(d.centerline.weight)),
        ("BORDERS_ON", py_bool(d.enabled(Term::Borders)).into()),
        ("BORDERS_WEIGHT", py_float(d.borders.weight)),
        ("BORDERS_MARGIN_M", py_float(d.borders.margin_m)),
        ("HEADING_ON", py_bool(d.enabled(Term::Heading)).into()),
        ("HEADING_WEIGHT", py_float(d.heading.weight)),
        (
            "HEADING_COSINE",
            py_bool(d.heading.shape == HeadingShape::Cosine).into(),
        ),
        ("HEADING_THRESHOLD_DEG", py_float(d.heading.threshold_deg)),
        ("HEADING_OUTSIDE_VALUE", py_float(d.heading.outside_value)),
        ("STEP_COST_ON", py_bool(d.enabled(Term::StepCost)).into()),
        ("STEP_COST", py_float(d.step_cost.cost)),
        (
            "LINE_DISTANCE_ON",
            py_bool(d.enabled(Term::LineDistance)).into(),
        ),
        ("LINE_DISTANCE_WEIGHT", py_float(d.line_distance.weight)),
        (
            "LINE_DISTANCE_SHAPE",
            text(mode_name(&d.line_distance.shape)),
        ),
        ("LINE_DISTANCE_WIDTH_M", py_float(d.line_distance.width_m)),
        (
            "LINE_DISTANCE_OUTSIDE",
            py_float(d.line_distance.outside_value),
        ),
        ("LINE_SPEED_ON", py_bool(d.enabled(Term::LineSpeed)).into()),
        ("LINE_SPEED_WEIGHT", py_float(d.line_speed.weight)),
        (
            "LINE_SPEED_QUADRATIC",
            py_bool(d.line_speed.shape == VelocityShape::Quadratic).into(),
        ),
        ("LINE_SPEED_ALPHA", py_float(d.line_speed.alpha)),
        (
            "LINE_HEADING_ON",
            py_bool(d.enabled(Term::LineHeading)).into(),
        ),
        ("LINE_HEADING_WEIGHT", py_float(d.line_heading.weight)),
        (
            "LINE_HEADING_COSINE",
            py_bool(d.line_heading.shape == HeadingShape::Cosine).into(),
        ),
        ("LINE_LOOKAHEAD_M", py_float(d.line_heading.lookahead_m)),
        (
            "LINE_HEADING_THRESHOLD_DEG",
            py_float(d.line_heading.threshold_deg),
        ),
        (
            "LINE_HEADING_OUTSIDE",
            py_float(d.line_heading.outside_value),
        ),
        ("PACE_ON", py_bool(d.enabled(Term::Pace)).into()),
        ("PACE_WEIGHT", py_float(d.pace.weight)),
        ("PACE_FAST_SHARE", py_float(d.pace.fast_share)),
        ("PACE_SLOW_SHARE", py_float(d.pace.slow_share)),
        ("PACE_MIN_PROGRESS_PCT", py_float(d.pace.min_progress_pct)),
        (
            "PACE_FINISH_BONUS_PER_STEP",
            py_float(d.pace.finish_bonus_per_step),
        ),
        (
            "LINE_LAP_S",
            py_float(line.map_or(0.0, LineTable::lap_from_rest_secs)),
        ),
        (
            "RACING_LINE",
            line.map_or_else(|| "()".to_owned(), line_tuple),
        ),
        (
            "OBJECT_CLEARANCE_ON",
            py_bool(d.enabled(Term::ObjectClearance)).into(),
        ),
        (
            "OBJECT_CLEARANCE_WEIGHT",
            py_float(d.object_clearance.weight),
        ),
        ("OBJECT_AHEAD_M", py_float(d.object_clearance.ahead_m)),
        ("OBJECT_BEHIND_M", py_float(d.object_clearance.behind_m)),
        ("OBJECT_CLEAR_M", py_float(d.object_clearance.clear_m)),
        (
            "SAMPLE_AVOID_ON",
            py_bool(d.enabled(Term::SampleAvoid)).into(),
        ),
        ("SAMPLE_AVOID_WEIGHT", py_float(d.sample_avoid.weight)),
        ("BASE_REWARD", py_float(d.base_reward)),
        ("ZIGZAG_ON", py_bool(d.zigzag.enabled).into()),
        ("ZIGZAG_THRESHOLD_DEG", py_float(d.zigzag.threshold_deg)),
        ("ZIGZAG_FACTOR", py_float(d.zigzag.factor)),
        ("OFFTRACK_ON", py_bool(d.offtrack.enabled).into()),
        (
            "OFFTRACK_ANY_WHEEL",
            py_bool(d.offtrack.condition == OffTrackCondition::AnyWheelOff).into(),
        ),
        ("OFFTRACK_REWARD", py_float(d.offtrack.reward)),
        ("REWARD_LIMIT", py_float(REWARD_LIMIT)),
        ("PROGRESS_JUMP_PCT", py_float(PROGRESS_JUMP_PCT)),
    ]
}

/// A top-level `NAME = value  # comment` line of the template: (NAME, the comment with its
/// two leading spaces, or "").
fn constant_line(line: &str) -> Option<(&str, &str)> {
    let (name, rest) = line.split_once(" = ")?;
    let is_name = !name.is_empty()
        && name.starts_with(|c: char| c.is_ascii_uppercase())
        && name
            .chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_');
    is_name.then(|| (name, rest.find("  # ").map_or("", |at| &rest[at..])))
}

/// `template` with its slots filled: the `# {header}` line by the header, `{word}` in comment
/// lines by `words`, and the value of each constant line named in `constants`; the lines of a
/// section `sections` turns off are left out, and the section markers always.
fn fill(
    template: &str,
    header: &[String],
    words: &[(&str, String)],
    constants: &[(&str, String)],
    sections: &[(&str, bool)],
) -> String {
    let mut out = String::with_capacity(template.len() + 1024);
    let mut skipping: Option<&str> = None;
    for line in template.split_inclusive('\n') {
        let (line, newline) = line.strip_suffix('\n').map_or((line, ""), |l| (l, "\n"));
        let marker = line.trim_start();
        if let Some(name) = marker
            .strip_prefix("# {if ")
            .and_then(|rest| rest.strip_suffix('}'))
        {
            let on = sections.iter().any(|(n, keep)| *n == name && *keep);
            if !on {
                skipping = Some(name);
            }
            continue;
        }
        if let Some(name) = marker
            .strip_prefix("# {end ")
            .and_then(|rest| rest.strip_suffix('}'))
        {
            if skipping == Some(name) {
                skipping = None;
            }
            continue;
        }
        if skipping.is_some() {
            continue;
        }
        if line == "# {header}" {
            for text in header {
                out.push('#');
                if !text.is_empty() {
                    out.push(' ');
                    out.push_str(text);
                }
                out.push('\n');
            }
            continue;
        }
        if line.starts_with('#') {
            let mut text = line.to_owned();
            for (word, value) in words {
                text = text.replace(&format!("{{{word}}}"), value);
            }
            out.push_str(&text);
        } else if let Some((name, comment)) = constant_line(line)
            && let Some((_, value)) = constants.iter().find(|(n, _)| *n == name)
        {
            out.push_str(name);
            out.push_str(" = ");
            out.push_str(value);
            out.push_str(comment);
        } else {
            out.push_str(line);
        }
        out.push_str(newline);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::presets;

    #[test]
    fn every_constant_of_the_template_is_a_slot_and_every_slot_is_in_the_template() {
        let template_names: Vec<&str> = TEMPLATE
            .lines()
            .filter_map(constant_line)
            .map(|(name, _)| name)
            .collect();
        let slots: Vec<&str> = constants(&Design::default(), None)
            .iter()
            .map(|(name, _)| *name)
            .collect();
        assert_eq!(template_names, slots);
    }

    #[test]
    fn every_word_of_the_comments_is_filled() {
        let header = vec!["a header".to_owned(), String::new()];
        for name in presets::PRESETS.iter().map(|p| p.name) {
            let text = source(&presets::preset(name).unwrap(), None, &header);
            assert!(text.starts_with("# a header\n#\n#\n# Terms on: "), "{name}");
            for line in text.lines().filter(|l| l.starts_with('#')) {
                assert!(!line.contains(['{', '}']), "{name}: {line}");
            }
        }
    }

    #[test]
    fn a_constant_takes_the_designs_value_and_keeps_its_comment() {
        let mut design = presets::preset("paper").unwrap();
        design.progress.epsilon.fixed_m = 0.25;
        design.progress.epsilon.alpha = 0.75;
        let text = source(&design, None, &[]);
        assert!(text.contains("\nEPSILON_FIXED_M = 0.25\n"));
        assert!(
            text.contains("\nEPSILON_ALPHA = 0.75  # adaptive: eps = alpha * mean(dL of last W)\n")
        );
    }
}
