//! A sweep over one knob of a design (`steering.k_per_deg=0.01,0.1,1`): the values a parameter
//! takes across an experiment, and the designs they make — one per value, or one per
//! combination for several sweeps.
//!
//! ```
//! use reward_studio::reward::design::sweep::{Sweep, expand};
//! use reward_studio::reward::presets;
//! let sweep: Sweep = "steering.k_per_deg=0.01,0.1".parse().unwrap();
//! let variants = expand("paper", &presets::preset("paper").unwrap(), &[sweep]).unwrap();
//! assert_eq!(variants.len(), 2);
//! assert_eq!(variants[1].name, "paper k_per_deg=0.1");
//! assert_eq!(variants[1].design.steering.k_per_deg, 0.1);
//! ```

use std::str::FromStr;

use crate::reward::design::{Design, DesignError, KNOBS, Knob};

/// The values one knob takes.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub knob: &'static Knob,
    pub values: Vec<f64>,
}

impl FromStr for Sweep {
    type Err = String;

    /// `PATH=V1,V2,…`: a knob's JSON path (as in a design file) and one or more values inside
    /// its range, each given once.
    fn from_str(text: &str) -> Result<Self, String> {
        let Some((path, values)) = text.split_once('=') else {
            return Err(format!(
                "--sweep {text:?}: expected PATH=V1,V2,… (e.g. steering.k_per_deg=0.01,0.1)"
            ));
        };
        let path = path.trim();
        let knob = Knob::find(path).ok_or_else(|| unknown_knob(path))?;
        let mut parsed = Vec::new();
        for value in values.split(',').map(str::trim) {
            let v: f64 = value
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| format!("--sweep {path}: {value:?} is not a number"))?;
            if !(knob.min..=knob.max).contains(&v) {
                return Err(format!(
                    "--sweep {path}: {v} is outside its range {}–{}{}",
                    knob.min,
                    knob.max,
                    unit_suffix(knob)
                ));
            }
            if knob.integer && v.fract() != 0.0 {
                return Err(format!(
                    "--sweep {path}: {v} is not a whole number (a count)"
                ));
            }
            if parsed.contains(&v) {
                return Err(format!("--sweep {path}: {v} is given twice"));
            }
            parsed.push(v);
        }
        Ok(Self {
            knob,
            values: parsed,
        })
    }
}

fn unit_suffix(knob: &Knob) -> String {
    if knob.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", knob.unit)
    }
}

/// "no knob PATH", with the knobs whose paths share its last part or its section.
fn unknown_knob(path: &str) -> String {
    let last = path.rsplit('.').next().unwrap_or(path);
    let section = path.split('.').next().unwrap_or(path);
    let near: Vec<&str> = KNOBS
        .iter()
        .map(|k| k.path)
        .filter(|p| p.ends_with(last) || p.starts_with(&format!("{section}.")))
        .collect();
    if near.is_empty() {
        format!(
            "--sweep: no knob {path:?} (the knobs are the numeric fields of a design file: \
             `reward-studio design --preset paper` prints one)"
        )
    } else {
        format!(
            "--sweep: no knob {path:?}; did you mean {}?",
            near.join(", ")
        )
    }
}

/// One design of a sweep: the base design with the sweep's values set.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// The base name and the values, `paper k_per_deg=0.1` (the knob's last path part, or
    /// its whole path where two swept knobs share a last part).
    pub name: String,
    pub design: Design,
    /// The swept knobs' paths and values, in the order of the sweeps.
    pub point: Vec<(&'static str, f64)>,
}

