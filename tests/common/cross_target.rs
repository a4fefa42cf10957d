//! The same numbers natively and in the browser: a saved policy's episode, a short CEM run and
//! a short PPO run (its batched layers, tanh and Adam), reduced to digests of their exact bits. `tests/train.rs` checks them natively and
//! `tests/web.rs` in headless Chromium, both against the constants below, so the two targets
//! agree bit for bit (`src/math.rs` is why they can).
//!
//! When a deliberate change to the simulator, the reward or the trainer moves the numbers, the
//! native test prints the new digests: update [`EXPECTED_EPISODE`] and [`EXPECTED_TRAINING`]
//! (the browser test then checks the new ones).

use reward_studio::policy::{Policy, PolicyDriver};
use reward_studio::reward::{RewardEngine, presets};
use reward_studio::sim::{Simulator, Status};
use reward_studio::track::catalog;
use reward_studio::train::{TrainSettings, Trainer};

/// A policy trained by `reward-studio train --track reinvent_base --preset paper --iterations 30
/// --hidden 4` (one tanh hidden layer of four).
pub const POLICY_JSON: &str = include_str!("../data/reinvent_paper_policy.json");

/// FNV-1a over 64-bit words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Digest(pub u64);

impl Digest {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn add(&mut self, value: f64) {
        for byte in value.to_bits().to_le_bytes() {
            self.0 = (self.0 ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn add_all(&mut self, values: impl IntoIterator<Item = f64>) {
        values.into_iter().for_each(|v| self.add(v));
    }
}

/// The saved policy's episode on re:Invent 2018 from 35 % of the lap with 2° of seeded
/// steering noise (which draws on the normal sampler's `ln` and `cos`), scored by the paper
/// preset: (status, steps, digest of every step's x, y, yaw, speed, action and reward).
pub fn policy_episode() -> (Status, usize, Digest) {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let policy = Policy::from_json("reinvent_paper_policy.json", POLICY_JSON).unwrap();
    let mut sim = Simulator::new(&track);
    sim.steering_noise_deg = 2.0;
    sim.seed = 11;
    let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
    let mut driver = PolicyDriver::new(&policy, &track);
    let episode = sim.run_episode(&mut driver, &mut engine, 0.35);
    let mut digest = Digest::new();
    for step in &episode.steps {
        for v in [
            step.params.x,
            step.params.y,
            step.car.pose.yaw_rad,
            step.car.speed_mps,
            step.action.steering_angle_deg,
            step.action.speed_mps,
            step.reward.as_ref().map_or(f64::NAN, |r| r.total),
        ] {
            digest.add(v);
        }
    }
    (episode.status, episode.steps.len(), digest)
}

/// Three CEM iterations of a small trainer (one hidden layer of three) on the paper preset:
/// the digest of the learnt parameters and of the learning curve.
pub fn short_training() -> Digest {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let sim = Simulator::new(&track);
    let settings = TrainSettings {
        population: 8,
        elite: 3,
        starts: 2,
        max_steps: Some(150),
        hidden: vec![3],
        seed: 5,
        ..TrainSettings::default()
    };
    let mut trainer = Trainer::new(&sim, presets::preset("paper").unwrap(), settings);
    let mut digest = Digest::new();
    for _ in 0..3 {
        let it = trainer.iterate(&sim).unwrap();
        digest.add_all([it.mean_return, it.best_return]);
    }
    digest.add_all(trainer.policy().parameters());
    digest
}

/// Two PPO iterations with the console's hyperparameters but 6 episodes and 3 epochs, a
/// hidden layer of 32 (tanh), the step cap at 200, on the paper preset, continuous and then
/// DRfC-style discrete: the digest of both learning curves and every learnt parameter (the
/// policy file's, and the value network's through the curve).
pub fn short_ppo_training() -> Digest {
    use reward_studio::deepracer::action_space::ActionSpace;
    use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut digest = Digest::new();
    for space in [
        ActionSpace::default(),
        ActionSpace::discrete_grid(30.0, 5, 1.0, 2),
    ] {
        let mut sim = Simulator::new(&track);
        sim.action_space = space;
        let mut settings = PpoSettings {
            max_steps: Some(200),
            seed: 9,
            ..PpoSettings::default()
        };
        settings.hyperparameters.num_episodes_between_training = 6;
        settings.hyperparameters.num_epochs = 3;
        let mut trainer = PpoTrainer::new(&sim, presets::preset("paper").unwrap(), settings);
        for _ in 0..2 {
            let it = trainer.iterate(&sim).unwrap();
            digest.add_all([it.mean_return, it.best_return, it.completion_pct]);
        }
        digest.add_all(trainer.policy().parameters());
    }
    digest
}

pub const EXPECTED_EPISODE: (Status, usize, Digest) =
    (Status::LapComplete, 304, Digest(17_573_697_374_036_696_043));
pub const EXPECTED_TRAINING: Digest = Digest(16_484_449_560_182_452_103);
pub const EXPECTED_PPO: Digest = Digest(10_169_445_003_878_066_244);
