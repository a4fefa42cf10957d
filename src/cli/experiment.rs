//! `reward-studio experiment`: every design (and every point of its sweeps) trained with N
//! seeds on every core, each trained policy driven from the 20 round-robin starts; the tables
//! (whole laps, by segment, differences with Welch's intervals), the per-run CSV, the learning
//! curves and the figure against a swept knob.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::TrainerArgs;
use super::inputs::{load_track_arg, read_action_space};
use super::reward::{LoadedReward, describe_failure, load_named};
use crate::analysis::experiment::{
    ALL_METRICS, COMPARED, Group, LAP_METRICS, SEGMENT_METRICS, STEER_CURVES, against_knob,
    differences, learning_curves,
};
use crate::analysis::figures::csv_field;
use crate::reward::DesignOnTrack;
use crate::reward::RewardProgram;
use crate::reward::design::sweep::{Sweep, expand};
use crate::sim::Simulator;
use crate::sim::segments::SegmentSplit;
use crate::train::LearnerSettings;
use crate::train::experiment::{self as training, EVALUATION_STARTS, Run};

/// What a run is paid by, in a form every thread can start its own program from.
enum Reward {
    Design(Box<DesignOnTrack>),
    /// A Python file: each run starts its own python3 worker.
    Python(PathBuf),
}

/// One design of the experiment: a sweep's variant (or a design or Python file as given).
struct Variant {
    name: String,
    base: String,
    point: Vec<(&'static str, f64)>,
    reward: Reward,
    /// The reward's part of each run's key ([`Reward::key`]), made once per variant.
    reward_key: String,
}

impl Variant {
    fn new(name: String, base: String, point: Vec<(&'static str, f64)>, reward: Reward) -> Self {
        Self {
            name,
            base,
            point,
            reward_key: reward.key(),
            reward,
        }
    }
}

impl Reward {
    /// What a run's result depends on in the reward: the design's JSON and a hash of its
    /// racing line, or the Python file's text.
    fn key(&self) -> String {
        match self {
            Reward::Design(d) => format!(
                "design {} line {:?}",
                d.design.to_json(),
                d.line.as_ref().map(|l| fnv1a(&format!("{l:?}")))
            ),
            Reward::Python(path) => format!(
                "python {}",
                std::fs::read_to_string(path).unwrap_or_default()
            ),
        }
    }
}

/// The arguments of `reward-studio experiment`.
#[derive(Debug, clap::Args)]
pub struct ExperimentArgs {
    /// A built-in track id, or a path to a `.npy` route file or our `.json` track.
    #[arg(long)]
    pub track: String,
    /// Presets, design files or Python reward files, comma-separated
    /// (`paper,paper-unweighted,my_reward.py`).
    #[arg(long, value_delimiter = ',', required = true)]
    pub designs: Vec<String>,
    /// Seeds per design (0, 1, …).
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    #[command(flatten)]
    pub trainer: TrainerArgs,
    /// Training iterations per run.
    #[arg(long, default_value_t = 15)]
    pub iterations: usize,
    /// Also write one CSV row per run here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// A `model_metadata.json` with the action space (default: continuous 0.5–1 m/s, ±30°).
    #[arg(long)]
    pub action_space: Option<PathBuf>,
    /// Sweep a knob of every design: its path in a design file and the values
    /// (`steering.k_per_deg=0.01,0.1,1`); give several for every combination.
    #[arg(long, value_name = "PATH=V1,V2,…")]
    pub sweep: Vec<Sweep>,
    /// Worker threads (default: one per core); the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write everything into this folder: summary.txt, runs.csv, differences.csv,
    /// learning_curves_by_run.csv, learning_curves.png/.csv and, for one swept knob,
    /// steering_against_knob.png/.csv.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Curves are where κ ≥ this (1/m) (default: the first design's segment threshold,
    /// `segments.threshold_per_m`).
    #[arg(long, value_name = "PER_M")]
    pub curve_threshold: Option<f64>,
    /// Keep the runs already in `--out DIR` (DIR/runs/, one JSON each, written as each run
    /// ends) whose settings match, and train only the others: an interrupted experiment
    /// picks up where it stopped, and a finished one redraws its tables and figures.
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// Run only a deterministic share of the runs, for several machines: of the run list
    /// (designs × sweep points × seeds, in that order) the J-th when J mod N = I, counted from
    /// 0 as a Kubernetes Indexed Job's JOB_COMPLETION_INDEX. The runs go to --out DIR/runs/
    /// and no report is written; `--resume` without --shard on the union of every shard's
    /// runs/ writes the whole experiment's, byte for byte as one machine's.
    #[arg(long, value_name = "I/N", requires = "out", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
}

/// `--shard I/N`: this machine's share of the run list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    fn parse(text: &str) -> Result<Self, String> {
        let parsed = text
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if index < count => Ok(Self { index, count }),
            Some((index, count)) => Err(format!(
                "shard {index} of {count}: shards are numbered 0 to {}",
                count.saturating_sub(1)
            )),
            None => Err(format!("{text:?} is not I/N (0/4, 1/4, …)")),
        }
    }

    /// Whether the `j`-th run of the list is this shard's.
    fn takes(self, j: usize) -> bool {
        j % self.count == self.index
    }
}

