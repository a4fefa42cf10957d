//! The simulator's episodes: DeepRacer's step semantics and rules, drivers, determinism.
#![cfg(not(target_arch = "wasm32"))]

use reward_studio::deepracer::STEP_SECS;
use reward_studio::deepracer::action_space::{Action, ActionSpace};
use reward_studio::drivers::{Greedy, PurePursuit, SpeedPlan};
use reward_studio::reward::{RewardEngine, presets};
use reward_studio::sim::{Driver, DriverView};
use reward_studio::sim::{Simulator, Status};
use reward_studio::track::Track;
use reward_studio::track::catalog;

fn track(stem: &str) -> Track {
    catalog::find(stem).unwrap().load().unwrap()
}

fn centerline() -> RewardEngine {
    RewardEngine::new(presets::preset("centerline").unwrap())
}

/// Always the same command.
struct Fixed(Action);

impl Driver for Fixed {
    fn act(&mut self, _: &DriverView<'_>) -> Action {
        self.0
    }
}

#[test]
fn prepare_step_then_one_call_per_step_with_steps_from_two() {
    let t = track("reinvent_base");
    let sim = Simulator::new(&t);
    let mut engine = centerline();
    let episode = sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0);
    let first = &episode.steps[0];
    assert_eq!(first.status, Status::Prepare);
    assert_eq!(first.params.steps, 1.0);
    assert!(first.reward.is_none());
    // Step 2 reads the car still at spawn (PREPARE sends zeros), and is the first call.
    let second = &episode.steps[1];
    assert_eq!(second.car.pose, first.car.pose);
    assert_eq!(second.params.steps, 2.0);
    assert!(second.reward.as_ref().unwrap().new_episode);
    assert_eq!(engine.state().calls(), episode.steps.len() as u64 - 1);
    // Motion starts after step 2; steps count up by one.
    assert_ne!(episode.steps[2].car.pose, second.car.pose);
    for (k, step) in episode.steps.iter().enumerate() {
        assert_eq!(step.params.steps, (k + 1) as f64);
        assert!((step.time_secs - k as f64 * STEP_SECS).abs() < 1e-12);
    }
    // The lap: terminal lap_complete with int-capped progress, about L / (0.5…1 m/s).
    assert_eq!(episode.status, Status::LapComplete);
    let lap = episode.lap_time_secs().unwrap();
    assert!(
        lap > t.length_m() / 1.1 && lap < t.length_m() / 0.5,
        "{lap}"
    );
}

#[test]
fn hard_steering_leaves_the_track_and_the_terminal_step_is_scored() {
    let t = track("reinvent_base");
    let sim = Simulator::new(&t);
    let mut engine = centerline();
    let mut driver = Fixed(Action {
        steering_angle_deg: -30.0,
        speed_mps: 1.0,
    });
    let episode = sim.run_episode(&mut driver, &mut engine, 0.0);
    assert_eq!(episode.status, Status::OffTrack);
    let last = episode.steps.last().unwrap();
    assert!(last.params.is_offtrack && !last.params.all_wheels_on_track);
    assert_eq!(last.reward.as_ref().unwrap().total, 1e-3);
    assert!(episode.steps.len() < 100);
}

#[test]
fn the_step_cap_ends_an_episode() {
    let t = track("reinvent_base");
    let mut sim = Simulator::new(&t);
    sim.max_steps = 40;
    let episode = sim.run_episode(&mut PurePursuit::default(), &mut centerline(), 0.0);
    assert_eq!(episode.status, Status::StepLimit);
    assert_eq!(episode.steps.len(), 40);
}

#[test]
fn episodes_are_deterministic() {
    let t = track("2022_april_open_cw");
    let sim = Simulator::new(&t);
    let run = || {
        let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
        sim.run_episodes(&mut PurePursuit::default(), &mut engine, 0.0, 0.05, 2)
    };
    assert_eq!(run(), run());
}

#[test]
fn pure_pursuit_laps_real_tracks_both_ways_discrete_and_continuous() {
    for stem in [
        "reinvent_base",
        "2022_april_open_cw",
        "Spain_track",
        "Oval_track",
    ] {
        for reverse in [false, true] {
            let base = track(stem);
            let t = if reverse { base.reversed() } else { base };
            for action_space in [
                ActionSpace::default(),
                ActionSpace::discrete_grid(30.0, 7, 2.0, 2),
            ] {
                let mut sim = Simulator::new(&t);
                sim.is_reversed = reverse;
                sim.action_space = action_space.clone();
                let mut driver = PurePursuit::new(
                    0.5,
                    SpeedPlan::Curvature {
                        max_speed_mps: 2.0,
                        max_lateral_accel_mps2: 2.0,
                        preview_m: 1.0,
                    },
                );
                let episode = sim.run_episode(&mut driver, &mut centerline(), 0.3);
                assert_eq!(
                    episode.status,
                    Status::LapComplete,
                    "{stem} reverse {reverse} {action_space:?}: {:.1} %",
                    episode.completion_pct()
                );
                assert!(
                    episode
                        .steps
                        .iter()
                        .all(|s| s.params.is_reversed == reverse)
                );
                // Every commanded action lies in the action space.
                for s in &episode.steps {
                    assert_eq!(action_space.nearest(s.action), s.action);
                }
            }
        }
    }
}

#[test]
fn greedy_chases_the_centre_line_reward() {
    // On the centre-line reward, greedy stays in the 1.0 band for a good while.
    let t = track("reinvent_base");
    let mut sim = Simulator::new(&t);
    sim.max_steps = 100;
    let mut engine = centerline();
    let episode = sim.run_episode(&mut Greedy::default(), &mut engine, 0.0);
    let rewards: Vec<f64> = episode
        .steps
        .iter()
        .filter_map(|s| s.reward.as_ref().map(|b| b.total))
        .collect();
    let ones = rewards.iter().filter(|r| **r == 1.0).count();
    assert!(ones * 2 > rewards.len(), "{ones} of {}", rewards.len());
}

