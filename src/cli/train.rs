//! `reward-studio train` and `evaluate`.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use super::inputs::{load_track_arg, read_action_space};
use super::reward::{RewardArg, describe_failure};
use super::scenario::ScenarioArgs;
use crate::policy::Activation;
use crate::sim::Simulator;
use crate::train::ppo::{Hyperparameters, LossType, PpoSettings};
use crate::train::{Algorithm, LearnerSettings, TrainSettings};

impl TrainerArgs {
    /// The learner settings these flags ask for (`seed` is set per run).
    pub fn settings(&self) -> Result<LearnerSettings, String> {
        let hidden = self
            .hidden
            .as_deref()
            .map(|text| {
                text.split(',')
                    .filter(|s| !s.trim().is_empty())
                    .map(|s| {
                        s.trim()
                            .parse()
                            .map_err(|_| format!("--hidden: {s:?} is not a layer size"))
                    })
                    .collect::<Result<Vec<usize>, _>>()
            })
            .transpose()?;
        match self.algo {
            Algorithm::Ppo => {
                let h = self.ppo.hyperparameters()?;
                let defaults = PpoSettings::default();
                Ok(LearnerSettings::Ppo(PpoSettings {
                    hyperparameters: h,
                    hidden: hidden.unwrap_or(defaults.hidden),
                    activation: self.activation.unwrap_or(defaults.activation),
                    max_steps: self.max_steps,
                    ..defaults
                }))
            }
            Algorithm::Cem => {
                if self.ppo.any() || self.activation.is_some() {
                    return Err(
                        "the PPO hyperparameters and --activation need --algo ppo".to_owned()
                    );
                }
                Ok(LearnerSettings::Cem(TrainSettings {
                    max_steps: self.max_steps,
                    hidden: hidden.unwrap_or_default(),
                    ..TrainSettings::default()
                }))
            }
        }
    }
}

/// How `train` and `experiment` train: the algorithm and its settings.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct TrainerArgs {
    /// The trainer: `cem` (the fast preview) or `ppo` (DeepRacer-like clipped PPO).
    #[arg(long, value_enum, default_value_t = Algorithm::Cem)]
    pub algo: Algorithm,
    /// Hidden layer sizes, comma-separated (empty: a linear policy; default: none for CEM, 32
    /// for PPO).
    #[arg(long)]
    pub hidden: Option<String>,
    /// PPO: the hidden layers' activation, `tanh` (default) or `relu` (DeepRacer's own
    /// networks'); the policy file records it.
    #[arg(long, value_enum)]
    pub activation: Option<Activation>,
    /// The step cap of a training episode (default: 2.5 laps' worth at the top speed).
    #[arg(long)]
    pub max_steps: Option<u32>,
    #[command(flatten)]
    pub ppo: HyperparameterArgs,
}

/// PPO's hyperparameters as flags (`train`, `experiment`, `bundle`).
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct HyperparameterArgs {
    /// PPO: a DeepRacer `hyperparameters.json` (batch_size, num_epochs, lr, beta_entropy,
    /// discount_factor, loss_type, num_episodes_between_training); the flags below override it.
    #[arg(long)]
    pub hyperparameters: Option<PathBuf>,
    /// PPO: gradient descent batch size (console default 64).
    #[arg(long)]
    pub batch_size: Option<usize>,
    /// PPO: number of epochs (console default 10).
    #[arg(long)]
    pub num_epochs: Option<usize>,
    /// PPO: learning rate (console default 0.0003).
    #[arg(long)]
    pub lr: Option<f64>,
    /// PPO: entropy β (console default 0.01).
    #[arg(long)]
    pub beta_entropy: Option<f64>,
    /// PPO: discount factor (console default 0.999).
    #[arg(long)]
    pub discount_factor: Option<f64>,
    /// PPO: `huber` (console default) or `mse`.
    #[arg(long, value_enum)]
    pub loss_type: Option<LossType>,
    /// PPO: experience episodes between policy updates (console default 20).
    #[arg(long)]
    pub num_episodes_between_training: Option<usize>,
}

impl HyperparameterArgs {
    /// Whether any flag is given.
    pub fn any(&self) -> bool {
        self.hyperparameters.is_some()
            || self.batch_size.is_some()
            || self.num_epochs.is_some()
            || self.lr.is_some()
            || self.beta_entropy.is_some()
            || self.discount_factor.is_some()
            || self.loss_type.is_some()
            || self.num_episodes_between_training.is_some()
    }

    /// The file's hyperparameters (the console's defaults without one), the flags over them,
    /// checked against the console's ranges.
    pub fn hyperparameters(&self) -> Result<Hyperparameters, String> {
        let mut h = match &self.hyperparameters {
            Some(path) => {
                let name = path.display().to_string();
                let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
                Hyperparameters::from_json(&name, &text).map_err(|e| e.to_string())?
            }
            None => Hyperparameters::default(),
        };
        if let Some(v) = self.batch_size {
            h.batch_size = v;
        }
        if let Some(v) = self.num_epochs {
            h.num_epochs = v;
        }
        if let Some(v) = self.lr {
            h.lr = v;
        }
        if let Some(v) = self.beta_entropy {
            h.beta_entropy = v;
        }
        if let Some(v) = self.discount_factor {
            h.discount_factor = v;
        }
        if let Some(v) = self.loss_type {
            h.loss_type = v;
        }
        if let Some(v) = self.num_episodes_between_training {
            h.num_episodes_between_training = v;
        }
        h.validate()
            .map_err(|e| format!("PPO hyperparameters: {e}"))?;
        Ok(h)
    }
}

