//! The same numbers natively and in the browser: a saved policy's episode and a short CEM run,
//! reduced to digests of their exact bits. `tests/train.rs` checks them natively and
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
        digest.add(it.mean_return);
        digest.add(it.best_return);
    }
    trainer
        .policy()
        .parameters()
        .into_iter()
        .for_each(|p| digest.add(p));
    digest
}

pub const EXPECTED_EPISODE: (Status, usize, Digest) =
    (Status::LapComplete, 304, Digest(5_418_252_968_723_608_011));
pub const EXPECTED_TRAINING: Digest = Digest(13_953_481_217_986_907_244);
