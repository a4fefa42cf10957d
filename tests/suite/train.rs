//! The fast trainer (CEM) and policies: it learns laps from the reward alone, deterministically.
#![cfg(not(target_arch = "wasm32"))]

use reward_studio::policy::{Policy, PolicyDriver};
use reward_studio::reward::{Design, RewardEngine, presets};
use reward_studio::sim::{Simulator, Status};
use reward_studio::track::catalog;
use reward_studio::train::{TrainSettings, Trainer};

/// From each of DeepRacer's 20 round-robin starts (0.05 apart), one engine for all: a lap,
/// with every action inside the paper's action space (the head maps onto the ranges).
fn laps_from_every_round_robin_start(sim: &Simulator<'_>, policy: &Policy, design: Design) {
    let mut engine = RewardEngine::new(design);
    let mut driver = PolicyDriver::new(policy, sim.track);
    for k in 0..20 {
        let start = k as f64 * 0.05;
        let episode = sim.run_numbered_episode(&mut driver, &mut engine, start, k);
        assert_eq!(episode.status, Status::LapComplete, "start {start}");
        assert!(
            episode
                .steps
                .iter()
                .all(|s| (0.5..=1.0).contains(&s.action.speed_mps)
                    && s.action.steering_angle_deg.abs() <= 30.0)
        );
    }
}

#[test]
fn the_paper_reward_teaches_laps_from_every_round_robin_start() {
    // The paper's setting: re:Invent 2018, continuous 0.5–1 m/s and ±30°, the paper preset.
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let design = presets::preset("paper").unwrap();
    let sim = Simulator::new(&track);
    let mut trainer = Trainer::new(&sim, design.clone(), TrainSettings::default());
    let curve: Vec<_> = (0..8).map(|_| trainer.iterate(&sim).unwrap()).collect();
    assert!(
        curve[0].laps < 4,
        "the zero policy does not lap: {:?}",
        curve[0]
    );
    assert_eq!(curve.last().unwrap().laps, 4, "{curve:#?}");
    let policy = trainer.policy();
    laps_from_every_round_robin_start(&sim, &policy, design);
    // The saved policy loads and drives the same way.
    let loaded = Policy::from_json("policy.json", &policy.to_json()).unwrap();
    assert_eq!(loaded, policy);
}

#[test]
fn training_is_deterministic_for_a_seed_and_seeds_differ() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let run = |seed| {
        let settings = TrainSettings {
            population: 8,
            elite: 3,
            starts: 2,
            max_steps: Some(120),
            seed,
            ..TrainSettings::default()
        };
        let design = presets::preset("centerline").unwrap();
        let sim = Simulator::new(&track);
        let mut trainer = Trainer::new(&sim, design, settings);
        let curve: Vec<_> = (0..3).map(|_| trainer.iterate(&sim).unwrap()).collect();
        (curve, trainer.policy())
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7).1, run(8).1);
    // Three candidates at a time (as the app works per frame) gives the same iteration.
    let sim = Simulator::new(&track);
    let settings = TrainSettings {
        population: 8,
        elite: 3,
        starts: 2,
        max_steps: Some(120),
        seed: 7,
        ..TrainSettings::default()
    };
    let design = presets::preset("centerline").unwrap();
    let mut trainer = Trainer::new(&sim, design, settings);
    let mut curve = Vec::new();
    while curve.len() < 3 {
        curve.extend(trainer.advance(&sim, 3).unwrap());
    }
    assert_eq!((curve, trainer.policy()), run(7));
}

use crate::cross_target;

#[test]
fn a_saved_policy_and_a_training_run_give_the_digests_the_browser_checks() {
    let episode = cross_target::policy_episode();
    let training = cross_target::short_training();
    let ppo = cross_target::short_ppo_training();
    assert_eq!(
        (episode, training, ppo),
        (
            cross_target::EXPECTED_EPISODE,
            cross_target::EXPECTED_TRAINING,
            cross_target::EXPECTED_PPO
        ),
        "new digests (update tests/common/cross_target.rs if the change is deliberate)"
    );
}

#[test]
fn ppo_learns_laps_from_every_round_robin_start_in_the_papers_setting() {
    use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
    // The console's hyperparameters (batch 64, 10 epochs, lr 0.0003, entropy 0.01, discount
    // 0.999, Huber, 20 episodes per iteration); re:Invent 2018, continuous 0.5–1 m/s, ±30°.
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let design = presets::preset("paper").unwrap();
    let sim = Simulator::new(&track);
    let mut trainer = PpoTrainer::new(&sim, design.clone(), PpoSettings::default());
    let curve: Vec<_> = (0..10).map(|_| trainer.iterate(&sim).unwrap()).collect();
    assert_eq!(curve[0].laps, 0, "{:?}", curve[0]);
    assert!(
        curve[9].mean_return > 3.0 * curve[0].mean_return,
        "{curve:#?}"
    );
    laps_from_every_round_robin_start(&sim, &trainer.policy(), design);
}

