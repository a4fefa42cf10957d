//! Bot cars (OBJECTS.md §5, §7): where they start, how fast they go along their lanes, how
//! they change lanes, what `params` sees of them a step late, and the rear-end rule.

use glam::DVec2;
use reward_studio::deepracer::STEP_SECS;
use reward_studio::deepracer::objects::{BotPaths, Bots, Lane, Lanes, Traffic};
use reward_studio::drivers::{PurePursuit, SpeedPlan};
use reward_studio::reward::{RewardEngine, presets};
use reward_studio::sim::{Simulator, Status};
use reward_studio::track::{Track, catalog};

fn reinvent() -> Track {
    catalog::find("reinvent_base").unwrap().load().unwrap()
}

/// Drive `traffic` for `secs`, a step at a time, returning every step's sent poses.
fn drive(paths: &BotPaths, traffic: &mut Traffic, secs: f64) -> Vec<Vec<DVec2>> {
    let steps = (secs / STEP_SECS).round() as usize;
    let mut seen = Vec::with_capacity(steps);
    for step in 1..=steps {
        let time = (step - 1) as f64 * STEP_SECS;
        traffic.send_action(paths, time);
        traffic.update_agent();
        traffic.judge(time, false);
        seen.push(traffic.sent().iter().map(|p| p.position_m).collect());
    }
    seen
}

/// §5.1: two bots on reinvent_base start 2.0 m along the centre line on the inner lane and
/// at L − 1 = 16.709 m on the outer.
#[test]
fn bots_start_evenly_spaced_on_alternating_lanes() {
    let track = reinvent();
    let bots = Bots {
        count: 2,
        ..Bots::default()
    };
    let (start, _) = bots.start(track.length_m(), 0);
    assert_eq!(start.len(), 2);
    assert!((start[0].0 - 2.0).abs() < 1e-12 && start[0].1 == Lane::Inner);
    assert!(
        (start[1].0 - 16.709).abs() < 1e-3 && start[1].1 == Lane::Outer,
        "{start:?}"
    );
    // At the reset each bot stands on its lane there.
    let paths = BotPaths::new(&track);
    let traffic = Traffic::new(&paths, &bots, 0);
    let lanes = Lanes::new(&track);
    for (pose, (d, lane)) in traffic.tracked().iter().zip(&start) {
        let on_lane = lanes.line(*lane).project(pose.position_m);
        assert!(
            on_lane.distance_m < 2e-3,
            "{} m off its lane",
            on_lane.distance_m
        );
        let along = track.centre_line().project(pose.position_m).s_m;
        assert!((along - d).abs() < 0.02, "{along} against {d}");
    }
}

