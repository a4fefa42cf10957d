//! Reading an experiment's runs ([`crate::train::experiment::Run`]) as a reviewer would: each
//! design's runs grouped with their mean, sample standard deviation and 95 % interval per
//! metric (whole laps, curves, straights), the difference of each design from the first at
//! the same sweep point with Welch's 95 % interval and the seeds that interval would need to
//! leave out 0, the learning curves and the figure of steering on curves against a swept knob.

use crate::analysis::figures::{Figure, FigureKind, Series};
use crate::train::experiment::Run;
use crate::util::stats::{
    Interval, mean_and_spread, mean_interval, seeds_to_resolve, welch_interval,
};

/// The confidence of every interval.
pub const CONFIDENCE: f64 = 0.95;

/// The largest seed count [`Difference::seeds_to_resolve`] looks for.
pub const MAX_SEEDS: usize = 10_000;

/// One number read from a run, with how to show it.
#[derive(Clone, Copy)]
pub struct Metric {
    /// A column name (CSV, JSON).
    pub id: &'static str,
    /// A header.
    pub label: &'static str,
    /// Shown as value × scale.
    pub scale: f64,
    pub digits: usize,
    pub get: fn(&Run) -> Option<f64>,
}

impl std::fmt::Debug for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.id)
    }
}

macro_rules! metric {
    ($id:literal, $label:literal, $scale:expr, $digits:expr, $get:expr) => {
        Metric {
            id: $id,
            label: $label,
            scale: $scale,
            digits: $digits,
            get: $get,
        }
    };
}

pub const COMPLETION: Metric = metric!("completion_rate", "completion %", 100.0, 1, |r| Some(
    r.completion_rate
));
pub const LAP: Metric = metric!("lap_time_secs", "lap s", 1.0, 2, |r| r.lap_time_secs);
pub const STEER: Metric = metric!(
    "mean_abs_steering_change_deg",
    "|Δsteer| °",
    1.0,
    3,
    |r| { Some(r.mean_abs_steering_change_deg) }
);
pub const STEER_RATE: Metric = metric!("steering_rate_rms_degps", "steer rate °/s", 1.0, 2, |r| {
    Some(r.steering_rate_rms_degps)
});
pub const CROSS_TRACK: Metric = metric!("cross_track_rms_m", "xtrack m", 1.0, 4, |r| Some(
    r.cross_track_rms_m
));
pub const SPEED: Metric = metric!("mean_speed_mps", "speed m/s", 1.0, 3, |r| r.mean_speed_mps);
pub const CURVE_SHARE: Metric = metric!("curve_step_share", "curve steps %", 100.0, 1, |r| Some(
    r.by_segment.curve_step_share()
));
pub const STEER_CURVES: Metric = metric!(
    "curves_mean_abs_steering_change_deg",
    "|Δsteer| ° curves",
    1.0,
    3,
    |r| r.by_segment.curves.mean_abs_steering_change_deg()
);
pub const STEER_STRAIGHTS: Metric = metric!(
    "straights_mean_abs_steering_change_deg",
    "|Δsteer| ° straights",
    1.0,
    3,
    |r| r.by_segment.straights.mean_abs_steering_change_deg()
);
pub const RATE_CURVES: Metric = metric!(
    "curves_steering_rate_rms_degps",
    "steer rate °/s curves",
    1.0,
    2,
    |r| r.by_segment.curves.steering_rate_rms_degps()
);
pub const RATE_STRAIGHTS: Metric = metric!(
    "straights_steering_rate_rms_degps",
    "steer rate °/s straights",
    1.0,
    2,
    |r| r.by_segment.straights.steering_rate_rms_degps()
);
pub const CROSS_CURVES: Metric =
    metric!("curves_cross_track_rms_m", "xtrack m curves", 1.0, 4, |r| r
        .by_segment
        .curves
        .cross_track_rms_m());
