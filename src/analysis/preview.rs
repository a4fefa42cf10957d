//! A real run beside the preview's own training of it: the same track, reward, action space
//! and hyperparameters trained by our PPO in our simulator, iteration for iteration, and the
//! evaluation's laps against the preview's lap. What it says is the first measure of how well
//! the preview predicts DeepRacer (issue 42; docs/targets.md records it for the runs of
//! `../shared/logs/runs`).
//!
//! Like with like: a DeepRacer training log holds the exploring episodes (the stochastic
//! policy's, from the round-robin starts), so the preview's side is its exploring episodes too
//! ([`crate::train::Explored`]), not its report episodes.

use std::rc::Rc;

use crate::analysis::run::{EvaluationRow, IterationRow};
use crate::deepracer::action_space::ActionSpace;
use crate::deepracer::objects::Scenario;
use crate::deepracer::run::Run;
use crate::deepracer::run::facts::MetricsEntry;
use crate::reward::{RewardFailure, RewardProgram};
use crate::sim::Simulator;
use crate::track::Track;
use crate::train::ppo::{Hyperparameters, PpoSettings};
use crate::train::{Iteration, LearnerSettings};

/// How a run was trained, as the preview trains it again, and what had to be assumed.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSetup {
    pub action_space: ActionSpace,
    pub scenario: Scenario,
    pub hyperparameters: Hyperparameters,
    /// The real learning curve ([`real_curve`]) and where it was read from.
    pub real: Vec<RealIteration>,
    pub source: RealSource,
    /// What the run did not say, or not readably, and what the preview takes instead.
    pub notes: Vec<String>,
}

impl RunSetup {
    /// `run`'s setup; `rows` its analysed training iterations (the simtrace's).
    pub fn of(run: &Run, rows: &[IterationRow]) -> Self {
        let mut notes = Vec::new();
        let action_space = run.facts.action_space.clone().unwrap_or_else(|| {
            let default = ActionSpace::default();
            notes.push(format!(
                "the run does not say its action space: the preview's default ({})",
                default.summary()
            ));
            default
        });
        let scenario = run.facts.scenario().unwrap_or_else(|e| {
            notes.push(format!("the run's race is unreadable ({e}): a time trial"));
            Scenario::default()
        });
        let hyperparameters = if run.facts.hyperparameters.is_empty() {
            notes.push(
                "the run does not say its hyperparameters: the console's defaults".to_owned(),
            );
            Hyperparameters::default()
        } else {
            let text = serde_json::to_string(&run.facts.hyperparameters).unwrap_or_default();
            Hyperparameters::from_json("the run's hyperparameters", &text).unwrap_or_else(|e| {
                notes.push(format!("{e}: the console's defaults instead"));
                Hyperparameters::default()
            })
        };
        let per_iteration = hyperparameters.num_episodes_between_training / run.workers.max(1);
        let (real, source) = real_curve(rows, &run.training_metrics, per_iteration);
        if source == RealSource::Metrics {
            notes.push(format!(
                "the real curve is the training metrics' ({} iterations of {per_iteration} \
                 episodes; the simtrace holds {})",
                real.len(),
                rows.len()
            ));
        }
        Self {
            action_space,
            scenario,
            hyperparameters,
            real,
            source,
            notes,
        }
    }

    /// The simulator of the preview's training on `track`.
    pub fn simulator<'t>(&self, track: &'t Track) -> Simulator<'t> {
        let mut sim = Simulator::new(track);
        sim.action_space = self.action_space.clone();
        sim.obstacles = self.scenario.obstacles.clone();
        sim.bots = self.scenario.bots.clone();
        sim
    }

    /// PPO at the run's hyperparameters, with `seed`.
    pub fn learner_settings(&self, seed: u64) -> LearnerSettings {
        LearnerSettings::Ppo(PpoSettings {
            hyperparameters: self.hyperparameters.clone(),
            seed,
            ..PpoSettings::default()
        })
    }
}

/// One preview training: a seed's learning curve and its policy's lap from the start line.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviewRun {
    pub seed: u64,
    pub iterations: Vec<Iteration>,
    /// The trained policy's lap from the start line (its mean action), when it laps.
    pub lap_secs: Option<f64>,
    /// How far that episode got (%).
    pub lap_progress_pct: f64,
}