#[test]
fn pure_pursuit_laps_every_built_in_track_at_one_metre_per_second() {
    let mut failures = Vec::new();
    for entry in catalog::entries() {
        let t = entry.load().unwrap();
        let sim = Simulator::new(&t);
        let mut driver = PurePursuit::new(0.5, SpeedPlan::Constant { speed_mps: 1.0 });
        let episode = sim.run_episode(&mut driver, &mut centerline(), 0.0);
        if episode.status != Status::LapComplete {
            failures.push(format!(
                "{}: {} at {:.1} %",
                entry.file_stem,
                episode.status.label(),
                episode.completion_pct()
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn re_invent_at_its_fastest_constant_speed() {
    // The grip limit (2.3 m/s², fitted) makes corner speed matter: with look-ahead 0.5 m,
    // 1.6 m/s is the fastest constant speed that laps re:Invent 2018 (11.67 s); at 1.8 m/s the
    // car runs wide in the first left-hander.
    let t = track("reinvent_base");
    let mut sim = Simulator::new(&t);
    sim.action_space = ActionSpace::continuous(0.5, 4.0, 30.0);
    let lap = |speed_mps: f64| {
        let mut driver = PurePursuit::new(0.5, SpeedPlan::Constant { speed_mps });
        sim.run_episode(&mut driver, &mut centerline(), 0.0)
    };
    let fast = lap(1.6);
    assert_eq!(fast.status, Status::LapComplete);
    let lap_secs = fast.lap_time_secs().unwrap();
    assert!((11.0..12.5).contains(&lap_secs), "{lap_secs}");
    let too_fast = lap(1.8);
    assert_eq!(too_fast.status, Status::OffTrack);
    assert!(too_fast.completion_pct() < 40.0);
}

#[test]
fn a_car_that_cannot_move_is_immobilised_and_one_driving_backwards_is_reversed() {
    let t = track("reinvent_base");
    let mut sim = Simulator::new(&t);
    sim.model.speed_gain = 0.0; // the wheels get a command but the car does not move
    let episode = sim.run_episode(&mut PurePursuit::default(), &mut centerline(), 0.0);
    assert_eq!(episode.status, Status::Immobilized);
    // Steps 2 … 16 are the 15 still RUN steps.
    assert_eq!(episode.steps.len(), 16);

    let mut sim = Simulator::new(&t);
    sim.start_yaw_offset_rad = std::f64::consts::PI;
    let mut backwards = Fixed(Action {
        steering_angle_deg: 0.0,
        speed_mps: 0.5,
    });
    let episode = sim.run_episode(&mut backwards, &mut centerline(), 0.0);
    assert_eq!(episode.status, Status::Reversed);
    let progress: Vec<f64> = episode
        .steps
        .iter()
        .map(|s| s.params.progress.value())
        .collect();
    assert!(
        progress.windows(2).skip(2).all(|w| w[1] < w[0]),
        "{progress:?}"
    );
}

#[test]
fn metrics_of_a_lap() {
    let t = track("reinvent_base");
    let sim = Simulator::new(&t);
    let episode = sim.run_episode(&mut PurePursuit::default(), &mut centerline(), 0.0);
    let m = episode.metrics();
    assert_eq!(m.status, Status::LapComplete);
    assert_eq!(m.steps, episode.steps.len());
    assert_eq!(m.completion_pct, 100.0);
    assert_eq!(m.off_track_count, 0);
    assert!(
        m.cross_track_rms_m > 0.0 && m.cross_track_rms_m < 0.15,
        "{m:?}"
    );
    assert!(m.mean_speed_mps > 0.8 && m.mean_speed_mps < 1.1, "{m:?}");
    assert_eq!(m.total_reward, episode.total_reward());
    // The centre-line reward is at most 1 per call.
    assert!(m.mean_reward <= 1.0 && m.mean_reward > 0.5);
    assert!(m.steering_rate_rms_degps >= m.mean_abs_steering_change_deg / STEP_SECS * 0.99);
}

#[test]
fn a_rollout_gives_the_summary_of_the_kept_episode() {
    // Laps and off-track ends from two starts, with actuator noise: the summary gathered
    // without a trace equals the one of the kept trace, field for field.
    let t = track("reinvent_base");
    let mut sim = Simulator::new(&t);
    sim.steering_noise_deg = 3.0;
    sim.seed = 11;
    type MakeDriver = Box<dyn Fn() -> Box<dyn Driver>>;
    let drivers: Vec<(MakeDriver, Status)> = vec![
        (
            Box::new(|| Box::new(PurePursuit::default())),
            Status::LapComplete,
        ),
        (
            Box::new(|| {
                Box::new(Fixed(Action {
                    steering_angle_deg: 30.0,
                    speed_mps: 1.0,
                }))
            }),
            Status::OffTrack,
        ),
    ];
    for (make, expected) in drivers {
        for (index, start) in [(0u64, 0.0), (3, 0.35)] {
            let episode = sim.run_numbered_episode(&mut *make(), &mut centerline(), start, index);
            let summary = sim
                .rollout(&mut *make(), &mut centerline(), start, index)
                .unwrap();
            assert_eq!(summary.status, expected);
            assert_eq!(summary, episode.summary());
            assert_eq!(summary.steps, episode.steps.len());
            assert_eq!(summary.lap_time_secs(), episode.lap_time_secs());
            assert_eq!(summary.total_reward, episode.total_reward());
        }
    }
}