/// Every combination of the sweeps' values applied to `design` (the first sweep varies
/// slowest); the design itself, named `name`, for no sweep. A value the design's other
/// settings make invalid is an error naming it.
pub fn expand(name: &str, design: &Design, sweeps: &[Sweep]) -> Result<Vec<Variant>, String> {
    let mut variants = vec![Variant {
        name: name.to_owned(),
        design: design.clone(),
        point: Vec::new(),
    }];
    for sweep in sweeps {
        let label = short_label(sweep.knob.path, sweeps);
        let mut next = Vec::with_capacity(variants.len() * sweep.values.len());
        for variant in &variants {
            for &value in &sweep.values {
                let mut design = variant.design.clone();
                (sweep.knob.set)(&mut design, value);
                design.validate().map_err(|problem| {
                    DesignError {
                        source: format!("{name} with {}={value}", sweep.knob.path),
                        problem,
                    }
                    .to_string()
                })?;
                let mut point = variant.point.clone();
                point.push((sweep.knob.path, value));
                next.push(Variant {
                    name: format!("{} {label}={value}", variant.name),
                    design,
                    point,
                });
            }
        }
        variants = next;
    }
    Ok(variants)
}

/// The last part of `path`, or the whole path where another sweep's knob ends the same way.
fn short_label(path: &'static str, sweeps: &[Sweep]) -> &'static str {
    let last = |p: &'static str| p.rsplit('.').next().unwrap_or(p);
    let shared = sweeps
        .iter()
        .filter(|s| s.knob.path != path && last(s.knob.path) == last(path))
        .count();
    if shared == 0 { last(path) } else { path }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::presets::preset;

    #[test]
    fn a_sweep_over_a_knob_makes_one_design_per_value() {
        let sweep: Sweep = "steering.k_per_deg=0.01, 0.05,0.2".parse().unwrap();
        let paper = preset("paper").unwrap();
        let variants = expand("paper", &paper, &[sweep]).unwrap();
        let ks: Vec<f64> = variants
            .iter()
            .map(|v| v.design.steering.k_per_deg)
            .collect();
        assert_eq!(ks, [0.01, 0.05, 0.2]);
        for v in &variants {
            // Only the swept knob differs from the base design.
            let mut back = v.design.clone();
            back.steering.k_per_deg = paper.steering.k_per_deg;
            assert_eq!(back, paper);
            assert_eq!(
                v.point,
                [("steering.k_per_deg", v.design.steering.k_per_deg)]
            );
        }
        assert_eq!(variants[2].name, "paper k_per_deg=0.2");
        assert_eq!(expand("paper", &paper, &[]).unwrap()[0].design, paper);
    }

    #[test]
    fn two_sweeps_make_every_combination_and_names_stay_apart() {
        let sweeps: Vec<Sweep> = [
            "segments.curve.steering=1,2",
            "segments.straight.steering=1,3",
        ]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
        let variants = expand("p", &preset("paper").unwrap(), &sweeps).unwrap();
        let names: Vec<&str> = variants.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "p segments.curve.steering=1 segments.straight.steering=1",
                "p segments.curve.steering=1 segments.straight.steering=3",
                "p segments.curve.steering=2 segments.straight.steering=1",
                "p segments.curve.steering=2 segments.straight.steering=3",
            ]
        );
        assert_eq!(variants[3].design.segments.curve.steering, 2.0);
        assert_eq!(variants[3].design.segments.straight.steering, 3.0);
    }

    #[test]
    fn bad_sweeps_say_what_is_wrong() {
        let err = |s: &str| s.parse::<Sweep>().unwrap_err();
        assert!(
            err("steering.k=0.1").contains("did you mean"),
            "{}",
            err("steering.k=0.1")
        );
        assert!(err("steering.k_per_deg").contains("expected PATH=V1,V2"));
        assert!(err("steering.k_per_deg=0.1,x").contains("\"x\" is not a number"));
        assert!(err("steering.k_per_deg=0.1,0.1").contains("given twice"));
        assert!(err("steering.k_per_deg=-1").contains("outside its range"));
        assert!(err("curvature.window=2.5").contains("not a whole number"));
        assert!(err("velocity.target_mps=nan").contains("not a number"));
    }
}