/// Train the preview as `setup` says on `sim` ([`RunSetup::simulator`]) for `iterations` with
/// `seed`, then drive its policy once from the start line.
pub fn preview_run(
    setup: &RunSetup,
    sim: &Simulator<'_>,
    program: Rc<dyn RewardProgram>,
    iterations: usize,
    seed: u64,
) -> Result<PreviewRun, RewardFailure> {
    let mut learner = setup.learner_settings(seed).build(sim, program);
    let mut curve = Vec::with_capacity(iterations);
    for _ in 0..iterations {
        curve.push(learner.iterate(sim)?);
    }
    Ok(finish_run(sim, seed, curve, &learner.policy()))
}

/// A finished preview training: `policy` driven once from the start line for its lap (the lap
/// does not depend on the reward, so no reward is called).
pub fn finish_run(
    sim: &Simulator<'_>,
    seed: u64,
    iterations: Vec<Iteration>,
    policy: &crate::policy::Policy,
) -> PreviewRun {
    let mut driver = crate::policy::PolicyDriver::new(policy, sim.track);
    let mut recorder = crate::reward::host::Recorder::default();
    let lap = sim.run_numbered_episode(&mut driver, &mut recorder, 0.0, 0);
    PreviewRun {
        seed,
        iterations,
        lap_secs: lap.lap_time_secs(),
        lap_progress_pct: lap.completion_pct(),
    }
}

/// One iteration of the real run's training: its episodes' share of laps and mean progress.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RealIteration {
    pub iteration: usize,
    pub episodes: usize,
    pub completion_pct: f64,
    pub progress_pct: f64,
}

/// Where the real curve was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RealSource {
    /// The training metrics file: every episode, even where the archive holds the simtrace of
    /// the first iterations only.
    Metrics,
    /// The simtrace's episodes.
    Simtrace,
}

/// The real learning curve: from the training metrics (`episodes_per_iteration` episodes an
/// iteration, numbered from 1) when they hold more iterations than the simtrace's `rows`,
/// else from the simtrace.
pub fn real_curve(
    rows: &[IterationRow],
    metrics: &[MetricsEntry],
    episodes_per_iteration: usize,
) -> (Vec<RealIteration>, RealSource) {
    let from_rows: Vec<RealIteration> = rows
        .iter()
        .map(|r| RealIteration {
            iteration: r.iteration,
            episodes: r.episodes,
            completion_pct: 100.0 * r.completion_rate,
            progress_pct: r.mean_progress,
        })
        .collect();
    let per = episodes_per_iteration.max(1);
    let mut by_iteration: Vec<Vec<(f64, bool)>> = Vec::new();
    for entry in metrics
        .iter()
        .filter(|m| m.phase.as_deref() == Some("training"))
    {
        let (Some(episode), Some(progress)) = (entry.episode, entry.completion_percentage) else {
            continue;
        };
        if episode == 0 || !progress.is_finite() {
            continue;
        }
        let iteration = (episode as usize - 1) / per;
        if by_iteration.len() <= iteration {
            by_iteration.resize(iteration + 1, Vec::new());
        }
        let lap = entry
            .episode_status
            .as_deref()
            .is_some_and(|s| s.eq_ignore_ascii_case("lap complete"));
        by_iteration[iteration].push((progress, lap));
    }
    let from_metrics: Vec<RealIteration> = by_iteration
        .iter()
        .enumerate()
        .filter(|(_, episodes)| !episodes.is_empty())
        .map(|(iteration, episodes)| {
            let n = episodes.len() as f64;
            RealIteration {
                iteration,
                episodes: episodes.len(),
                completion_pct: 100.0 * episodes.iter().filter(|(_, lap)| *lap).count() as f64 / n,
                progress_pct: episodes.iter().map(|(p, _)| p).sum::<f64>() / n,
            }
        })
        .collect();
    if from_metrics.len() > from_rows.len() {
        (from_metrics, RealSource::Metrics)
    } else {
        (from_rows, RealSource::Simtrace)
    }
}

/// One iteration of both: the real run's training episodes and the preview's exploring ones
/// (means over its seeds).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ComparedIteration {
    pub iteration: usize,
    pub real_episodes: usize,
    pub real_completion_pct: f64,
    pub real_progress_pct: f64,
    pub preview_completion_pct: Option<f64>,
    pub preview_progress_pct: Option<f64>,
    /// The lowest and highest seed's mean progress.
    pub preview_progress_range_pct: Option<(f64, f64)>,
}

