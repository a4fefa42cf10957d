//! The racing line's compute time: `raceline::plan` (corridor, minimum-curvature and
//! minimum-time search, clearance check, speed profiles) on the tracks the docs report. Run
//! with `cargo bench --bench raceline`; the browser's times come from the wasm test
//! `every_built_in_track_gets_a_closed_racing_line_inside_the_margin` (tests/web.rs). Results
//! are in docs/measurements.md.

#[cfg(not(target_arch = "wasm32"))]
mod bench {
    use criterion::Criterion;
    use reward_studio::raceline::{self, LineMethod, LineSettings};
    use reward_studio::sim::car::CarModel;
    use reward_studio::track::catalog;
    use std::hint::black_box;

    pub fn plan(c: &mut Criterion) {
        let limits = CarModel::default().limits(0.1, 4.0);
        let mut group = c.benchmark_group("raceline");
        group.sample_size(10);
        for name in ["reinvent_base", "Spain_track", "2022_reinvent_champ_ccw"] {
            let track = catalog::find(name).unwrap().load().unwrap();
            for method in [
                LineMethod::MinCurvature,
                LineMethod::MinTime,
                LineMethod::K1999,
            ] {
                let settings = LineSettings {
                    method,
                    ..LineSettings::default()
                };
                group.bench_function(format!("{name}, {}", method.label()), |b| {
                    b.iter(|| black_box(raceline::plan(&track, &settings, &limits).unwrap()))
                });
            }
        }
        group.finish();
    }
}

#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_group!(benches, bench::plan);
#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_main!(benches);

#[cfg(target_arch = "wasm32")]
fn main() {}
