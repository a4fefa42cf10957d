//! The paper's five figures as data series, computed by the engine (`reward-studio figures`
//! draws them as PNG and CSV; the app's paper view plots the same series).
//!
//! 1. `velocity_alpha`: R_velocity against |v_target − v| for several α.
//! 2. `velocity_scatter`: the α = 3 scatter over random speeds in [0, 1] m/s.
//! 3. `progress_regularisation`: ΔProgress/ΔL against ΔProgress/(ΔL + ε) along the pure-pursuit
//!    lap of a built-in track.
//! 4. `steering_smooth_abrupt`: −k·|Δθ| for smooth against abrupt steering.
//! 5. `steering_curvature_weighting`: −k·|Δθ| against −k·|Δθ|·(1 − w_curve) along the
//!    pure-pursuit lap of a high-curvature track.

use crate::drivers::PurePursuit;
use crate::reward::design::{CurveWeightingMode, EpsilonMode, ProgressUnits};
use crate::reward::formulas::{steering_penalty, velocity_exponential};
use crate::reward::{Design, RewardEngine, Term};
use crate::sim::{Episode, Simulator};
use crate::track::Track;
use crate::util::rng::SplitMix64;

/// One named series of (x, y) points.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<[f64; 2]>,
    /// [`FigureKind::Intervals`]: each point's interval (low, high) of y; empty otherwise.
    pub bars: Vec<[f64; 2]>,
    /// Drawn dashed; solid and dashed series take their colours in turn from the start of the
    /// palette each, so a dashed series matches the solid one of its rank.
    pub dashed: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureKind {
    Lines,
    Scatter,
    /// Points joined by lines, each with a vertical interval ([`Series::bars`]); x on a
    /// logarithmic axis when it spans a decade or more.
    Intervals,
}

/// A figure: what to draw and how to label it.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// File stem of the PNG and CSV.
    pub id: &'static str,
    pub title: String,
    /// The formula(s) shown beside the figure.
    pub formula: String,
    pub x_label: String,
    pub y_label: String,
    pub kind: FigureKind,
    pub series: Vec<Series>,
}

impl Figure {
    /// Long-format CSV: `series,x,y` (and `low,high` for [`FigureKind::Intervals`]).
    pub fn to_csv(&self) -> String {
        let intervals = self.kind == FigureKind::Intervals;
        let mut out = String::from(if intervals {
            "series,x,y,low,high\n"
        } else {
            "series,x,y\n"
        });
        for series in &self.series {
            for (i, [x, y]) in series.points.iter().enumerate() {
                out.push_str(&format!("{},{x},{y}", csv_field(&series.name)));
                if intervals && let Some([low, high]) = series.bars.get(i) {
                    out.push_str(&format!(",{low},{high}"));
                }
                out.push('\n');
            }
        }
        out
    }
}

/// A CSV field: quoted (quotes doubled) when it holds a comma, a quote or a line break.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// The parameters the figures are drawn with (the paper's where it gives them).
#[derive(Clone, Debug, PartialEq)]
pub struct FigureSettings {
    pub alphas: Vec<f64>,
    pub scatter_alpha: f64,
    pub scatter_points: usize,
    pub seed: u64,
    pub target_mps: f64,
    pub epsilon_m: f64,
    pub k_per_deg: f64,
    pub gamma_m: f64,
    pub curvature_window: u32,
}

impl FigureSettings {
    /// The figures of `design`: its α, v_target, ε, k, γ and curvature window; the α sweep
    /// of figure 1 includes the design's α.
    pub fn of_design(design: &Design) -> Self {
        let mut settings = Self::default();
        let alpha = design.velocity.alpha;
        if !settings.alphas.contains(&alpha) {
            settings.alphas.push(alpha);
            settings.alphas.sort_by(f64::total_cmp);
        }
        settings.scatter_alpha = alpha;
        settings.target_mps = design.velocity.target_mps;
        settings.epsilon_m = design.progress.epsilon.fixed_m;
        settings.k_per_deg = design.steering.k_per_deg;
        settings.gamma_m = design.steering.gamma.value;
        settings.curvature_window = design.curvature.window;
        settings
    }
}

impl Default for FigureSettings {
    fn default() -> Self {
        Self {
            alphas: vec![1.0, 2.0, 3.0, 5.0, 10.0],
            scatter_alpha: 3.0,
            scatter_points: 300,
            seed: 2024,
            target_mps: 1.0,
            epsilon_m: 0.05,
            k_per_deg: 0.01,
            gamma_m: 1.0,
            curvature_window: 2,
        }
    }
}