/// §5.2: BOT_CAR_SPEED is the rate of centre-line distance. At 0.2 m/s on reinvent_base
/// OBJECTS.md gives 0.119–0.247 m/s of ground speed on the inner lane and 0.195–0.276 m/s on
/// the outer, and the centre-line projection advancing 0.200 m/s on average. Over one-second
/// spans this lap gives the inner lane's range and the outer lane's top speed; step by step the
/// inner bot dips to 0.085 m/s in the tightest corner. The outer lane's slowest is 0.149 m/s,
/// not 0.195, 7.7 m along, where the track bends right and the outer lane is the inside one
/// (`check_objects.py` places these bots on scipy's own lane splines to 1e-7 m, so the motion
/// is the simulator's; the document's lower figure does not survive a whole lap).
#[test]
fn a_bots_ground_speed_follows_its_lane_while_its_centre_line_rate_is_the_setting() {
    let track = reinvent();
    let bots = Bots {
        count: 2,
        ..Bots::default()
    };
    let paths = BotPaths::new(&track);
    let mut traffic = Traffic::new(&paths, &bots, 0);
    // A whole lap of the centre line at 0.2 m/s.
    let lap_secs = track.length_m() / 0.2;
    let seen = drive(&paths, &mut traffic, lap_secs);
    for (bot, (low, high)) in [(0.119, 0.247), (0.149, 0.276)].into_iter().enumerate() {
        let speeds: Vec<f64> = seen
            .windows(16)
            .skip(1)
            .map(|w| w[15][bot].distance(w[0][bot]))
            .collect();
        let min = speeds.iter().copied().fold(f64::INFINITY, f64::min);
        let max = speeds.iter().copied().fold(0.0, f64::max);
        assert!(
            (min - low).abs() < 0.006 && (max - high).abs() < 0.006,
            "bot {bot}: {min:.3}–{max:.3} m/s, the simulator's {low}–{high}"
        );
    }
    // The centre-line rate: the projection's advance over the lap, unwrapped.
    let centre = track.centre_line();
    let along: Vec<f64> = seen.iter().map(|p| centre.project(p[0]).s_m).collect();
    let mut advance = 0.0;
    for w in along.windows(2) {
        let mut d = w[1] - w[0];
        if d < -track.length_m() / 2.0 {
            d += track.length_m();
        }
        advance += d;
    }
    let rate = advance / ((seen.len() - 2) as f64 * STEP_SECS);
    assert!(
        (rate - 0.2).abs() < 0.002,
        "{rate} m/s along the centre line"
    );
}

/// §5.3: with lane changes at the defaults, a bot cruises U(3, 5) s on a lane, then changes over
/// LANE_CHANGE_DISTANCE / BOT_CAR_SPEED = 5 s. Measured with a 1 cm threshold the simulator
/// gives 3.7–5.5 s within 1 cm of a lane, then about 4.2 s more than 1 cm from both.
#[test]
fn bots_change_lanes_on_the_simulators_schedule() {
    let track = reinvent();
    let bots = Bots {
        count: 1,
        lane_change: true,
        seed: 11,
        ..Bots::default()
    };
    let paths = BotPaths::new(&track);
    let mut traffic = Traffic::new(&paths, &bots, 0);
    let seen = drive(&paths, &mut traffic, 120.0);
    let lanes = Lanes::new(&track);
    let on_lane: Vec<bool> = seen
        .iter()
        .map(|p| {
            let d = |lane| lanes.line(lane).project(p[0]).distance_m;
            d(Lane::Inner).min(d(Lane::Outer)) < 0.01
        })
        .collect();
    // The runs of each kind, whole ones only (not the first and the last).
    let mut runs: Vec<(bool, usize)> = Vec::new();
    for &flag in &on_lane {
        match runs.last_mut() {
            Some((kind, n)) if *kind == flag => *n += 1,
            _ => runs.push((flag, 1)),
        }
    }
    let whole = &runs[1..runs.len() - 1];
    let secs = |n: usize| n as f64 * STEP_SECS;
    let cruises: Vec<f64> = whole.iter().filter(|r| r.0).map(|r| secs(r.1)).collect();
    let changes: Vec<f64> = whole.iter().filter(|r| !r.0).map(|r| secs(r.1)).collect();
    assert!(changes.len() >= 10, "{runs:?}");
    assert!(
        cruises.iter().all(|s| (3.5..=5.7).contains(s)),
        "cruises {cruises:?}"
    );
    assert!(
        changes.iter().all(|s| (3.8..=4.6).contains(s)),
        "changes {changes:?}"
    );
    // And the lane does change: the bot is on the other lane after each change.
    let lane_of = |p: DVec2| lanes.nearest(p);
    let mut visited = [false, false];
    for (p, on) in seen.iter().zip(&on_lane) {
        if *on {
            visited[(lane_of(p[0]) == Lane::Outer) as usize] = true;
        }
    }
    assert_eq!(visited, [true, true]);
}