/// The real run against the preview's.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PreviewComparison {
    pub iterations: Vec<ComparedIteration>,
    /// The evaluation's laps (the metrics file's clock where it has one), in trial order.
    #[serde(rename = "real_laps_s")]
    pub real_laps_secs: Vec<f64>,
    /// Each seed's lap from the start line.
    #[serde(rename = "preview_laps_s")]
    pub preview_laps_secs: Vec<Option<f64>>,
    /// Mean over the compared iterations of preview − real mean progress (points).
    pub progress_gap_points: Option<f64>,
    /// Mean of |preview − real| mean progress (points).
    pub progress_abs_gap_points: Option<f64>,
    /// Preview's best lap over the real best, − 1 (−0.1: the preview is 10 % faster).
    pub lap_ratio_minus_one: Option<f64>,
    /// Where they agree and where they part, in words.
    pub findings: Vec<String>,
}

/// Progress within this many points, on average, counts as agreeing.
pub const AGREE_PROGRESS_POINTS: f64 = 5.0;

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// The first iteration whose value is the curve's peak, and the peak.
fn peak(values: &[(usize, f64)]) -> Option<(usize, f64)> {
    let top = values
        .iter()
        .map(|(_, v)| *v)
        .fold(f64::NEG_INFINITY, f64::max);
    values
        .iter()
        .find(|(_, v)| *v >= top)
        .map(|(i, v)| (*i, *v))
}

/// The run's training iterations ([`real_curve`]) against the preview's, and its evaluation's
/// laps (`evaluation`) against the preview's.
pub fn compare(
    real: &[RealIteration],
    evaluation: &[EvaluationRow],
    previews: &[PreviewRun],
) -> PreviewComparison {
    let iterations: Vec<ComparedIteration> = real
        .iter()
        .map(|row| {
            let explored: Vec<_> = previews
                .iter()
                .filter_map(|p| p.iterations.get(row.iteration).and_then(|i| i.explored))
                .collect();
            let progress: Vec<f64> = explored.iter().map(|e| e.mean_progress_pct).collect();
            ComparedIteration {
                iteration: row.iteration,
                real_episodes: row.episodes,
                real_completion_pct: row.completion_pct,
                real_progress_pct: row.progress_pct,
                preview_completion_pct: mean(explored.iter().map(|e| e.completion_pct)),
                preview_progress_pct: mean(progress.iter().copied()),
                preview_progress_range_pct: (!progress.is_empty()).then(|| {
                    (
                        progress.iter().copied().fold(f64::INFINITY, f64::min),
                        progress.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    )
                }),
            }
        })
        .collect();
    let gaps: Vec<f64> = iterations
        .iter()
        .filter_map(|i| i.preview_progress_pct.map(|p| p - i.real_progress_pct))
        .collect();
    let real_laps_secs: Vec<f64> = evaluation
        .iter()
        .filter_map(|e| e.metrics_lap_secs.or(e.lap_secs))
        .filter(|t| t.is_finite())
        .collect();
    let preview_laps_secs: Vec<Option<f64>> = previews.iter().map(|p| p.lap_secs).collect();
    let best_real = real_laps_secs.iter().copied().reduce(f64::min);
    let best_preview = preview_laps_secs.iter().flatten().copied().reduce(f64::min);
    let mut comparison = PreviewComparison {
        progress_gap_points: mean(gaps.iter().copied()),
        progress_abs_gap_points: mean(gaps.iter().map(|g| g.abs())),
        lap_ratio_minus_one: best_real
            .zip(best_preview)
            .map(|(real, preview)| preview / real - 1.0),
        iterations,
        real_laps_secs,
        preview_laps_secs,
        findings: Vec::new(),
    };
    comparison.findings = findings(&comparison, previews);
    comparison
}