/// Figure 1: e^(−α·e) for e ∈ [0, 1] m/s and each α.
pub fn velocity_alpha(settings: &FigureSettings) -> Figure {
    let series = settings
        .alphas
        .iter()
        .map(|&alpha| Series {
            name: format!("α = {alpha}"),
            bars: Vec::new(),
            dashed: false,
            points: (0..=100)
                .map(|i| {
                    let error = f64::from(i) / 100.0;
                    let v = settings.target_mps - error;
                    [error, velocity_exponential(alpha, settings.target_mps, v)]
                })
                .collect(),
        })
        .collect();
    Figure {
        id: "velocity_alpha",
        title: "Velocity reward against velocity error".to_owned(),
        formula: "R = e^(−α·|v_target − v|)".to_owned(),
        x_label: "|v_target − v| (m/s)".to_owned(),
        y_label: "R_velocity".to_owned(),
        kind: FigureKind::Lines,
        series,
    }
}

/// Figure 2: the α = 3 reward of random speeds in [0, 1] m/s.
pub fn velocity_scatter(settings: &FigureSettings) -> Figure {
    let mut rng = SplitMix64::new(settings.seed);
    let alpha = settings.scatter_alpha;
    let points = (0..settings.scatter_points)
        .map(|_| {
            let v = rng.uniform(0.0, 1.0);
            [
                (settings.target_mps - v).abs(),
                velocity_exponential(alpha, settings.target_mps, v),
            ]
        })
        .collect();
    Figure {
        id: "velocity_scatter",
        title: format!("Velocity reward of random speeds in [0, 1] m/s, α = {alpha}"),
        formula: format!(
            "R = e^(−{alpha}·|{} − v|), v ~ U[0, 1]",
            settings.target_mps
        ),
        x_label: "|v_target − v| (m/s)".to_owned(),
        y_label: "R_velocity".to_owned(),
        kind: FigureKind::Scatter,
        series: vec![Series {
            name: format!("α = {alpha}"),
            bars: Vec::new(),
            dashed: false,
            points,
        }],
    }
}

/// The pure-pursuit lap the track figures use (the paper's continuous 0.5–1 m/s space).
pub fn pure_pursuit_lap(track: &Track) -> Episode {
    let sim = Simulator::new(track);
    let mut engine = RewardEngine::new(Design::default());
    sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0)
}

/// Re-score an episode's params with `design` (a fresh process); (time, breakdown) per call.
fn rescore(episode: &Episode, design: Design) -> Vec<(f64, crate::reward::Breakdown)> {
    episode
        .rescored(&mut RewardEngine::new(design))
        .steps
        .into_iter()
        .filter_map(|s| Some((s.time_secs, s.reward?)))
        .collect()
}

/// Figure 3: the unregularised and regularised progress reward (per cent, as the paper
/// writes it) along a lap.
pub fn progress_regularisation(
    settings: &FigureSettings,
    track_name: &str,
    lap: &Episode,
) -> Figure {
    let design = |mode: EpsilonMode| {
        let mut d = Design::default();
        d.progress.enabled = true;
        d.progress.units = ProgressUnits::Percent;
        d.progress.epsilon.mode = mode;
        d.progress.epsilon.fixed_m = settings.epsilon_m;
        d
    };
    let series = |name: String, mode: EpsilonMode| Series {
        name,
        bars: Vec::new(),
        dashed: false,
        points: rescore(lap, design(mode))
            .into_iter()
            .map(|(t, b)| [t, b.term(Term::Progress).value])
            .collect(),
    };
    Figure {
        id: "progress_regularisation",
        title: format!("Progress reward along the pure-pursuit lap of {track_name}"),
        formula: format!(
            "R = ΔProgress / ΔL  against  R = ΔProgress / (ΔL + ε), ε = {} m",
            settings.epsilon_m
        ),
        x_label: "time (s)".to_owned(),
        y_label: "R_progress (% per m)".to_owned(),
        kind: FigureKind::Lines,
        series: vec![
            series("unregularised (ε = 0)".to_owned(), EpsilonMode::Zero),
            series(
                format!("regularised (ε = {} m)", settings.epsilon_m),
                EpsilonMode::Fixed,
            ),
        ],
    }
}