pub const CROSS_STRAIGHTS: Metric = metric!(
    "straights_cross_track_rms_m",
    "xtrack m straights",
    1.0,
    4,
    |r| r.by_segment.straights.cross_track_rms_m()
);

/// The whole-lap table's columns.
pub const LAP_METRICS: [Metric; 6] = [COMPLETION, LAP, SPEED, STEER, STEER_RATE, CROSS_TRACK];
/// The by-segment table's columns.
pub const SEGMENT_METRICS: [Metric; 7] = [
    CURVE_SHARE,
    STEER_CURVES,
    STEER_STRAIGHTS,
    RATE_CURVES,
    RATE_STRAIGHTS,
    CROSS_CURVES,
    CROSS_STRAIGHTS,
];
/// The metrics whose differences are reported.
pub const COMPARED: [Metric; 7] = [
    COMPLETION,
    LAP,
    STEER,
    STEER_CURVES,
    STEER_STRAIGHTS,
    RATE_CURVES,
    CROSS_CURVES,
];
/// Every column of the per-run CSV after design and seed.
pub const ALL_METRICS: [Metric; 12] = [
    COMPLETION,
    LAP,
    SPEED,
    STEER,
    STEER_RATE,
    CROSS_TRACK,
    STEER_CURVES,
    STEER_STRAIGHTS,
    RATE_CURVES,
    RATE_STRAIGHTS,
    CROSS_CURVES,
    CROSS_STRAIGHTS,
];

/// One design of the experiment (a sweep's variant): the base design it came from, its sweep
/// point and its runs (one per seed).
#[derive(Clone, Debug)]
pub struct Group<'a> {
    pub name: String,
    /// The design before the sweep (`paper`).
    pub base: String,
    /// The swept knobs' values (empty without a sweep).
    pub point: Vec<(&'static str, f64)>,
    pub runs: Vec<&'a Run>,
}

impl Group<'_> {
    /// The metric's values over the runs that have it (lap time: the runs with a lap).
    pub fn values(&self, metric: &Metric) -> Vec<f64> {
        self.runs
            .iter()
            .filter_map(|r| (metric.get)(r))
            .filter(|v| v.is_finite())
            .collect()
    }

    /// "m ± s" at the metric's scale and digits; "-" without a value.
    pub fn cell(&self, metric: &Metric) -> String {
        match mean_and_spread(&self.values(metric)) {
            Some((m, s)) => format!(
                "{:.d$} ± {:.d$}",
                m * metric.scale,
                s * metric.scale,
                d = metric.digits
            ),
            None => "-".to_owned(),
        }
    }
}

