//! Comparing two designs: the episode statistics of A and B side by side with their
//! difference ([`rows`]), and every setting in which the designs differ
//! ([`changed_parameters`]).

use crate::reward::Design;
use crate::sim::EpisodeMetrics;

/// One row of the table: a label, and the value of A and of B (None: not defined, e.g. no
/// lap time without a lap).
pub struct Row {
    pub label: &'static str,
    pub unit: &'static str,
    pub a: Option<f64>,
    pub b: Option<f64>,
    pub decimals: usize,
}

/// The statistics rows for A and B.
pub fn rows(a: &EpisodeMetrics, b: &EpisodeMetrics) -> Vec<Row> {
    let row = |label, unit, decimals, f: &dyn Fn(&EpisodeMetrics) -> Option<f64>| Row {
        label,
        unit,
        a: f(a),
        b: f(b),
        decimals,
    };
    vec![
        row("Lap time", "s", 2, &|m| m.lap_time_secs),
        row("Completion", "%", 1, &|m| Some(m.completion_pct)),
        row("Steps", "", 0, &|m| Some(m.steps as f64)),
        row("Off-track excursions", "", 0, &|m| {
            Some(m.off_track_count as f64)
        }),
        row("Mean |Δsteering|", "°", 2, &|m| {
            Some(m.mean_abs_steering_change_deg)
        }),
        row("Cross-track RMS", "m", 3, &|m| Some(m.cross_track_rms_m)),
        row("Mean speed", "m/s", 2, &|m| Some(m.mean_speed_mps)),
        row("Total reward", "", 3, &|m| Some(m.total_reward)),
        row("Mean reward", "", 4, &|m| Some(m.mean_reward)),
    ]
}

impl Row {
    /// B − A, when both are defined.
    pub fn difference(&self) -> Option<f64> {
        Some(self.b? - self.a?)
    }
}

/// Every setting that differs, as "path: a → b" (the JSON path of the design document:
/// values, modes and switches alike; the name and notes left out).
pub fn changed_parameters(a: &Design, b: &Design) -> Vec<String> {
    let mut out = Vec::new();
    let json = |d: &Design| serde_json::to_value(d).unwrap_or_default();
    diff_leaves("", &json(a), &json(b), &mut out);
    out.retain(|line| {
        !["name:", "notes:"]
            .iter()
            .any(|skip| line.starts_with(skip))
    });
    out
}

fn diff_leaves(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(ma), Value::Object(mb)) => {
            for (key, va) in ma {
                let child = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                diff_leaves(&child, va, mb.get(key).unwrap_or(&Value::Null), out);
            }
        }
        _ if a != b => {
            let show = |v: &Value| match v {
                Value::String(s) => s.clone(),
                Value::Bool(true) => "on".to_owned(),
                Value::Bool(false) => "off".to_owned(),
                other => other.to_string(),
            };
            out.push(format!("{path}: {} → {}", show(a), show(b)));
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::presets;

    #[test]
    fn the_changed_parameters_name_the_path_and_both_values() {
        let a = presets::preset("paper").unwrap();
        let mut b = a.clone();
        b.velocity.alpha = 5.0;
        b.centerline.enabled = !a.centerline.enabled;
        b.progress.epsilon.mode = crate::reward::design::EpsilonMode::Adaptive;
        b.name = "renamed".to_owned();
        let changed = changed_parameters(&a, &b);
        assert_eq!(
            changed,
            vec![
                format!(
                    "centerline.enabled: {} → {}",
                    if a.centerline.enabled { "on" } else { "off" },
                    if b.centerline.enabled { "on" } else { "off" }
                ),
                format!(
                    "progress.epsilon.mode: {:?} → adaptive",
                    serde_json::to_value(a.progress.epsilon.mode)
                        .unwrap()
                        .as_str()
                        .unwrap()
                )
                .replace('"', ""),
                "velocity.alpha: 3.0 → 5.0".to_owned(),
            ]
        );
        assert!(changed_parameters(&a, &a).is_empty());
    }

    #[test]
    fn a_row_differs_only_when_both_are_defined() {
        let mut a = EpisodeMetrics::default();
        let mut b = EpisodeMetrics::default();
        a.total_reward = 10.0;
        b.total_reward = 12.5;
        b.lap_time_secs = Some(20.0);
        let rows = rows(&a, &b);
        assert_eq!(rows[0].difference(), None);
        let total = rows.iter().find(|r| r.label == "Total reward").unwrap();
        assert_eq!(total.difference(), Some(2.5));
    }
}
