//! The UI's CPU cost per frame while playing back an episode of 10,000 steps, so that every
//! plotted series has 10,000 points: egui layout of the whole app plus tessellation (what the
//! renderer is handed). Run with `cargo bench --bench frame`; results are in the README.

#[cfg(not(target_arch = "wasm32"))]
mod bench {
    use criterion::Criterion;
    use reward_studio::RewardStudioApp;
    use reward_studio::app::{Command, State};
    use reward_studio::drivers::{PurePursuit, SpeedPlan};
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::Simulator;
    use reward_studio::track::catalog;
    use std::fmt::Write as _;
    use std::hint::black_box;

    /// A simtrace CSV of one 10,000-step episode: pure pursuit at 0.1 m/s on the longest track.
    fn long_log() -> String {
        let track = catalog::find("penbay_pro_ccw").unwrap().load().unwrap();
        let mut sim = Simulator::new(&track);
        sim.max_steps = 10_000;
        // Fine steering at a crawl (the console's minimum speed is the car's clip, 0.1 m/s).
        sim.action_space =
            reward_studio::deepracer::action_space::ActionSpace::discrete_grid(30.0, 61, 0.1, 1);
        let mut driver = PurePursuit::new(0.5, SpeedPlan::Constant { speed_mps: 0.1 });
        let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
        let episode = sim.run_episode(&mut driver, &mut engine, 0.0);
        assert_eq!(episode.steps.len(), 10_000);
        let mut csv = String::from(
            "episode,steps,X,Y,yaw,steer,throttle,action,reward,done,all_wheels_on_track,\
             progress,closest_waypoint,track_len,tstamp,episode_status,pause_duration\n",
        );
        for (k, step) in episode.steps.iter().enumerate() {
            let p = &step.params;
            let status = if k == 0 { "prepare" } else { "in_progress" };
            writeln!(
                csv,
                "0,{},{},{},{},{},{},0,{},False,{},{},{},{},{},{status},0.0",
                k + 1,
                p.x,
                p.y,
                p.heading,
                p.steering_angle,
                p.speed,
                step.reward.as_ref().map_or(0.0, |b| b.total),
                if p.all_wheels_on_track {
                    "True"
                } else {
                    "False"
                },
                p.progress.value(),
                p.closest_waypoints[0],
                p.track_length,
                step.time_secs,
            )
            .unwrap();
        }
        csv
    }

    pub fn frame(c: &mut Criterion) {
        let ctx = egui::Context::default();
        let mut app = RewardStudioApp::with_state(State::default());
        app.apply(Command::LoadFile {
            file: "long.csv".to_owned(),
            bytes: long_log().into_bytes(),
        });
        let input = || egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1280.0, 800.0),
            )),
            ..Default::default()
        };
        let frame = |app: &mut RewardStudioApp| {
            let mut output = ctx.run_ui(input(), |ui| {
                app.work(ui.ctx());
                for command in app.draw(ui) {
                    app.apply(command);
                }
            });
            // No renderer takes the font atlas here (epaint asserts, in debug builds, that
            // someone did).
            output.textures_delta.clear();
            let primitives = ctx.tessellate(output.shapes, output.pixels_per_point);
            primitives.len()
        };
        // The log is read a piece per frame.
        while app.loading_progress().is_some() {
            frame(&mut app);
        }
        assert_eq!(app.episode().steps.len(), 10_000, "{:?}", app.message());
        app.apply(Command::Restart);
        for _ in 0..3 {
            frame(&mut app);
        }
        c.bench_function(
            "frame while playing, 10,000-step episode (layout + tessellation)",
            |b| b.iter(|| black_box(frame(&mut app))),
        );
    }
}

#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_group!(benches, bench::frame);
#[cfg(not(target_arch = "wasm32"))]
criterion::criterion_main!(benches);

#[cfg(target_arch = "wasm32")]
fn main() {}