pub fn run(args: &ExperimentArgs, out: &mut dyn Write) -> Result<(), String> {
    let ExperimentArgs {
        track,
        designs,
        seeds,
        trainer,
        iterations,
        csv,
        action_space,
        sweep,
        threads,
        out: out_dir,
        curve_threshold,
        resume,
        shard,
    } = args;
    let track_name = track.clone();
    let settings = trainer.settings()?;
    let track = load_track_arg(track)?;
    let mut sim = Simulator::new(&track);
    if let Some(path) = action_space {
        sim.action_space = read_action_space(path)?;
    }
    let loaded: Vec<LoadedReward> = designs
        .iter()
        .map(|name| load_named(name))
        .collect::<Result<_, _>>()?;
    let variants = variants(&loaded, designs, sweep, &sim)?;
    let split = segment_split(&loaded, &track, *curve_threshold);
    let all_jobs = variants.len() * *seeds as usize;
    let jobs: Vec<(usize, u64)> = (0..variants.len())
        .flat_map(|v| (0..*seeds).map(move |seed| (v, seed)))
        .enumerate()
        .filter(|(j, _)| shard.is_none_or(|s| s.takes(*j)))
        .map(|(_, job)| job)
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| format!("--threads: {e}"))?;
    let started = Instant::now();
    let done = AtomicUsize::new(0);
    let cache = out_dir.as_ref().map(|dir| RunCache {
        dir: dir.join("runs"),
        reuse: *resume,
    });
    if let Some(cache) = &cache {
        std::fs::create_dir_all(&cache.dir).map_err(|e| format!("{}: {e}", cache.dir.display()))?;
    }
    let runs: Vec<Run> = pool.install(|| {
        jobs.par_iter()
            .map(|&(v, seed)| {
                let variant = &variants[v];
                let settings = settings.clone().with_seed(seed);
                let key = run_key(&track_name, &sim, variant, &settings, *iterations, &split);
                let kept = cache.as_ref().and_then(|c| c.get(&key));
                let reused = kept.is_some();
                let r = match kept {
                    Some(r) => r,
                    None => {
                        let r = run_one(&sim, variant, &settings, *iterations, &split)
                            .map_err(|e| format!("{} seed {seed}: {e}", variant.name))?;
                        if let Some(cache) = &cache {
                            cache.put(&key, &r)?;
                        }
                        r
                    }
                };
                let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                eprintln!(
                    "[{k}/{}{}] {} seed {seed}: completion {:.0} %, lap {}, {:.1} s elapsed",
                    jobs.len(),
                    if reused { ", kept" } else { "" },
                    variant.name,
                    r.completion_rate * 100.0,
                    r.lap_time_secs
                        .map_or_else(|| "-".to_owned(), |t| format!("{t:.2} s")),
                    started.elapsed().as_secs_f64()
                );
                Ok(r)
            })
            .collect::<Result<Vec<Run>, String>>()
    })?;
    if let (Some(shard), Some(dir)) = (shard, out_dir) {
        let text = format!(
            "shard {}/{}: {} of the experiment's {all_jobs} runs are in {}; when every shard \
             is done, put their runs/ folders' files in one DIR/runs/ and run the same command \
             with --out DIR --resume and without --shard for the report\n",
            shard.index,
            shard.count,
            runs.len(),
            dir.join("runs").display()
        );
        return out
            .write_all(text.as_bytes())
            .map_err(|e| format!("could not write: {e}"));
    }
    let groups: Vec<Group<'_>> = variants
        .iter()
        .map(|v| Group {
            name: v.name.clone(),
            base: v.base.clone(),
            point: v.point.clone(),
            runs: runs.iter().filter(|r| r.design == v.name).collect(),
        })
        .collect();
    let heading = format!(
        "track {track_name}: {seeds} seeds per design, {iterations} iterations of {}, speeds \
         {}–{} m/s, evaluated from {EVALUATION_STARTS} round-robin starts; curves where κ ≥ {} /m \
         ({:.0} % of the track's waypoints)",
        settings.algorithm().label(),
        sim.action_space.min_speed_mps(),
        sim.action_space.max_speed_mps(),
        split.threshold_per_m,
        100.0 * split.curve_waypoint_share(),
    );
    let report = report(&heading, &groups);
    out.write_all(report.as_bytes())
        .map_err(|e| format!("could not write: {e}"))?;
    if let Some(path) = csv {
        write(path, &runs_csv(&runs))?;
    }
    if let Some(dir) = out_dir {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        write(&dir.join("summary.txt"), &report)?;
        write(&dir.join("runs.csv"), &runs_csv(&runs))?;
        write(&dir.join("differences.csv"), &differences_csv(&groups))?;
        write(&dir.join("learning_curves_by_run.csv"), &curves_csv(&runs))?;
        let title = format!(
            "Learning curves on {track_name} ({})",
            settings.algorithm().label()
        );
        super::figure_png::write(&learning_curves(&groups, title), dir)?;
        let title = format!(
            "Steering on curves against the swept knob, {track_name} ({})",
            settings.algorithm().label()
        );
        if let Some(figure) = against_knob(&groups, &STEER_CURVES, title) {
            super::figure_png::write(&figure, dir)?;
        }
    }
    Ok(())
}