/// §5.5 and §7: `params` and the crash test see the bots where they were a step earlier; a car
/// that runs into the back of a bot crashes on that step alone.
#[test]
fn a_car_running_into_a_bot_crashes_and_sees_it_a_step_late() {
    let track = reinvent();
    let mut sim = Simulator::new(&track);
    let bots = Bots {
        count: 1,
        ..Bots::default()
    };
    sim.bots = Some(bots.clone());
    let mut blind = PurePursuit::default();
    blind.avoid_objects = false;
    blind.speed_plan = SpeedPlan::Constant { speed_mps: 1.0 };
    let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
    let episode = sim.run_episode(&mut blind, &mut engine, 0.0);
    assert_eq!(episode.status, Status::Crashed);
    let (last, before) = episode.steps.split_last().unwrap();
    assert!(last.params.is_crashed && before.iter().all(|s| !s.params.is_crashed));
    // The bot started 2 m ahead at 0.2 m/s; the car at 1 m/s met it from behind.
    let bot_at = last.params.objects_distance[0];
    assert!(bot_at > last.params.projection_distance, "{last:?}");
    // A step late: the poses of step k are those the bots had after k − 2 steps of driving.
    let paths = BotPaths::new(&track);
    let mut traffic = Traffic::new(&paths, &bots, 0);
    let mut moved = Vec::new();
    for step in 1..=episode.steps.len() {
        let time = (step - 1) as f64 * STEP_SECS;
        traffic.send_action(&paths, time);
        moved.push(traffic.sent()[0].position_m);
        traffic.update_agent();
        traffic.judge(time, false);
    }
    for (k, step) in episode.steps.iter().enumerate().skip(1) {
        let seen = step.params.objects_location[0];
        assert_eq!(seen, moved[k - 1], "step {}", k + 1);
        let scene = step.scene.as_ref().unwrap();
        assert_eq!(scene.objects()[0].pose.position_m, seen);
    }
    assert_eq!(episode.steps[0].params.objects_location[0], moved[0]);
    // Bot mode: every object reports the bot speed and a heading.
    assert_eq!(last.params.objects_speed, vec![0.2]);
    assert!(last.params.objects_heading[0] != 0.0);
}

/// §5.4: a bot that runs into the back of the car is no crash; every bot freezes for
/// PENALTY_SECONDS and then goes on from where it stopped.
#[test]
fn a_bot_running_into_the_car_freezes_the_bots_and_is_no_crash() {
    let track = reinvent();
    let mut sim = Simulator::new(&track);
    // A fast bot 2 m ahead laps round and catches the slow car from behind.
    let bots = Bots {
        count: 1,
        speed_mps: 1.0,
        penalty_secs: 2.0,
        ..Bots::default()
    };
    sim.bots = Some(bots);
    let mut blind = PurePursuit::default();
    blind.avoid_objects = false;
    blind.speed_plan = SpeedPlan::Constant { speed_mps: 0.5 };
    let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
    let episode = sim.run_episode(&mut blind, &mut engine, 0.0);
    assert!(
        episode.steps.iter().all(|s| !s.params.is_crashed),
        "{:?}",
        episode.status
    );
    assert_ne!(episode.status, Status::Crashed);
    // The longest run of steps in which the bot stood still: the 2 s freeze (30 steps), give
    // or take the step it is judged on.
    let positions: Vec<DVec2> = episode
        .steps
        .iter()
        .map(|s| s.params.objects_location[0])
        .collect();
    let mut longest = 0;
    let mut run = 0;
    for w in positions.windows(2).skip(1) {
        run = if w[1] == w[0] { run + 1 } else { 0 };
        longest = longest.max(run);
    }
    assert!((29..=31).contains(&longest), "froze for {longest} steps");
}

/// Pure pursuit that plans round objects passes three slow bots on re:Invent 2018.
#[test]
fn pure_pursuit_passes_three_slow_bots() {
    let track = reinvent();
    let mut sim = Simulator::new(&track);
    sim.bots = Some(Bots::default());
    let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
    let episode = sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0);
    assert_eq!(episode.status, Status::LapComplete);
}