#[test]
fn ppo_is_deterministic_in_pieces_for_discrete_and_continuous_spaces() {
    use reward_studio::deepracer::action_space::ActionSpace;
    use reward_studio::train::ppo::{PpoSettings, PpoTrainer};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    for space in [
        ActionSpace::default(),
        ActionSpace::discrete_grid(30.0, 5, 1.0, 2),
    ] {
        let mut sim = Simulator::new(&track);
        sim.action_space = space.clone();
        let mut settings = PpoSettings {
            hidden: vec![8],
            max_steps: Some(80),
            seed: 4,
            ..PpoSettings::default()
        };
        settings.hyperparameters.num_episodes_between_training = 3;
        settings.hyperparameters.num_epochs = 2;
        let design = presets::preset("paper").unwrap();
        let whole = {
            let mut t = PpoTrainer::new(&sim, design.clone(), settings.clone());
            let curve: Vec<_> = (0..3).map(|_| t.iterate(&sim).unwrap()).collect();
            (curve, t.policy())
        };
        let pieces = {
            let mut t = PpoTrainer::new(&sim, design.clone(), settings.clone());
            let mut curve = Vec::new();
            while curve.len() < 3 {
                curve.extend(t.advance(&sim, 1).unwrap());
            }
            (curve, t.policy())
        };
        assert_eq!(whole, pieces, "{space:?}");
        let other = {
            settings.seed = 5;
            let mut t = PpoTrainer::new(&sim, design, settings);
            t.iterate(&sim).unwrap();
            t.policy()
        };
        assert_ne!(other, whole.1);
        // The learnt policy acts in the space it was trained for.
        assert_eq!(whole.1.action_head, space);
    }
}

/// A host that never lends a run and answers each batch only on the third poll: a Python
/// worker in the browser, as the trainers see it.
struct Later {
    inner: reward_studio::reward::host::SyncHost,
    polls: std::collections::HashMap<u64, usize>,
    waits: std::rc::Rc<std::cell::Cell<usize>>,
}

impl reward_studio::reward::host::RewardHost for Later {
    fn open_run(&mut self) -> u64 {
        self.inner.open_run()
    }
    fn close_run(&mut self, run: u64) {
        self.inner.close_run(run);
    }
    fn submit(&mut self, batch: Vec<reward_studio::reward::host::Calls>) -> u64 {
        self.inner.submit(batch)
    }
    fn poll(&mut self, ticket: u64) -> Option<reward_studio::reward::host::Scored> {
        let polls = self.polls.entry(ticket).or_default();
        *polls += 1;
        if *polls < 3 {
            self.waits.set(self.waits.get() + 1);
            return None;
        }
        self.inner.poll(ticket)
    }
}

#[test]
fn recorded_rewards_that_come_later_train_exactly_as_rewards_called_in_step() {
    use reward_studio::train::{Algorithm, LearnerSettings};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.max_steps = 150;
    let design = presets::preset("paper").unwrap();
    for algorithm in [Algorithm::Cem, Algorithm::Ppo] {
        let settings = match LearnerSettings::of(algorithm) {
            LearnerSettings::Cem(s) => LearnerSettings::Cem(TrainSettings {
                population: 6,
                elite: 2,
                max_steps: Some(120),
                ..s
            }),
            LearnerSettings::Ppo(mut s) => {
                s.max_steps = Some(120);
                s.hyperparameters.num_episodes_between_training = 3;
                s.hyperparameters.num_epochs = 2;
                LearnerSettings::Ppo(s)
            }
        };
        let mut inline = settings.build(&sim, design.clone());
        let waits = std::rc::Rc::new(std::cell::Cell::new(0));
        let host = Later {
            inner: reward_studio::reward::host::SyncHost::new(design.clone()),
            polls: Default::default(),
            waits: waits.clone(),
        };
        let mut later = settings.build(
            &sim,
            Box::new(host) as Box<dyn reward_studio::reward::host::RewardHost>,
        );
        let want: Vec<_> = (0..2).map(|_| inline.iterate(&sim).unwrap()).collect();
        let mut got = Vec::new();
        let mut waited = 0;
        while got.len() < 2 {
            match later.advance(&sim, 1).unwrap() {
                Some(iteration) => got.push(iteration),
                None if later.is_waiting() => waited += 1,
                None => {}
            }
        }
        assert_eq!(got, want, "{algorithm:?}");
        assert_eq!(later.policy(), inline.policy(), "{algorithm:?}");
        // Every wait the host caused was reported as waiting.
        assert!(
            waited > 0 && waited == waits.get(),
            "{algorithm:?}: {waited} vs {}",
            waits.get()
        );
    }
}