/// Every design's variants: its sweeps' points for a design, the file itself for a Python
/// reward (a sweep sets a design's knobs). Named by the design's own name (a file's stem when
/// it has none), kept apart when two are named alike.
fn variants(
    loaded: &[LoadedReward],
    given: &[String],
    sweeps: &[Sweep],
    sim: &Simulator<'_>,
) -> Result<Vec<Variant>, String> {
    let mut names: Vec<String> = Vec::new();
    let mut out = Vec::new();
    for (reward, given) in loaded.iter().zip(given) {
        let mut base = display_name(reward, given);
        if names.contains(&base) {
            base = format!("{base} ({given})");
        }
        names.push(base.clone());
        match reward.as_design() {
            Some(design) => {
                for v in expand(&base, design, sweeps)? {
                    let reward = reward
                        .with_design(v.design)
                        .design_on_track(sim)?
                        .expect("a design's variant is a design");
                    out.push(Variant::new(
                        v.name,
                        base.clone(),
                        v.point,
                        Reward::Design(Box::new(reward)),
                    ));
                }
            }
            None => {
                if !sweeps.is_empty() {
                    eprintln!("{given}: a Python file has no design knobs; it runs as it is");
                }
                out.push(Variant::new(
                    base.clone(),
                    base,
                    Vec::new(),
                    Reward::Python(PathBuf::from(given)),
                ));
            }
        }
    }
    Ok(out)
}

/// A preset's name, a design file's `name` (else its stem), a Python file's file name.
fn display_name(reward: &LoadedReward, given: &str) -> String {
    let path = Path::new(given);
    let stem = || {
        path.file_stem()
            .map_or_else(|| given.to_owned(), |s| s.to_string_lossy().into_owned())
    };
    match reward.as_design() {
        Some(design) if !design.name.trim().is_empty() => design.name.trim().to_owned(),
        Some(_) => stem(),
        None => path
            .file_name()
            .map_or_else(|| given.to_owned(), |s| s.to_string_lossy().into_owned()),
    }
}