fn findings(c: &PreviewComparison, previews: &[PreviewRun]) -> Vec<String> {
    let mut out = Vec::new();
    let compared: Vec<&ComparedIteration> = c
        .iterations
        .iter()
        .filter(|i| i.preview_progress_pct.is_some())
        .collect();
    if compared.is_empty() {
        out.push("no iteration to compare: the run has no training episodes".to_owned());
    } else {
        let real: Vec<(usize, f64)> = compared
            .iter()
            .map(|i| (i.iteration, i.real_completion_pct))
            .collect();
        let preview: Vec<(usize, f64)> = compared
            .iter()
            .filter_map(|i| i.preview_completion_pct.map(|p| (i.iteration, p)))
            .collect();
        let n = compared.len();
        match (peak(&real), peak(&preview)) {
            (Some((ri, rv)), Some((pi, pv))) if rv >= 100.0 && pv >= 100.0 => out.push(format!(
                "real completion reached 100 % by iteration {ri}; the preview's by iteration {pi}"
            )),
            (Some((ri, rv)), Some((pi, pv))) => out.push(format!(
                "in {n} iteration(s) real completion peaked at {rv:.0} % (iteration {ri}), the \
                 preview's at {pv:.0} % (iteration {pi}): they {}",
                if (rv - pv).abs() <= 10.0 {
                    "agree within 10 points"
                } else {
                    "part"
                }
            )),
            _ => {}
        }
        if let (Some(gap), Some(abs_gap)) = (c.progress_gap_points, c.progress_abs_gap_points) {
            let span = |values: Vec<f64>| {
                let low = values.iter().copied().fold(f64::INFINITY, f64::min);
                let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!("{low:.1}–{high:.1} %")
            };
            out.push(format!(
                "mean progress per iteration: real {}, the preview's {}; the preview is {:.1} \
                 points {} on average (mean |gap| {abs_gap:.1} points): they {}",
                span(compared.iter().map(|i| i.real_progress_pct).collect()),
                span(
                    compared
                        .iter()
                        .filter_map(|i| i.preview_progress_pct)
                        .collect()
                ),
                gap.abs(),
                if gap >= 0.0 { "above" } else { "below" },
                if abs_gap <= AGREE_PROGRESS_POINTS {
                    "agree"
                } else {
                    "part"
                }
            ));
        }
    }
    let best_real = c.real_laps_secs.iter().copied().reduce(f64::min);
    let lapped = c.preview_laps_secs.iter().flatten().count();
    match (best_real, c.lap_ratio_minus_one) {
        (None, _) => out.push("the run has no evaluation lap to compare".to_owned()),
        (Some(real), Some(ratio)) => out.push(format!(
            "evaluation: the real best lap is {real:.2} s; the preview's policy laps in {:.2} s \
             from the start line ({lapped} of {} seed(s)), {:.0} % {}",
            real * (1.0 + ratio),
            previews.len(),
            100.0 * ratio.abs(),
            if ratio <= 0.0 { "faster" } else { "slower" }
        )),
        (Some(real), None) => out.push(format!(
            "evaluation: the real best lap is {real:.2} s; no preview policy laps after its \
             training (the furthest gets {:.0} % round)",
            previews
                .iter()
                .map(|p| p.lap_progress_pct)
                .fold(0.0, f64::max)
        )),
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::Explored;

    fn row(iteration: usize, completion_rate: f64, mean_progress: f64) -> RealIteration {
        RealIteration {
            iteration,
            episodes: 20,
            completion_pct: 100.0 * completion_rate,
            progress_pct: mean_progress,
        }
    }

    fn entry(episode: u64, progress: f64, status: &str) -> MetricsEntry {
        MetricsEntry {
            episode: Some(episode),
            phase: Some("training".to_owned()),
            completion_percentage: Some(progress),
            episode_status: Some(status.to_owned()),
            ..MetricsEntry::default()
        }
    }

    #[test]
    fn the_real_curve_comes_from_the_metrics_when_they_hold_more() {
        // Four episodes, two an iteration: (10, 30) and (100 lap, 50); an evaluation entry
        // is left out.
        let mut metrics = vec![
            entry(1, 10.0, "Off track"),
            entry(2, 30.0, "Off track"),
            entry(3, 100.0, "Lap complete"),
            entry(4, 50.0, "Off track"),
        ];
        metrics.push(MetricsEntry {
            phase: Some("evaluation".to_owned()),
            ..entry(2, 100.0, "Lap complete")
        });
        let (curve, source) = real_curve(&[], &metrics, 2);
        assert_eq!(source, RealSource::Metrics);
        assert_eq!(curve.len(), 2);
        assert_eq!(
            (curve[0].completion_pct, curve[0].progress_pct),
            (0.0, 20.0)
        );
        assert_eq!(
            (curve[1].completion_pct, curve[1].progress_pct),
            (50.0, 75.0)
        );
        // No more iterations than the simtrace: the simtrace's.
        let rows = vec![
            IterationRow {
                iteration: 0,
                episodes: 2,
                laps_complete: 0,
                crashes: 0,
                completion_rate: 0.0,
                mean_progress: 21.0,
                mean_reward_logged: 1.0,
                mean_reward_rescored: None,
                best_lap_secs: None,
                mean_lap_secs: None,
                steps: 10,
            };
            2
        ];
        let (curve, source) = real_curve(&rows, &metrics, 2);
        assert_eq!(source, RealSource::Simtrace);
        assert_eq!(curve[0].progress_pct, 21.0);
    }

    fn iteration(index: usize, completion_pct: f64, mean_progress_pct: f64) -> Iteration {
        Iteration {
            index,
            mean_return: 0.0,
            best_return: 0.0,
            completion_pct: 0.0,
            laps: 0,
            crashes: 0,
            lap_time_secs: None,
            steps: 0,
            explored: Some(Explored {
                episodes: 20,
                completion_pct,
                mean_progress_pct,
            }),
        }
    }

    fn laps(laps: &[f64]) -> Vec<EvaluationRow> {
        laps.iter()
            .enumerate()
            .map(|(i, t)| EvaluationRow {
                trial: i + 1,
                lap_secs: Some(t - 0.06),
                metrics_lap_secs: Some(*t),
                status: "lap_complete".to_owned(),
                progress: 100.0,
                off_track_count: None,
                reset_count: None,
            })
            .collect()
    }

    #[test]
    fn completion_and_progress_are_compared_iteration_for_iteration() {
        // Hand-worked: real 0, 50, 100 % completion and 10, 40, 100 % progress; the preview's
        // two seeds 100 % from iteration 1 with progress (20, 30), (90, 100), (100, 100).
        let real = vec![row(0, 0.0, 10.0), row(1, 0.5, 40.0), row(2, 1.0, 100.0)];
        let evaluation = laps(&[30.0, 28.0]);
        let previews: Vec<PreviewRun> = [(20.0, 90.0), (30.0, 100.0)]
            .iter()
            .enumerate()
            .map(|(seed, (first, second))| PreviewRun {
                seed: seed as u64,
                iterations: vec![
                    iteration(0, 0.0, *first),
                    iteration(1, 100.0, *second),
                    iteration(2, 100.0, 100.0),
                ],
                lap_secs: Some(if seed == 0 { 25.2 } else { 26.0 }),
                lap_progress_pct: 100.0,
            })
            .collect();
        let c = compare(&real, &evaluation, &previews);
        assert_eq!(c.iterations[0].preview_progress_pct, Some(25.0));
        assert_eq!(
            c.iterations[0].preview_progress_range_pct,
            Some((20.0, 30.0))
        );
        assert_eq!(c.iterations[1].preview_progress_pct, Some(95.0));
        // Gaps: 15, 55, 0 → mean 70/3; all positive, so |gap| is the same.
        let gap = c.progress_gap_points.unwrap();
        assert!((gap - 70.0 / 3.0).abs() < 1e-12, "{gap}");
        assert_eq!(c.progress_abs_gap_points, c.progress_gap_points);
        // The metrics file's laps, best 28; the preview's best 25.2: 10 % faster.
        assert_eq!(c.real_laps_secs, vec![30.0, 28.0]);
        assert!((c.lap_ratio_minus_one.unwrap() - (25.2 / 28.0 - 1.0)).abs() < 1e-12);
        assert_eq!(
            c.findings[0],
            "real completion reached 100 % by iteration 2; the preview's by iteration 1"
        );
        assert!(
            c.findings[1].contains("23.3 points above"),
            "{}",
            c.findings[1]
        );
        assert!(c.findings[1].ends_with("they part"), "{}", c.findings[1]);
        assert!(c.findings[2].contains("25.20 s"), "{}", c.findings[2]);
        assert!(c.findings[2].contains("10 % faster"), "{}", c.findings[2]);
    }

    #[test]
    fn a_preview_that_does_not_lap_says_how_far_it_got() {
        let real = vec![row(0, 0.0, 3.0)];
        let previews = vec![PreviewRun {
            seed: 0,
            iterations: vec![iteration(0, 0.0, 4.0)],
            lap_secs: None,
            lap_progress_pct: 12.4,
        }];
        let c = compare(&real, &laps(&[28.3]), &previews);
        assert!(c.findings[0].contains("peaked at 0 %"), "{}", c.findings[0]);
        assert!(c.findings[0].ends_with("agree within 10 points"));
        assert!(c.findings[1].ends_with("they agree"), "{}", c.findings[1]);
        assert!(c.findings[2].contains("12 % round"), "{}", c.findings[2]);
    }
}
