//! Params per step on the longest official track (Po-Chun Super Speedway, 89.2 m, 300
//! waypoints): a car driving the centre line with a lateral wobble, as a simulation does.
//! Run with `cargo bench --bench params`; results are written down in the README.

#[cfg(not(target_arch = "wasm32"))]
mod bench {
    use criterion::Criterion;
    use glam::DVec2;
    use reward_studio::deepracer::params::{BasePose, ParamsBuilder};
    use reward_studio::track::catalog;
    use std::hint::black_box;

    pub fn params_per_step(c: &mut Criterion) {
        let track = catalog::find("penbay_pro_ccw").unwrap().load().unwrap();
        let centre = track.centre_line();
        // 1000 poses along one lap, 0.3 m off the centre line and back.
        let poses: Vec<BasePose> = (0..1000)
            .map(|i| {
                let s = i as f64 / 1000.0 * track.length_m();
                let a = centre.interpolate(s);
                let b = centre.interpolate(s + 0.05);
                let dir = (b - a).normalize_or_zero();
                let offset = DVec2::new(-dir.y, dir.x) * 0.3 * (i as f64 * 0.05).sin();
                BasePose {
                    position_m: a + offset,
                    yaw_rad: dir.y.atan2(dir.x),
                }
            })
            .collect();
        c.bench_function("params per step, penbay_pro_ccw (local search)", |bench| {
            let mut builder = ParamsBuilder::new(&track, 0.0);
            let mut i = 0;
            bench.iter(|| {
                let p = builder.params(&poses[i % poses.len()], 1.0, 0.0, 2.0, None);
                i += 1;
                black_box(p.progress)
            })
        });
        c.bench_function("global projection only, penbay_pro_ccw", |bench| {
            let mut i = 0;
            bench.iter(|| {
                i += 1;
                black_box(centre.project(poses[i % poses.len()].front_point_m()))
            })
        });
        c.bench_function("local projection only, penbay_pro_ccw", |bench| {
            let mut i = 0;
            let mut hint = 0;
            bench.iter(|| {
                i += 1;
                let p = centre.project_near(poses[i % poses.len()].front_point_m(), hint);
                hint = p.segment;
                black_box(p)
            })
        });
    }
}

#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_group!(benches, bench::params_per_step);
#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_main!(benches);

#[cfg(target_arch = "wasm32")]
fn main() {}