/// Figure 4: the penalty of a smooth (slow sine, ±10°) and an abrupt (random jumps within
/// ±30°) steering sequence over 100 steps.
pub fn steering_smooth_abrupt(settings: &FigureSettings) -> Figure {
    let mut rng = SplitMix64::new(settings.seed ^ 0x5eed);
    let smooth: Vec<f64> = (0..=100)
        .map(|t| 10.0 * (f64::from(t) * std::f64::consts::TAU / 50.0).sin())
        .collect();
    let abrupt: Vec<f64> = (0..=100).map(|_| rng.uniform(-30.0, 30.0)).collect();
    let penalty = |angles: &[f64]| -> Vec<[f64; 2]> {
        angles
            .windows(2)
            .enumerate()
            .map(|(t, w)| {
                [
                    (t + 1) as f64,
                    steering_penalty(settings.k_per_deg, w[1] - w[0], 0.0, 1.0),
                ]
            })
            .collect()
    };
    Figure {
        id: "steering_smooth_abrupt",
        title: "Steering penalty for smooth and abrupt steering".to_owned(),
        formula: format!(
            "R_steer = −k·|Δθ_steer|, k = {} per degree",
            settings.k_per_deg
        ),
        x_label: "step".to_owned(),
        y_label: "R_steer".to_owned(),
        kind: FigureKind::Lines,
        series: vec![
            Series {
                name: "smooth steering".to_owned(),
                bars: Vec::new(),
                dashed: false,
                points: penalty(&smooth),
            },
            Series {
                name: "abrupt steering".to_owned(),
                bars: Vec::new(),
                dashed: false,
                points: penalty(&abrupt),
            },
        ],
    }
}

/// Figure 5: the unweighted and curvature-weighted steering penalty along a lap.
pub fn steering_curvature_weighting(
    settings: &FigureSettings,
    track_name: &str,
    lap: &Episode,
) -> Figure {
    let design = |weighting: CurveWeightingMode| {
        let mut d = Design::default();
        d.curvature.window = settings.curvature_window;
        d.steering.enabled = true;
        d.steering.k_per_deg = settings.k_per_deg;
        d.steering.curve_weighting = weighting;
        d.steering.gamma.value = settings.gamma_m;
        d
    };
    let series = |name: &str, weighting: CurveWeightingMode| Series {
        name: name.to_owned(),
        bars: Vec::new(),
        dashed: false,
        points: rescore(lap, design(weighting))
            .into_iter()
            .map(|(t, b)| [t, b.term(Term::Steering).value])
            .collect(),
    };
    Figure {
        id: "steering_curvature_weighting",
        title: format!("Steering penalty along the pure-pursuit lap of {track_name}"),
        formula: format!(
            "R = −k·|Δθ|  against  R = −k·|Δθ|·(1 − min(γ·κ, 1)), k = {}, γ = {} m",
            settings.k_per_deg, settings.gamma_m
        ),
        x_label: "time (s)".to_owned(),
        y_label: "R_steer".to_owned(),
        kind: FigureKind::Lines,
        series: vec![
            series("unweighted", CurveWeightingMode::None),
            series("curvature-weighted", CurveWeightingMode::Linear),
        ],
    }
}

/// Mean |κ| of a track's centre line (window 2), to pick a high-curvature track.
pub fn mean_abs_curvature(track: &Track) -> f64 {
    let k = track.curvature_per_waypoint(2);
    k.iter().map(|x| x.abs()).sum::<f64>() / k.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_series_are_the_formula() {
        let f = velocity_alpha(&FigureSettings::default());
        assert_eq!(f.series.len(), 5);
        // α = 3 at error 0.5: e^(−1.5).
        let p = f.series[2].points[50];
        assert_eq!(p[0], 0.5);
        assert!((p[1] - (-1.5f64).exp()).abs() < 1e-15);
        let s = velocity_scatter(&FigureSettings::default());
        assert!(
            s.series[0]
                .points
                .iter()
                .all(|[e, r]| (r - (-3.0 * e).exp()).abs() < 1e-12 && (0.0..=1.0).contains(e))
        );
    }

    #[test]
    fn csv_is_long_format_with_quoted_names() {
        let f = Figure {
            id: "x",
            title: String::new(),
            formula: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            kind: FigureKind::Lines,
            series: vec![Series {
                name: "a, b".to_owned(),
                bars: Vec::new(),
                dashed: false,
                points: vec![[1.0, 2.5]],
            }],
        };
        assert_eq!(f.to_csv(), "series,x,y\n\"a, b\",1,2.5\n");
    }
}
