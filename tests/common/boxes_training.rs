//! Training past DeepRacer-on-AWS's three default boxes, natively and in the browser.

use reward_studio::track::catalog;

/// Train on re:Invent 2018 with DeepRacer-on-AWS's three default boxes and the paper-objects
/// preset, one iteration at a time, until the mean policy laps from the first start without a
/// crash and laps the empty track too (the object entries are 0 there); the iterations it took.
pub fn iterations_to_pass_three_boxes(
    settings: reward_studio::train::LearnerSettings,
    most: usize,
) -> usize {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::policy::PolicyDriver;
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::{Simulator, Status};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let empty = Simulator::new(&track);
    let mut sim = Simulator::new(&track);
    sim.obstacles = Some(Obstacles::default());
    let design = presets::preset("paper-objects").unwrap();
    let mut learner = settings.build(&sim, design.clone());
    let laps = |sim: &Simulator<'_>, policy: &reward_studio::policy::Policy| {
        let mut driver = PolicyDriver::new(policy, &track);
        let mut engine = RewardEngine::new(design.clone());
        sim.run_numbered_episode(&mut driver, &mut engine, 0.0, 0)
            .status
            == Status::LapComplete
    };
    for iterations in 1..=most {
        learner.iterate(&sim).unwrap();
        let policy = learner.policy();
        if laps(&sim, &policy) && laps(&empty, &policy) {
            return iterations;
        }
    }
    panic!("no lap past the boxes after {most} iterations");
}
