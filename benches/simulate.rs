//! Simulated steps per second: the car model, the params dict and the composite reward (the
//! paper preset), as the simulator runs them, with pure pursuit driving re:Invent 2018.
//! Run with `cargo bench --bench simulate`; the wasm figure comes from the browser test
//! `simulation_speed_in_the_browser` (tests/web.rs). Results are in docs/measurements.md.

#[cfg(not(target_arch = "wasm32"))]
mod bench {
    use criterion::{Criterion, Throughput};
    use reward_studio::deepracer::action_space::{Action, ActionSpace};
    use reward_studio::deepracer::params::ParamsBuilder;
    use reward_studio::drivers::{PurePursuit, Recorded};
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::car::CarModel;
    use reward_studio::sim::{Driver, DriverView, Simulator};
    use reward_studio::track::catalog;
    use std::hint::black_box;

    pub fn steps_per_second(c: &mut Criterion) {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let sim = Simulator::new(&track);
        let design = presets::preset("paper").unwrap();
        let lap = sim.run_episode(
            &mut PurePursuit::default(),
            &mut RewardEngine::new(design.clone()),
            0.0,
        );
        let steps = lap.steps.len() as u64;
        let mut group = c.benchmark_group("simulate");
        group.throughput(Throughput::Elements(steps));
        group.bench_function("episode, recorded actions (car + params + reward)", |b| {
            let actions: Vec<Action> = lap.steps.iter().map(|s| s.action).collect();
            b.iter(|| {
                // A recorded lap's actions, replayed (no driver cost in the loop).
                let mut driver = Recorded::new(actions.clone());
                let mut engine = RewardEngine::new(design.clone());
                black_box(sim.run_episode(&mut driver, &mut engine, 0.0).steps.len())
            })
        });
        group.bench_function("rollout, recorded actions (no trace kept)", |b| {
            let actions: Vec<Action> = lap.steps.iter().map(|s| s.action).collect();
            b.iter(|| {
                let mut driver = Recorded::new(actions.clone());
                let mut engine = RewardEngine::new(design.clone());
                black_box(sim.rollout(&mut driver, &mut engine, 0.0, 0).unwrap().steps)
            })
        });
        // A lap driven by pure pursuit with a fresh engine: its length in steps.
        let pure_pursuit_lap = |sim: &Simulator| {
            let mut engine = RewardEngine::new(design.clone());
            sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0)
                .steps
                .len()
        };
        group.bench_function("episode, pure pursuit driving", |b| {
            b.iter(|| black_box(pure_pursuit_lap(&sim)))
        });
        // A discrete space (7 × 2, the console's generator): the driver keeps its action on some
        // steps, and its prediction is then the last one moved on by a step.
        let mut discrete = Simulator::new(&track);
        discrete.action_space = ActionSpace::discrete_grid(30.0, 7, 2.0, 2);
        group.throughput(Throughput::Elements(pure_pursuit_lap(&discrete) as u64));
        group.bench_function("episode, pure pursuit driving, discrete actions", |b| {
            b.iter(|| black_box(pure_pursuit_lap(&discrete)))
        });
        group.finish();
        // The driver's own cost per step: pure pursuit choosing the action of every step of
        // the lap from that step's car (no simulation around it).
        c.bench_function("pure pursuit act alone (per step)", |b| {
            let builder = ParamsBuilder::new(&track, 0.0);
            let engine = RewardEngine::new(design.clone());
            let mut driver = PurePursuit::default();
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % lap.steps.len();
                let view = DriverView {
                    track: &track,
                    model: &sim.model,
                    action_space: &sim.action_space,
                    car: &lap.steps[i].car,
                    builder: &builder,
                    reward: &engine,
                    steps: (i + 1) as f64,
                    last_action: i.checked_sub(1).map(|j| lap.steps[j].action),
                };
                black_box(driver.act(&view).steering_angle_deg)
            })
        });
        let model = CarModel::default();
        c.bench_function("car model step alone", |b| {
            let mut car = lap.steps[10].car;
            b.iter(|| {
                car = model.step(&car, 1.0, 5.0, 1.0 / 15.0);
                black_box(car.speed_mps)
            })
        });
        c.bench_function("paper reward alone", |b| {
            let mut engine = RewardEngine::new(design.clone());
            let mut i = 0;
            b.iter(|| {
                i += 1;
                black_box(
                    engine
                        .reward(&lap.steps[1 + i % (lap.steps.len() - 1)].params)
                        .total,
                )
            })
        });
    }
}

#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_group!(benches, bench::steps_per_second);
#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_main!(benches);

#[cfg(target_arch = "wasm32")]
fn main() {}