/// A design's difference from the first design at the same sweep point.
#[derive(Clone, Debug)]
pub struct Difference {
    /// "paper-unweighted k_per_deg=0.1 − paper k_per_deg=0.1".
    pub comparison: String,
    pub point: Vec<(&'static str, f64)>,
    pub metric: Metric,
    /// mean(this) − mean(first), Welch's interval, at the metric's scale.
    pub interval: Interval,
    /// The seeds per design the interval would need to leave out 0 at these spreads (`None`:
    /// more than [`MAX_SEEDS`], or no difference).
    pub seeds_to_resolve: Option<usize>,
    pub seeds: (usize, usize),
}

/// Each design's differences from the first design (`groups[0].base`) at the same point, for
/// each of `metrics`. Needs two runs a side.
pub fn differences(groups: &[Group<'_>], metrics: &[Metric]) -> Vec<Difference> {
    let Some(first) = groups.first().map(|g| g.base.clone()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for group in groups.iter().filter(|g| g.base != first) {
        let Some(reference) = groups
            .iter()
            .find(|g| g.base == first && g.point == group.point)
        else {
            continue;
        };
        for metric in metrics {
            let scaled = |g: &Group<'_>| -> Vec<f64> {
                g.values(metric).iter().map(|v| v * metric.scale).collect()
            };
            let (a, b) = (scaled(group), scaled(reference));
            let Some(interval) = welch_interval(&a, &b, CONFIDENCE) else {
                continue;
            };
            let sd = |v: &[f64]| mean_and_spread(v).map_or(0.0, |(_, s)| s);
            out.push(Difference {
                comparison: format!("{} − {}", group.name, reference.name),
                point: group.point.clone(),
                metric: *metric,
                interval,
                seeds_to_resolve: seeds_to_resolve(
                    interval.difference,
                    sd(&a),
                    sd(&b),
                    CONFIDENCE,
                    MAX_SEEDS,
                ),
                seeds: (a.len(), b.len()),
            });
        }
    }
    out
}

impl Difference {
    /// "+0.123 [−0.050, +0.296]" (a value that rounds to 0 as +0).
    pub fn cell(&self) -> String {
        let d = self.metric.digits;
        let signed = |v: f64| {
            let v = if self.rounds_to_zero(v) { 0.0 } else { v };
            format!("{v:+.d$}")
        };
        format!(
            "{} [{}, {}]",
            signed(self.interval.difference),
            signed(self.interval.low),
            signed(self.interval.high)
        )
    }

    fn rounds_to_zero(&self, v: f64) -> bool {
        (v * 10f64.powi(self.metric.digits as i32)).round() == 0.0
    }

    /// "resolved" (the interval leaves out 0), the seeds a side that would resolve it, "> 10000",
    /// or "-" for a difference that shows as 0.
    pub fn seeds_cell(&self) -> String {
        if self.rounds_to_zero(self.interval.difference) {
            "-".to_owned()
        } else if self.interval.excludes_zero() {
            "resolved".to_owned()
        } else {
            match self.seeds_to_resolve {
                Some(n) => n.to_string(),
                None => format!("> {MAX_SEEDS}"),
            }
        }
    }
}

/// The learning curves: per group, the mean over its seeds of each iteration's mean return.
pub fn learning_curves(groups: &[Group<'_>], title: String) -> Figure {
    let series = groups
        .iter()
        .map(|g| {
            let iterations = g
                .runs
                .iter()
                .map(|r| r.learning_curve.len())
                .max()
                .unwrap_or(0);
            let points = (0..iterations)
                .filter_map(|i| {
                    let values: Vec<f64> = g
                        .runs
                        .iter()
                        .filter_map(|r| r.learning_curve.get(i).copied())
                        .filter(|v| v.is_finite())
                        .collect();
                    mean_and_spread(&values).map(|(m, _)| [i as f64, m])
                })
                .collect();
            Series {
                name: g.name.clone(),
                points,
                bars: Vec::new(),
                // The first design solid, the others dashed: one colour per sweep point.
                dashed: g.base != groups[0].base,
            }
        })
        .collect();
    Figure {
        id: "learning_curves",
        title,
        formula: "mean over seeds of each iteration's mean return (the training episodes' summed \
                  reward)"
            .to_owned(),
        x_label: "iteration".to_owned(),
        y_label: "mean return".to_owned(),
        kind: FigureKind::Lines,
        series,
    }
}

/// `metric` against the one swept knob, per base design, with each point's 95 % interval of
/// the mean; `None` unless the groups vary one knob.
pub fn against_knob(groups: &[Group<'_>], metric: &Metric, title: String) -> Option<Figure> {
    let knob = groups.first()?.point.first()?.0;
    if groups
        .iter()
        .any(|g| g.point.len() != 1 || g.point[0].0 != knob)
    {
        return None;
    }
    let mut bases: Vec<&str> = Vec::new();
    for g in groups {
        if !bases.contains(&g.base.as_str()) {
            bases.push(&g.base);
        }
    }
    let series = bases
        .iter()
        .map(|base| {
            let mut points = Vec::new();
            let mut bars = Vec::new();
            for g in groups.iter().filter(|g| g.base == *base) {
                let values: Vec<f64> = g.values(metric).iter().map(|v| v * metric.scale).collect();
                let Some((mean, _)) = mean_and_spread(&values) else {
                    continue;
                };
                let bar =
                    mean_interval(&values, CONFIDENCE).map_or([mean, mean], |i| [i.low, i.high]);
                points.push([g.point[0].1, mean]);
                bars.push(bar);
            }
            Series {
                name: (*base).to_owned(),
                points,
                bars,
                dashed: false,
            }
        })
        .collect();
    Some(Figure {
        id: "steering_against_knob",
        title,
        formula: format!(
            "mean over seeds, bars: 95 % interval of the mean (t); {}",
            metric.label
        ),
        x_label: knob.to_owned(),
        y_label: metric.label.to_owned(),
        kind: FigureKind::Intervals,
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::segments::SegmentSmoothness;

    fn run(design: &str, seed: u64, completion: f64, steer: f64) -> Run {
        Run {
            design: design.to_owned(),
            seed,
            completion_rate: completion,
            lap_time_secs: (completion > 0.0).then_some(20.0 + steer),
            mean_abs_steering_change_deg: steer,
            steering_rate_rms_degps: 0.0,
            cross_track_rms_m: 0.0,
            mean_speed_mps: Some(1.0),
            by_segment: SegmentSmoothness::default(),
            training_steps: 0,
            learning_curve: vec![seed as f64, 2.0 * seed as f64],
        }
    }

    #[test]
    fn differences_pair_designs_at_the_same_point_with_welch_intervals() {
        let a: Vec<Run> = [1.0, 2.0, 3.0, 4.0, 5.0]
            .iter()
            .enumerate()
            .map(|(i, s)| run("a", i as u64, 1.0, *s))
            .collect();
        let b: Vec<Run> = [3.0, 4.0, 5.0, 6.0, 7.0]
            .iter()
            .enumerate()
            .map(|(i, s)| run("b", i as u64, 1.0, *s))
            .collect();
        let groups = vec![
            Group {
                name: "a k=1".into(),
                base: "a".into(),
                point: vec![("k", 1.0)],
                runs: a.iter().collect(),
            },
            Group {
                name: "b k=1".into(),
                base: "b".into(),
                point: vec![("k", 1.0)],
                runs: b.iter().collect(),
            },
            Group {
                name: "b k=2".into(),
                base: "b".into(),
                point: vec![("k", 2.0)],
                runs: b.iter().collect(),
            },
        ];
        let diffs = differences(&groups, &[STEER, COMPLETION]);
        // b k=2 has no partner; completion is 1 everywhere (a zero-width interval at 0).
        assert_eq!(diffs.len(), 2);
        let steer = &diffs[0];
        assert_eq!(steer.comparison, "b k=1 − a k=1");
        // The doc example of util::stats: 2 ± 2.306 with 8 degrees of freedom.
        assert_eq!(steer.interval.difference, 2.0);
        assert!((steer.interval.low + 0.306004).abs() < 1e-6);
        assert_eq!(steer.cell(), "+2.000 [-0.306, +4.306]");
        assert!(!steer.interval.excludes_zero());
        assert_eq!(
            steer.seeds_cell(),
            steer.seeds_to_resolve.unwrap().to_string()
        );
        assert_eq!(diffs[1].seeds_cell(), "-");
        assert_eq!(groups[0].cell(&STEER), "3.000 ± 1.581");
        let curves = learning_curves(&groups, String::new());
        assert_eq!(curves.series[0].points, [[0.0, 2.0], [1.0, 4.0]]);
        let figure = against_knob(&groups, &STEER, String::new()).unwrap();
        assert_eq!(figure.series.len(), 2);
        assert_eq!(figure.series[1].points, [[1.0, 5.0], [2.0, 5.0]]);
        let [low, high] = figure.series[0].bars[0];
        assert!((high - low - 2.0 * 2.776445 * 1.581139 / 5f64.sqrt()).abs() < 1e-4);
    }
}