/// The arguments of `reward-studio train`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// A built-in track id, or a path to a `.npy` route file or our `.json` track.
    #[arg(long)]
    pub track: String,
    #[command(flatten)]
    pub reward: RewardArg,
    #[command(flatten)]
    pub trainer: TrainerArgs,
    /// Stop after this many seconds of training.
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Stop after this many iterations.
    #[arg(long, default_value_t = 50)]
    pub iterations: usize,
    /// A `model_metadata.json` with the action space (default: continuous 0.5–1 m/s, ±30°).
    #[arg(long)]
    pub action_space: Option<PathBuf>,
    /// Runs are deterministic for a seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Where to write the policy JSON.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: &TrainArgs, out: &mut dyn Write) -> Result<(), String> {
    let TrainArgs {
        track,
        reward,
        trainer,
        seconds,
        iterations,
        action_space,
        seed,
        scenario,
        out: out_path,
    } = args;
    let track_name = track.clone();
    let track = load_track_arg(track)?;
    let reward = reward.load()?;
    let mut sim = Simulator::new(&track);
    if let Some(path) = action_space {
        sim.action_space = read_action_space(path)?;
    }
    scenario.apply(&mut sim, *seed)?;
    let for_race = TrainSettings::for_race(sim.scenario().race_type());
    let settings = match trainer.settings()? {
        // CEM's population and elite for the race (no flag sets them).
        LearnerSettings::Cem(cem) => LearnerSettings::Cem(TrainSettings {
            population: for_race.population,
            elite: for_race.elite,
            ..cem
        }),
        other => other,
    }
    .with_seed(*seed);
    let mut learner = settings.build(&sim, reward.program_for(&sim)?);
    let starts = learner.report_starts();
    let started = Instant::now();
    let progress = Progress::new(*iterations, *seconds);
    eprintln!(
        "{} on {}: {:>4} {:>12} {:>12} {:>7} {:>5} {:>5} {:>7} {:>9} {:>7}",
        settings.algorithm().label(),
        track_name,
        "iter",
        "mean return",
        "best return",
        "prog %",
        "laps",
        "crash",
        "lap s",
        "steps",
        "secs"
    );
    for _ in 0..*iterations {
        // Pieces of a few milliseconds, so the progress bar moves within an iteration (PPO's
        // pieces are episodes, minibatches of its update or the report).
        let it = loop {
            match learner.advance(&sim, 32) {
                Ok(Some(it)) => break it,
                Ok(None) => {}
                Err(failure) => {
                    progress.clear();
                    return Err(format!(
                        "training stopped in iteration {}: {}",
                        learner.iterations(),
                        describe_failure(&reward.name, &failure)
                    ));
                }
            }
            progress.show(learner.iterations(), started.elapsed().as_secs_f64());
        };
        progress.clear();
        let lap = it
            .lap_time_secs
            .map_or_else(|| "-".to_owned(), |t| format!("{t:.2}"));
        eprintln!(
            "{:>4} {:>12.3} {:>12.3} {:>7.1} {:>2}/{:<2} {:>5} {lap:>7} {:>9} {:>7.2}",
            it.index,
            it.mean_return,
            it.best_return,
            it.completion_pct,
            it.laps,
            starts,
            it.crashes,
            it.steps,
            started.elapsed().as_secs_f64()
        );
        if started.elapsed().as_secs_f64() >= *seconds {
            break;
        }
    }
    let name = out_path.display().to_string();
    std::fs::write(out_path, learner.policy().to_json()).map_err(|e| format!("{name}: {e}"))?;
    writeln!(out, "reward-studio: wrote {name}").map_err(|e| format!("could not write: {e}"))
}

/// A one-line progress bar on standard error, drawn only when it is a terminal (logs and
/// pipes get the per-iteration lines alone).
struct Progress {
    iterations: usize,
    seconds: f64,
    enabled: bool,
}

impl Progress {
    fn new(iterations: usize, seconds: f64) -> Self {
        use std::io::IsTerminal as _;
        Self {
            iterations: iterations.max(1),
            seconds,
            enabled: std::io::stderr().is_terminal(),
        }
    }

    fn show(&self, done: usize, elapsed_secs: f64) {
        if !self.enabled {
            return;
        }
        let fraction = (done as f64 / self.iterations as f64)
            .max(elapsed_secs / self.seconds.max(1e-9))
            .clamp(0.0, 1.0);
        let filled = (fraction * 30.0).round() as usize;
        eprint!(
            "\r[{}{}] {:>3.0} %  iteration {}/{}  {:.1} s",
            "#".repeat(filled),
            ".".repeat(30 - filled),
            fraction * 100.0,
            done + 1,
            self.iterations,
            elapsed_secs
        );
    }

    fn clear(&self) {
        if self.enabled {
            eprint!("\r{}\r", " ".repeat(72));
        }
    }
}

// `--algo cem|ppo`, `--loss-type huber|mse`, `--activation tanh|relu`.
value_enum!(Algorithm { Cem => "cem", Ppo => "ppo" });
value_enum!(LossType { Huber => "huber", MeanSquaredError => "mse" });
value_enum!(Activation { Tanh => "tanh", Relu => "relu" });