/// Curves and straights by the first design's threshold and curvature window (the defaults
/// for a Python file), or `--curve-threshold`.
fn segment_split(
    loaded: &[LoadedReward],
    track: &crate::track::Track,
    threshold: Option<f64>,
) -> SegmentSplit {
    let reference = loaded
        .iter()
        .find_map(|r| r.as_design().cloned())
        .unwrap_or_default();
    SegmentSplit::new(
        track,
        reference.curvature.window,
        threshold.unwrap_or(reference.segments.threshold_per_m),
    )
}

/// The runs already done, one JSON file each under `DIR/runs`, named by a hash of the run's
/// settings ([`run_key`]) and holding the key itself: `--resume` keeps a run whose key matches
/// (training is deterministic, so the same settings give the same run) and trains the rest.
struct RunCache {
    dir: PathBuf,
    reuse: bool,
}

#[derive(serde::Serialize, serde::Deserialize)]
struct CachedRun {
    key: String,
    run: Run,
}

impl RunCache {
    fn path(&self, key: &str) -> PathBuf {
        self.dir.join(format!("{:016x}.json", fnv1a(key)))
    }

    fn get(&self, key: &str) -> Option<Run> {
        if !self.reuse {
            return None;
        }
        let text = std::fs::read_to_string(self.path(key)).ok()?;
        let cached: CachedRun = serde_json::from_str(&text).ok()?;
        (cached.key == key).then_some(cached.run)
    }

    fn put(&self, key: &str, run: &Run) -> Result<(), String> {
        let cached = CachedRun {
            key: key.to_owned(),
            run: run.clone(),
        };
        let path = self.path(key);
        let text = serde_json::to_string(&cached).map_err(|e| e.to_string())?;
        write(&path, &text)
    }
}

/// FNV-1a, 64 bits: a file name for a key (the file holds the key, so a collision only costs
/// a rerun).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Everything a run's result depends on, as text: the build, the track, the simulator, the
/// trainer and its seed, the iterations, the reward (the design's JSON, or the Python file's
/// text) and the segment split.
fn run_key(
    track_name: &str,
    sim: &Simulator<'_>,
    variant: &Variant,
    settings: &LearnerSettings,
    iterations: usize,
    split: &SegmentSplit,
) -> String {
    format!(
        "reward-studio {} experiment run\nname {}\ntrack {track_name} {} m {} waypoints {:x}\n\
         simulator {:?} {:?} {} {} {} {} {}\ntrainer {settings:?}\niterations {iterations}\n\
         split {} {}\nreward {}\n",
        env!("CARGO_PKG_VERSION"),
        variant.name,
        sim.track.length_m(),
        sim.track.waypoints_m().len(),
        fnv1a(&format!("{:?}", sim.track.waypoints_m())),
        sim.model,
        sim.action_space,
        sim.is_reversed,
        sim.max_steps,
        sim.steering_noise_deg,
        sim.seed,
        sim.start_yaw_offset_rad,
        split.window,
        split.threshold_per_m,
        variant.reward_key,
    )
}

fn run_one(
    sim: &Simulator<'_>,
    variant: &Variant,
    settings: &LearnerSettings,
    iterations: usize,
    split: &SegmentSplit,
) -> Result<Run, String> {
    let program: std::rc::Rc<dyn RewardProgram> = match &variant.reward {
        Reward::Design(design) => std::rc::Rc::new(design.as_ref().clone()),
        Reward::Python(path) => super::reward::load_python(path)?.program_for(sim)?,
    };
    training::run(sim, &variant.name, &program, settings, iterations, split)
        .map_err(|failure| describe_failure(&variant.name, &failure))
}

