//! Where PPO's time goes, part by part, and a whole iteration: the rollout's forward passes
//! (one observation through the policy and the value network, as each driven step does:
//! through `Mlp::forward` and through the frozen weights the rollout uses), GAE
//! over an episode, a minibatch's forward and backward passes (64 samples in blocks of 16, both
//! networks), Adam's step, and `PpoTrainer::iterate` with the console's hyperparameters on
//! re:Invent 2018 (the paper preset, 32 hidden units), its first iteration and the 40 of the
//! speed run. Run with `cargo bench --bench ppo`
//! (`RAYON_NUM_THREADS=1` for one core); the wasm figure comes from the browser test
//! `ppo_speed_in_the_browser` (tests/web.rs). Results are in docs/measurements.md.

#[cfg(not(target_arch = "wasm32"))]
mod bench {
    use criterion::{Criterion, Throughput};
    use reward_studio::reward::presets;
    use reward_studio::sim::Simulator;
    use reward_studio::track::catalog;
    use reward_studio::train::nn::{Adam, Frozen, Mlp, Tape};
    use reward_studio::train::ppo::{BLOCK, PpoSettings, PpoTrainer, advantages};
    use reward_studio::util::rng::SplitMix64;
    use std::hint::black_box;

    /// The time trial's observation length and the default network.
    const INPUTS: usize = 8;
    const HIDDEN: usize = 32;

    pub fn parts(c: &mut Criterion) {
        let mut rng = SplitMix64::new(1);
        let policy = Mlp::new(&[INPUTS, HIDDEN, 2], &mut rng, 0.01);
        let value = Mlp::new(&[INPUTS, HIDDEN, 1], &mut rng, 1.0);
        let observation: Vec<f64> = (0..INPUTS).map(|_| rng.normal()).collect();
        let mut group = c.benchmark_group("ppo parts");
        group.throughput(Throughput::Elements(1));
        group.bench_function("rollout forward (policy + value, one step)", |b| {
            let mut tape = Tape::default();
            b.iter(|| {
                let v = value.forward(black_box(&observation), &mut tape)[0];
                black_box(policy.forward(black_box(&observation), &mut tape)[0] + v)
            })
        });
        group.bench_function("rollout forward, frozen (policy + value, one step)", |b| {
            let (frozen_policy, frozen_value) = (Frozen::new(&policy), Frozen::new(&value));
            let mut scratch = Default::default();
            b.iter(|| {
                let v = frozen_value.forward(black_box(&observation), &mut scratch)[0];
                black_box(frozen_policy.forward(black_box(&observation), &mut scratch)[0] + v)
            })
        });
        let rewards: Vec<(f64, f64)> = (0..300).map(|_| (rng.normal(), rng.normal())).collect();
        group.throughput(Throughput::Elements(rewards.len() as u64));
        group.bench_function("GAE (300 steps)", |b| {
            let mut out = Vec::with_capacity(rewards.len());
            b.iter(|| {
                out.clear();
                advantages(
                    black_box(&rewards).iter().copied(),
                    0.0,
                    0.999,
                    0.95,
                    &mut out,
                );
                black_box(out[0])
            })
        });
        let samples = 64;
        let mut single =
            |len: usize| -> Vec<f32> { (0..len).map(|_| rng.normal() as f32).collect() };
        let block = single(INPUTS * BLOCK);
        let grad_policy = single(2 * BLOCK);
        let grad_value = single(BLOCK);
        group.throughput(Throughput::Elements(samples as u64));
        group.bench_function(
            "minibatch forward + backward (64 samples, both networks)",
            |b| {
                let mut tape = Tape::default();
                let mut policy_grad = vec![0.0; policy.params.len()];
                let mut value_grad = vec![0.0; value.params.len()];
                b.iter(|| {
                    for _ in 0..samples / BLOCK {
                        policy.forward_batch(black_box(&block), BLOCK, &mut tape);
                        policy.backward(&mut tape, &grad_policy, &mut policy_grad);
                        value.forward_batch(black_box(&block), BLOCK, &mut tape);
                        value.backward(&mut tape, &grad_value, &mut value_grad);
                    }
                    black_box(policy_grad[0] + value_grad[0])
                })
            },
        );
        group.bench_function("minibatch forward only (64 samples, both networks)", |b| {
            let mut tape = Tape::default();
            b.iter(|| {
                let mut sum = 0.0f32;
                for _ in 0..samples / BLOCK {
                    sum += policy.forward_batch(black_box(&block), BLOCK, &mut tape)[0];
                    sum += value.forward_batch(black_box(&block), BLOCK, &mut tape)[0];
                }
                black_box(sum)
            })
        });
        let mut params = policy.params.clone();
        params.extend([0.0, 0.0]);
        let grad: Vec<f64> = (0..params.len()).map(|_| 1e-3 * rng.normal()).collect();
        group.throughput(Throughput::Elements(1));
        group.bench_function("Adam step (policy + value parameters)", |b| {
            let mut adam_policy = Adam::new(params.len(), 3e-4);
            let mut adam_value = Adam::new(value.params.len(), 3e-4);
            let mut value_params = value.params.clone();
            let value_grad = &grad[..value_params.len()];
            b.iter(|| {
                adam_policy.step(&mut params, black_box(&grad));
                adam_value.step(&mut value_params, black_box(value_grad));
                black_box(params[0] + value_params[0])
            })
        });
        group.finish();
    }

    pub fn iteration(c: &mut Criterion) {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let sim = Simulator::new(&track);
        let design = presets::preset("paper").unwrap();
        let mut group = c.benchmark_group("ppo");
        group.sample_size(10);
        // The environment steps of one iteration from the start, for the throughput.
        let mut probe = PpoTrainer::new(&sim, design.clone(), PpoSettings::default());
        let steps = probe.iterate(&sim).unwrap().steps;
        group.throughput(Throughput::Elements(steps));
        group.bench_function("first iteration (20 episodes, 10 epochs, report)", |b| {
            b.iter(|| {
                let mut trainer = PpoTrainer::new(&sim, design.clone(), PpoSettings::default());
                black_box(trainer.iterate(&sim).unwrap().steps)
            })
        });
        // The speed run of docs/measurements.md (`train --algo ppo --track reinvent_base
        // --preset paper --iterations 40`) without the process around it: the first
        // iteration's short episodes of an untrained policy leave two threads little to share.
        let speed_run = || {
            let mut trainer = PpoTrainer::new(&sim, design.clone(), PpoSettings::default());
            let mut steps = 0;
            for _ in 0..40 {
                steps = trainer.iterate(&sim).unwrap().steps;
            }
            steps
        };
        group.throughput(Throughput::Elements(speed_run()));
        group.bench_function("the speed run (40 iterations)", |b| {
            b.iter(|| black_box(speed_run()))
        });
        group.finish();
    }
}

#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_group!(benches, bench::parts, bench::iteration);
#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_main!(benches);

#[cfg(target_arch = "wasm32")]
fn main() {}