/// The heading, the whole-lap table, the by-segment table and the differences.
fn report(heading: &str, groups: &[Group<'_>]) -> String {
    let mut text = format!("{heading}\n\nWhole laps (mean ± sample sd over seeds)\n");
    let table_of = |metrics: &[crate::analysis::experiment::Metric]| {
        let mut header = vec!["design".to_owned()];
        header.extend(metrics.iter().map(|m| m.label.to_owned()));
        let rows = groups
            .iter()
            .map(|g| {
                let mut row = vec![g.name.clone()];
                row.extend(metrics.iter().map(|m| g.cell(m)));
                row
            })
            .collect();
        aligned(header, rows)
    };
    text.push_str(&table_of(&LAP_METRICS));
    text.push_str(
        "\nBy segment (each run's steps over its 20 starts pooled; mean ± sample sd over seeds)\n",
    );
    text.push_str(&table_of(&SEGMENT_METRICS));
    let diffs = differences(groups, &COMPARED);
    if !diffs.is_empty() {
        text.push_str(&format!(
            "\nDifferences from {} at the same point: mean difference [95 % interval, Welch's t \
             with unequal variances]; seeds: runs with a value on each side; to resolve: seeds a \
             side for the interval to leave out 0 at these spreads\n",
            groups[0].base
        ));
        let rows = diffs
            .iter()
            .map(|d| {
                vec![
                    d.comparison.clone(),
                    d.metric.label.to_owned(),
                    d.cell(),
                    format!("{}/{}", d.seeds.0, d.seeds.1),
                    d.seeds_cell(),
                ]
            })
            .collect();
        text.push_str(&aligned(
            [
                "comparison",
                "metric",
                "difference [95 %]",
                "seeds",
                "to resolve",
            ]
            .map(str::to_owned)
            .to_vec(),
            rows,
        ));
    }
    text
}

/// A table with its first column left-aligned and the others right-aligned, every column as
/// wide as its widest cell (counted in characters).
fn aligned(header: Vec<String>, rows: Vec<Vec<String>>) -> String {
    let width = |column: usize| {
        std::iter::once(&header)
            .chain(&rows)
            .filter_map(|r| r.get(column))
            .map(|c| c.chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..header.len()).map(width).collect();
    let mut text = String::new();
    for row in std::iter::once(&header).chain(&rows) {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(i, cell)| {
                let pad = " ".repeat(widths[i] - cell.chars().count());
                if i == 0 {
                    format!("{cell}{pad}")
                } else {
                    format!("{pad}{cell}")
                }
            })
            .collect();
        text.push_str(cells.join("  ").trim_end());
        text.push('\n');
    }
    text
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// One row per run: design, seed, every metric (empty where a run has none), the curve share
/// and the training steps.
fn runs_csv(runs: &[Run]) -> String {
    let mut text = String::from("design,seed");
    for m in ALL_METRICS {
        text.push(',');
        text.push_str(m.id);
    }
    text.push_str(",curve_step_share,training_steps\n");
    for r in runs {
        text.push_str(&format!("{},{}", csv_field(&r.design), r.seed));
        for m in ALL_METRICS {
            text.push(',');
            if let Some(v) = (m.get)(r) {
                text.push_str(&v.to_string());
            }
        }
        text.push_str(&format!(
            ",{},{}\n",
            r.by_segment.curve_step_share(),
            r.training_steps
        ));
    }
    text
}

/// design, seed, iteration, mean return: every run's learning curve.
fn curves_csv(runs: &[Run]) -> String {
    let mut text = String::from("design,seed,iteration,mean_return\n");
    for r in runs {
        for (i, value) in r.learning_curve.iter().enumerate() {
            text.push_str(&format!(
                "{},{},{i},{value}\n",
                csv_field(&r.design),
                r.seed
            ));
        }
    }
    text
}

/// Every difference of [`report`]'s last table, at the metric's scale (its label says the unit:
/// completion in %).
fn differences_csv(groups: &[Group<'_>]) -> String {
    let mut text = String::from(
        "comparison,metric,label,difference,low_95,high_95,welch_dof,seeds_a,seeds_b,\
         seeds_to_resolve\n",
    );
    for d in differences(groups, &COMPARED) {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            csv_field(&d.comparison),
            d.metric.id,
            csv_field(d.metric.label),
            d.interval.difference,
            d.interval.low,
            d.interval.high,
            d.interval.dof,
            d.seeds.0,
            d.seeds.1,
            d.seeds_to_resolve
                .map_or_else(String::new, |n| n.to_string())
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_align_whatever_the_name_length() {
        let text = aligned(
            vec!["design".into(), "lap s".into()],
            vec![
                vec!["a".into(), "1.00 ± 0.10".into()],
                vec!["a much longer design name".into(), "12.00 ± 1.00".into()],
            ],
        );
        let lines: Vec<&str> = text.lines().collect();
        let widths: Vec<usize> = lines.iter().map(|l| l.chars().count()).collect();
        assert!(widths.iter().all(|w| *w == widths[0]), "{text}");
        assert!(lines[2].starts_with("a much longer design name  12.00 ± 1.00"));
    }
}
