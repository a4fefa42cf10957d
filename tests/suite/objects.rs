//! The object keys, layouts and crash test against the hand-worked examples of
//! `../shared/OBJECTS.md` (§4.3, §4.5, §6.1–6.3), which were checked by running the
//! simulator's own functions.

use glam::DVec2;
use reward_studio::deepracer::objects::keys::boxes;
use reward_studio::deepracer::objects::layout::{self, spacing_m};
use reward_studio::deepracer::objects::{
    FixedObstacle, Lane, Lanes, ObstacleLayout, Obstacles, Scene,
};
use reward_studio::track::{Track, catalog};

/// A row of a hand-worked table: the car's front point and heading (°), `closest_objects`,
/// `object_in_camera` as the simulator computes it and as it was meant, and the box it
/// crashes into.
type Row = ((f64, f64), f64, [usize; 2], bool, bool, Option<usize>);

/// Boxes at `OBJECT_POSITIONS` entries on `track`.
fn fixed_scene(track: &Track, entries: &[&str]) -> Scene {
    let positions: Vec<(f64, Lane)> = entries
        .iter()
        .map(|entry| {
            let fixed = FixedObstacle::parse(entry).unwrap();
            (fixed.fraction * track.length_m(), fixed.lane)
        })
        .collect();
    Scene::new(track, boxes(track, &positions), None)
}

/// Each row of a hand-worked table holds for `scene` on `track`.
fn check_rows(track: &Track, scene: &Scene, rows: &[Row]) {
    for &((x, y), heading_deg, closest, in_camera, intended, crashed) in rows {
        let (front, heading) = (DVec2::new(x, y), f64::to_radians(heading_deg));
        let keys = scene.keys(track, front, heading);
        let at = format!("car at ({x}, {y}), {heading_deg}°");
        assert_eq!(keys.closest_objects, closest, "{at}");
        assert_eq!(keys.object_in_camera, in_camera, "{at}: object_in_camera");
        assert_eq!(
            scene.next_in_camera(track, front, heading),
            intended,
            "{at}: intended"
        );
        assert_eq!(scene.collided(front, heading), crashed, "{at}: crash");
    }
}

/// OBJECTS.md §6.1: the 4 m square, counter-clockwise, a vertex every metre, 1 m wide.
fn square() -> Track {
    let mut centre = Vec::new();
    let mut inner = Vec::new();
    let mut outer = Vec::new();
    // Walk the square's edges a metre at a time; each border point is the centre point pushed
    // 0.5 m in or out (corners diagonally).
    let corners = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)];
    for edge in 0..4 {
        let (a, b) = (corners[edge], corners[(edge + 1) % 4]);
        for k in 0..4 {
            let t = f64::from(k) / 4.0;
            let p = DVec2::new(a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            let towards_middle = |v: f64| {
                if v < 2.0 {
                    0.5
                } else if v > 2.0 {
                    -0.5
                } else {
                    0.0
                }
            };
            // On an edge only the across coordinate moves; at a corner both do.
            let on_vertical = (p.x - 0.0).abs() < 1e-12 || (p.x - 4.0).abs() < 1e-12;
            let on_horizontal = (p.y - 0.0).abs() < 1e-12 || (p.y - 4.0).abs() < 1e-12;
            let dx = if on_vertical {
                towards_middle(p.x)
            } else {
                0.0
            };
            let dy = if on_horizontal {
                towards_middle(p.y)
            } else {
                0.0
            };
            centre.push(p);
            inner.push(p + DVec2::new(dx, dy));
            outer.push(p - DVec2::new(dx, dy));
        }
    }
    for line in [&mut centre, &mut inner, &mut outer] {
        line.push(line[0]);
    }
    Track::new(centre, inner, outer).unwrap()
}

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance
}

#[test]
fn the_square_places_its_two_boxes_as_the_hand_worked_example() {
    let track = square();
    assert!(track.is_ccw());
    assert_eq!(track.length_m(), 16.0);
    let scene = fixed_scene(&track, &["0.125,1", "0.375,-1"]);
    let objects = scene.objects();
    assert_eq!(objects[0].pose.position_m, DVec2::new(2.0, 0.25));
    assert_eq!(objects[0].pose.yaw_rad, 0.0);
    assert_eq!(objects[1].pose.position_m, DVec2::new(4.25, 2.0));
    assert!(close(
        objects[1].pose.yaw_rad,
        std::f64::consts::FRAC_PI_2,
        1e-15
    ));
    let keys = scene.keys(&track, DVec2::new(1.0, 0.25), 0.0);
    assert_eq!(
        keys.objects_location[..],
        [DVec2::new(2.0, 0.25), DVec2::new(4.25, 2.0)]
    );
    assert_eq!(keys.objects_distance, [2.0, 6.0]);
    assert_eq!(keys.objects_distance_from_center, [0.25, 0.25]);
    assert_eq!(keys.objects_left_of_center, [true, false]);
    assert_eq!(keys.objects_heading, [0.0, 0.0]);
    assert_eq!(keys.objects_speed, [0.0, 0.0]);
    let rows: [Row; 6] = [
        ((1.0, 0.25), 0.0, [1, 0], false, true, None),
        ((2.0, 0.0), 0.0, [0, 1], true, false, Some(0)),
        ((3.0, -0.25), 0.0, [0, 1], false, false, None),
        ((0.0, 3.0), -90.0, [1, 0], false, true, None),
        ((1.73824, 0.25), 0.0, [1, 0], false, true, Some(0)),
        ((1.71824, 0.25), 0.0, [1, 0], false, true, None),
    ];
    check_rows(&track, &scene, &rows);
}

#[test]
fn the_square_driven_clockwise_reads_left_and_distance_from_its_own_direction() {
    let ccw = square();
    // Rows reversed with row 0 still (0, 0): what a cw file of the same square holds.
    let rows = |line: &[DVec2]| -> Vec<DVec2> {
        let mut rows: Vec<DVec2> = line.iter().rev().copied().collect();
        rows[0] = line[0];
        rows
    };
    let track = Track::new(
        rows(ccw.waypoints_m()),
        rows(ccw.inner_border_m()),
        rows(ccw.outer_border_m()),
    )
    .unwrap();
    assert!(!track.is_ccw());
    let objects = [(2.0, 0.25), (2.0, -0.25)]
        .map(|(x, y)| reward_studio::deepracer::objects::Object {
            kind: reward_studio::deepracer::objects::ObjectKind::Box,
            pose: reward_studio::deepracer::objects::Pose {
                position_m: DVec2::new(x, y),
                yaw_rad: 0.0,
            },
        })
        .to_vec();
    let keys = Scene::new(&track, objects, None).keys(&track, DVec2::new(1.0, 0.0), 0.0);
    assert_eq!(keys.objects_left_of_center, [false, true]);
    assert_eq!(keys.objects_distance, [14.0, 14.0]);
}

#[test]
fn droas_default_layout_on_a_to_z_speedway_is_the_hand_worked_example() {
    let track = catalog::find("reInvent2019_wide_cw")
        .unwrap()
        .load()
        .unwrap();
    assert!(close(track.length_m(), 16.5981, 1e-4));
    let scene = fixed_scene(&track, &["0.15, 1", "0.3, -1", "0.45, 1"]);
    let expected = [
        ((-2.5851, -0.2802), 1.7467, 2.4897, 0.2650, false),
        ((-2.4226, 1.9766), 0.1439, 4.9764, 0.2636, true),
        ((-0.4357, 0.7826), -0.9347, 7.4693, 0.2648, false),
    ];
    let keys = scene.keys(
        &track,
        DVec2::new(-2.7575, -0.8082),
        100.68_f64.to_radians(),
    );
    for (i, ((x, y), yaw, distance, from_centre, left)) in expected.into_iter().enumerate() {
        let pose = scene.objects()[i].pose;
        assert!(
            close(pose.position_m.x, x, 1e-4) && close(pose.position_m.y, y, 1e-4),
            "box {i} at {:?}",
            pose.position_m
        );
        assert!(
            close(pose.yaw_rad, yaw, 1e-4),
            "box {i} yaw {}",
            pose.yaw_rad
        );
        assert!(close(keys.objects_distance[i], distance, 1e-4), "box {i}");
        assert!(
            close(keys.objects_distance_from_center[i], from_centre, 1e-4),
            "box {i}"
        );
        assert_eq!(keys.objects_left_of_center[i], left, "box {i}");
    }
    let rows: [Row; 6] = [
        ((-2.7575, -0.8082), 100.68, [2, 0], false, true, None),
        ((-2.8128, -0.5134), 100.07, [2, 0], false, true, Some(0)),
        ((-3.0737, -0.5597), 100.07, [2, 0], false, false, None),
        ((-3.0690, 0.6586), 103.08, [0, 1], false, true, None),
        ((0.1196, 0.5343), -50.71, [2, 0], false, false, Some(2)),
        ((-1.2051, -1.7174), 179.00, [2, 0], false, false, None),
    ];
    check_rows(&track, &scene, &rows);
}

#[test]
fn closest_objects_wrap_at_the_start_line() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let length = track.length_m();
    let scene = Scene::new(
        &track,
        boxes(
            &track,
            &[(0.05 * length, Lane::Inner), (0.95 * length, Lane::Outer)],
        ),
        None,
    );
    let centre = track.centre_line();
    for s in [0.05, length - 0.05] {
        let front = centre.interpolate(s);
        assert_eq!(
            scene.keys(&track, front, 0.0).closest_objects,
            [1, 0],
            "at {s} m"
        );
    }
}

#[test]
fn six_evenly_spaced_boxes_on_reinvent_base_are_the_tables() {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let length = track.length_m();
    let spacing = spacing_m(2.0, length, 1);
    let even = layout::even(6, spacing, length);
    let expected = [
        (0.3542, Lane::Inner, 3.4139, 0.8739, 0.01),
        (3.6252, Lane::Outer, 6.7631, 0.6171, 29.08),
        (6.8962, Lane::Inner, 5.7878, 2.5804, -179.50),
        (10.1672, Lane::Outer, 3.2989, 4.5409, 147.89),
        (13.4382, Lane::Inner, 0.9144, 3.3748, -81.68),
        (16.7092, Lane::Outer, 2.0448, 0.4922, -4.66),
    ];
    let lanes = Lanes::new(&track);
    for (i, ((d, lane), (d_expected, lane_expected, x, y, yaw_deg))) in
        even.iter().zip(expected).enumerate()
    {
        assert!(close(*d, d_expected, 1e-4), "box {i}: {d}");
        assert_eq!(*lane, lane_expected, "box {i}");
        let pose = lanes.place(&track, *d, *lane);
        assert!(
            close(pose.position_m.x, x, 1e-4) && close(pose.position_m.y, y, 1e-4),
            "box {i}"
        );
        assert!(
            close(pose.yaw_rad.to_degrees(), yaw_deg, 0.01),
            "box {i}: {}",
            pose.yaw_rad.to_degrees()
        );
    }
    // The spacing shrinks at every reset (OBJECTS.md §4.5): 0.354, 0.0627, 0.0111 m.
    // The table's figures, to the digits it gives.
    for (calls, metres, digits) in [(1, 0.354, 5e-4), (2, 0.0627, 5e-5), (3, 0.0111, 5e-5)] {
        let spacing = spacing_m(2.0, length, calls);
        assert!(
            close(spacing, metres, digits),
            "after {calls} calls: {spacing}"
        );
    }
    // On penbay_pro (89.235 m, the longest) it shrinks slowest: 1.785, 1.593, 1.421 m.
    assert!(close(spacing_m(2.0, 89.235, 3), 1.421, 5e-4));
}

#[test]
fn a_random_layout_keeps_its_order_and_spacing_and_repeats_from_its_seed() {
    use reward_studio::util::rng::SplitMix64;
    let length = 17.709;
    let spacing = spacing_m(2.0, length, 1);
    let draw = |seed| layout::random(6, spacing, length, &mut SplitMix64::new(seed));
    let layout = draw(7);
    assert_eq!(layout, draw(7));
    assert_ne!(layout, draw(8));
    for pair in layout.windows(2) {
        assert!(pair[1].0 - pair[0].0 >= spacing - 1e-12, "{layout:?}");
    }
    assert!(layout[0].0 >= spacing && layout[5].0 <= length - 1.0);
}

/// OBJECTS.md §8.2: along the centre line in 2 cm steps, heading along it, with the evenly
/// spaced layout, `object_in_camera` is true at a handful of positions (the simulator's index
/// shift) where the next object is in view at most.
#[test]
fn object_in_camera_is_almost_never_true_where_the_next_object_is_in_view() {
    for (track_id, n, sim_true, intended_true, positions) in [
        ("reinvent_base", 6, 12, 692, 886),
        ("reInvent2019_wide_cw", 3, 4, 388, 830),
        ("2022_summit_speedway_ccw", 4, 7, 970, 1256),
    ] {
        let track = catalog::find(track_id).unwrap().load().unwrap();
        let length = track.length_m();
        let even = layout::even(n, spacing_m(2.0, length, 1), length);
        let scene = Scene::new(&track, boxes(&track, &even), None);
        let centre = track.centre_line();
        let points = centre.points_m();
        let (mut sim, mut intended, mut count) = (0, 0, 0);
        let mut s = 0.0;
        while s < length {
            let front = centre.interpolate(s);
            let segment = centre.project(front).segment;
            let direction = points[segment + 1] - points[segment];
            let heading = direction.y.atan2(direction.x);
            sim += usize::from(scene.keys(&track, front, heading).object_in_camera);
            intended += usize::from(scene.next_in_camera(&track, front, heading));
            count += 1;
            s = f64::from(count) * 0.02;
        }
        assert_eq!(count, positions, "{track_id}");
        assert_eq!((sim, intended), (sim_true, intended_true), "{track_id}");
    }
}

/// Pure pursuit on the centre line, told not to plan round boxes, runs into the first
/// lane box of DeepRacer-on-AWS's default layout on re:Invent 2018: the box rectangle crosses
/// the centre line of a 0.76 m track (OBJECTS.md §7.1). The crash ends the episode, and
/// `is_crashed` is true on that step alone.
#[test]
fn pure_pursuit_without_planning_crashes_into_the_first_box() {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::drivers::PurePursuit;
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::{Simulator, Status};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let episode = blind_into_the_default_boxes(&track);
    assert_eq!(episode.status, Status::Crashed);
    let (last, before) = episode.steps.split_last().unwrap();
    assert!(last.params.is_crashed && before.iter().all(|s| !s.params.is_crashed));
    // Into box 0, at 15 % of the lap on the inner lane: the car's front corners reach its rear
    // edge (0.25 m behind its centre).
    let scene = Obstacles::default().scene(&track, 0);
    let front = DVec2::new(last.params.x, last.params.y);
    assert_eq!(scene.collided(front, last.car.pose.yaw_rad), Some(0));
    let box_at = last.params.objects_distance[0];
    let car_at = last.params.projection_distance;
    assert!(
        box_at - car_at > 0.0 && box_at - car_at < 0.3,
        "{car_at} m, box at {box_at} m"
    );
    // Every step's keys are the scene's at that step's car.
    for step in &episode.steps {
        let keys = scene.keys(
            &track,
            DVec2::new(step.params.x, step.params.y),
            step.car.pose.yaw_rad,
        );
        assert_eq!(step.params.closest_objects, keys.closest_objects);
        assert_eq!(step.params.objects_distance, keys.objects_distance);
        assert_eq!(
            step.params.objects_left_of_center,
            keys.objects_left_of_center
        );
        assert_eq!(step.params.object_in_camera, keys.object_in_camera);
        assert_eq!(step.params.objects_location, keys.objects_location);
    }
    // Without obstacles the same lap completes, with the time trial's keys.
    let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
    let lap = Simulator::new(&track).run_episode(&mut PurePursuit::default(), &mut engine, 0.0);
    assert_eq!(lap.status, Status::LapComplete);
    let params = &lap.steps[5].params;
    assert_eq!(params.closest_objects, [0, 0]);
    assert!(params.objects_location.is_empty() && params.objects_distance.is_empty());
}

/// Pure pursuit without its planning, paid by the paper's reward, among DeepRacer-on-AWS's
/// default three boxes on `track`, from the start line.
fn blind_into_the_default_boxes(track: &Track) -> reward_studio::sim::Episode {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::drivers::PurePursuit;
    use reward_studio::reward::{RewardEngine, presets};
    let mut sim = reward_studio::sim::Simulator::new(track);
    sim.obstacles = Some(Obstacles::default());
    let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
    let mut blind = PurePursuit::default();
    blind.avoid_objects = false;
    sim.run_episode(&mut blind, &mut engine, 0.0)
}

/// re:Invent 2018 with DeepRacer-on-AWS's default three boxes, both ways, and with six evenly
/// spaced ones: (name, track, reversed, boxes).
fn reinvent_box_cases() -> Vec<(&'static str, Track, bool, Obstacles)> {
    let even = Obstacles {
        count: 6,
        layout: ObstacleLayout::Even,
        ..Obstacles::default()
    };
    let base = catalog::find("reinvent_base").unwrap().load().unwrap();
    vec![
        (
            "re:Invent 2018, three boxes",
            base.clone(),
            false,
            Obstacles::default(),
        ),
        (
            "re:Invent 2018 reversed, three boxes",
            base.reversed(),
            true,
            Obstacles::default(),
        ),
        ("re:Invent 2018, six evenly spaced", base, false, even),
    ]
}

/// Pure pursuit that plans round the boxes laps re:Invent 2018, both ways, with DeepRacer-on-
/// AWS's default three boxes and with six evenly spaced ones, without a crash; and the cw
/// A to Z Speedway with the default three.
#[test]
fn pure_pursuit_that_plans_round_the_boxes_laps_without_a_crash() {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::drivers::PurePursuit;
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::{Simulator, Status};
    let wide = catalog::find("reInvent2019_wide_cw")
        .unwrap()
        .load()
        .unwrap();
    let mut cases = reinvent_box_cases();
    cases.push((
        "A to Z Speedway cw, three boxes",
        wide,
        false,
        Obstacles::default(),
    ));
    for (name, track, reverse, obstacles) in cases {
        let mut sim = Simulator::new(&track);
        sim.is_reversed = reverse;
        sim.obstacles = Some(obstacles);
        let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
        let episode = sim.run_episode(&mut PurePursuit::default(), &mut engine, 0.0);
        assert_eq!(episode.status, Status::LapComplete, "{name}");
        assert!(episode.steps.iter().all(|s| !s.params.is_crashed), "{name}");
    }
}

/// The racing-line driver yields to the boxes: with DeepRacer-on-AWS's default three boxes on
/// re:Invent 2018 (both ways), and with six evenly spaced ones,
/// it laps without a crash (slower than on the empty track: the lap times are printed, and
/// docs/measurements.md has them);
/// blind (its planning off) it runs into a box on its line in at least one of them, so the
/// boxes stand in its way.
#[test]
fn the_racing_line_driver_yields_to_the_boxes_and_laps_without_a_crash() {
    use reward_studio::drivers::racing_line::{self, DEFAULT_LOOKAHEAD_M};
    use reward_studio::raceline::DEFAULT_GRIP_SHARE;
    use reward_studio::reward::host::Recorder;
    use reward_studio::sim::{Simulator, Status};
    let mut blind_crashes = 0;
    for (name, track, reverse, obstacles) in reinvent_box_cases() {
        let mut sim = Simulator::new(&track);
        sim.is_reversed = reverse;
        sim.action_space =
            reward_studio::deepracer::action_space::ActionSpace::continuous(0.5, 4.0, 30.0);
        let line = racing_line::line_of(&sim).unwrap();
        let limits = racing_line::limits_of(&sim);
        let driver = || {
            racing_line::racing_line_driver(&line, &limits, DEFAULT_LOOKAHEAD_M, DEFAULT_GRIP_SHARE)
        };
        let empty = sim.run_episode(&mut driver(), &mut Recorder::default(), 0.0);
        assert_eq!(empty.status, Status::LapComplete, "{name}, empty");
        let mut blind_driver = driver();
        blind_driver.avoid_objects = false;
        sim.obstacles = Some(obstacles);
        let yielding = sim.run_episode(&mut driver(), &mut Recorder::default(), 0.0);
        assert_eq!(
            yielding.status,
            Status::LapComplete,
            "{name}: {:.1} %",
            yielding.completion_pct()
        );
        assert!(
            yielding.steps.iter().all(|s| !s.params.is_crashed),
            "{name}"
        );
        let [with_secs, without_secs] = [&yielding, &empty].map(|e| e.lap_time_secs().unwrap());
        println!("{name}: {with_secs:.2} s round the boxes, {without_secs:.2} s without");
        assert!(
            with_secs > without_secs,
            "{name}: {with_secs} s, {without_secs} s"
        );
        let blind = sim.run_episode(&mut blind_driver, &mut Recorder::default(), 0.0);
        blind_crashes += usize::from(blind.status == Status::Crashed);
    }
    assert!(blind_crashes > 0, "the boxes never stood on the line");
}

/// The greedy driver sees the boxes: a crash ends its look-ahead, so an action that runs into
/// a box forgoes the rewards after it. Paid by the paper's reward (which pays nothing for the
/// boxes themselves), with DeepRacer-on-AWS's default boxes on re:Invent 2018: ten steps ahead
/// it steers round the first box (15 % of the lap) and drives on without a crash; five steps
/// ahead (0.3 m at 1 m/s) it sees the box too late to get round it.
#[test]
fn the_greedy_driver_steers_round_a_box_it_sees_in_time() {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::drivers::Greedy;
    use reward_studio::reward::{RewardEngine, presets};
    use reward_studio::sim::{Simulator, Status};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.obstacles = Some(Obstacles::default());
    let run = |horizon_steps: u32| {
        let mut greedy = Greedy {
            horizon_steps,
            ..Greedy::default()
        };
        let mut engine = RewardEngine::new(presets::preset("paper").unwrap());
        sim.run_episode(&mut greedy, &mut engine, 0.0)
    };
    let far = run(10);
    assert_ne!(far.status, Status::Crashed);
    assert!(far.steps.iter().all(|s| !s.params.is_crashed));
    assert!(far.completion_pct() > 20.0, "{:.1} %", far.completion_pct());
    let near = run(5);
    assert_eq!(near.status, Status::Crashed);
    assert!(
        near.completion_pct() < 15.0,
        "{:.1} %",
        near.completion_pct()
    );
}

/// A log of an object-avoidance episode with fixed boxes replays with those boxes on the track:
/// every row's object keys are the ones the simulator gave that step, and `is_crashed` is true
/// on the row the log says crashed. Layouts the logs cannot place are said so.
#[test]
fn an_object_avoidance_log_replays_with_its_fixed_boxes() {
    use reward_studio::deepracer::objects::{ObstacleLayout, Obstacles, Scenario};
    use reward_studio::deepracer::simtrace::parse_log;
    use reward_studio::sim::Status;
    use reward_studio::sim::replay::{replay_in, replay_scene, round_robin_starts};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let episode = blind_into_the_default_boxes(&track);
    assert_eq!(episode.status, Status::Crashed);
    // The episode as a simtrace CSV, at full precision.
    let mut text = String::from(
        "episode,steps,X,Y,yaw,steer,throttle,action,reward,done,all_wheels_on_track,progress,\
         closest_waypoint,track_len,tstamp,episode_status,pause_duration\n",
    );
    for step in &episode.steps {
        let p = &step.params;
        text.push_str(&format!(
            "0,{},{},{},{},{},{},0,{},{},{},{},{},{},{},{},0.0\n",
            p.steps,
            p.x,
            p.y,
            p.heading,
            p.steering_angle,
            p.speed,
            step.reward.as_ref().map_or(0.0, |r| r.total),
            if step.status.is_terminal() {
                "True"
            } else {
                "False"
            },
            if p.all_wheels_on_track {
                "True"
            } else {
                "False"
            },
            p.progress.value(),
            p.closest_waypoints[1],
            p.track_length,
            step.time_secs,
            step.status.label(),
        ));
    }
    let log = parse_log(&text).unwrap();
    let scenario = Scenario {
        obstacles: Some(Obstacles::default()),
        bots: None,
    };
    let scene = replay_scene(&track, &scenario).unwrap();
    assert!(scene.is_some());
    let replayed = replay_in(&track, &log.rows, &round_robin_starts(2), scene.as_ref());
    assert_eq!(replayed.len(), episode.steps.len());
    for (r, s) in replayed.iter().zip(&episode.steps) {
        let (a, b) = (&r.params, &s.params);
        assert_eq!(a.closest_objects, b.closest_objects, "step {}", b.steps);
        assert_eq!(a.objects_location, b.objects_location);
        assert_eq!(a.objects_left_of_center, b.objects_left_of_center);
        assert_eq!(a.object_in_camera, b.object_in_camera, "step {}", b.steps);
        for (x, y) in a.objects_distance.iter().zip(&b.objects_distance) {
            assert!((x - y).abs() < 1e-9);
        }
        assert_eq!(a.is_crashed, b.is_crashed, "step {}", b.steps);
    }
    assert!(replayed.last().unwrap().params.is_crashed);
    // What a replay cannot place, it says.
    let even = Scenario {
        obstacles: Some(Obstacles {
            layout: ObstacleLayout::Even,
            ..Obstacles::default()
        }),
        bots: None,
    };
    assert!(replay_scene(&track, &even).unwrap_err().contains("reset"));
    let bots = Scenario {
        obstacles: None,
        bots: Some(reward_studio::deepracer::objects::Bots::default()),
    };
    assert!(replay_scene(&track, &bots).unwrap_err().contains("bot"));
    assert!(
        replay_scene(&track, &Scenario::default())
            .unwrap()
            .is_none()
    );
}

/// A policy sees the objects near it as the step's params do: the nearest in its window
/// first, its proximity and its side; nothing beyond the window or on an empty track.
#[test]
fn the_observation_holds_the_objects_near_the_car_and_nothing_elsewhere() {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::deepracer::params::BasePose;
    use reward_studio::policy::observation::{ObservationSpec, Observer};
    use reward_studio::sim::car::CarState;
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let scene = Obstacles::default().scene(&track, 0);
    let spec = ObservationSpec::seeing_objects(true);
    assert_eq!(spec.len(), ObservationSpec::default().len() + 6);
    let names = spec.names();
    assert_eq!(
        &names[names.len() - 6..],
        [
            "object_0_proximity",
            "object_0_side",
            "object_0_free_lane",
            "object_1_proximity",
            "object_1_side",
            "object_1_free_lane",
        ]
    );
    let observer = Observer::new(&track, &spec);
    let box0_m = scene.distance_along_m(0);
    let offset0_m = scene.offset_m(0);
    // The first box is on the inner lane, on the left of a counter-clockwise lap.
    assert!(track.is_ccw() && offset0_m > 0.1, "{offset0_m}");
    let at = |front_s_m: f64| {
        // BasePose::spawn puts base_link at the fraction; its front point is 0.14 m ahead.
        let pose = BasePose::spawn(&track, (front_s_m - 0.14) / track.length_m());
        CarState::at_rest(pose)
    };
    let n = ObservationSpec::default().len();
    // 1 m before the box: proximity 1 − 1/2.5, the side the box's offset over the half-width.
    let obs = observer.observe(&at(box0_m - 1.0), None, &mut None, Some(&scene));
    assert!((obs[n] - 0.6).abs() < 0.01, "{:?}", &obs[n..]);
    let half_width_m = 0.5 * track.inner_border_m()[0].distance(track.outer_border_m()[0]);
    assert!(
        (obs[n + 1] - 0.6 * offset0_m / half_width_m).abs() < 0.02,
        "{:?}",
        &obs[n..]
    );
    // The way to the free lane: the box is on the left, so the right-hand lane, half the
    // half-width right of the centre line, from the car's own offset.
    assert!(
        (obs[n + 2] - 0.6 * (-0.5 - obs[0])).abs() < 1e-12,
        "{:?}",
        &obs[n..]
    );
    // The second box (30 %) is 2.5 m or more further: not seen.
    assert_eq!(&obs[n + 3..], [0.0, 0.0, 0.0]);
    // Alongside the box (its centre 0.3 m behind the front point): proximity 1.
    let alongside = observer.observe(&at(box0_m + 0.3), None, &mut None, Some(&scene));
    assert!((alongside[n] - 1.0).abs() < 1e-12, "{:?}", &alongside[n..]);
    // Between the last box (45 %) and the lap's end, and on an empty track: all zeros.
    let far = observer.observe(&at(0.8 * track.length_m()), None, &mut None, Some(&scene));
    assert_eq!(&far[n..], [0.0; 6]);
    let empty = observer.observe(&at(box0_m - 1.0), None, &mut None, None);
    assert_eq!(&empty[n..], [0.0; 6]);
    assert_eq!(&empty[..n], &obs[..n]);
}

/// Trainers on a track with boxes learn policies that see them, and their files say so; a
/// policy file from before objects were seen loads blind to them, and a bad object spec is
/// refused with its field.
#[test]
fn policies_trained_with_boxes_record_that_they_see_objects_and_old_files_load() {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::policy::Policy;
    use reward_studio::reward::presets;
    use reward_studio::sim::Simulator;
    use reward_studio::train::{TrainSettings, Trainer};
    let old = Policy::from_json(
        "reinvent_paper_policy.json",
        crate::cross_target::POLICY_JSON,
    )
    .unwrap();
    assert_eq!(old.observation.objects, None);
    assert!(!old.to_json().contains("\"objects\""));
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    let settings = TrainSettings {
        population: 4,
        elite: 2,
        starts: 1,
        max_steps: Some(20),
        ..TrainSettings::default()
    };
    let blind = Trainer::new(&sim, presets::preset("paper").unwrap(), settings.clone());
    assert_eq!(blind.policy().observation.objects, None);
    sim.obstacles = Some(Obstacles::default());
    let mut seeing = Trainer::new(&sim, presets::preset("paper").unwrap(), settings);
    seeing.iterate(&sim).unwrap();
    let policy = seeing.policy();
    let text = policy.to_json();
    assert!(text.contains("\"objects\""), "{text}");
    let again = Policy::from_json("seeing.json", &text).unwrap();
    assert_eq!(again, policy);
    // A file from before the free lane was seen reads as it was written: two entries each.
    assert!(text.contains("\"free_lane\": true"), "{text}");
    let before = Policy::from_json(
        "before.json",
        &text
            .replace(",\n      \"free_lane\": true", "")
            .replace("\"free_lane\": true", ""),
    );
    assert!(
        matches!(&before, Err(e) if e.to_string().contains("columns")),
        "the old spec is 4 entries short of the weights: {before:?}"
    );
    let bad = text.replace("\"count\": 2", "\"count\": 0");
    assert_ne!(bad, text);
    let error = Policy::from_json("bad.json", &bad).unwrap_err().to_string();
    assert!(
        error.contains("bad.json") && error.contains("objects.count is 0"),
        "{error}"
    );
}

/// The CEM preview learns to pass the three default boxes at its settings for a race with
/// objects; the browser runs the same training in `tests/web.rs`
/// (`the_fast_trainer_passes_three_boxes_in_the_browser`).
#[test]
fn cem_learns_to_pass_three_boxes_and_still_laps_the_empty_track() {
    use reward_studio::deepracer::objects::RaceType;
    use reward_studio::train::{LearnerSettings, TrainSettings};
    let settings = TrainSettings::for_race(RaceType::ObjectAvoidance);
    assert_eq!((settings.population, settings.elite), (48, 8));
    let iterations =
        crate::boxes_training::iterations_to_pass_three_boxes(LearnerSettings::Cem(settings), 15);
    eprintln!("CEM passed the three boxes after {iterations} iterations");
}

/// PPO with the console's hyperparameters does the same.
#[test]
fn ppo_learns_to_pass_three_boxes_and_still_laps_the_empty_track() {
    use reward_studio::train::LearnerSettings;
    use reward_studio::train::ppo::PpoSettings;
    let iterations = crate::boxes_training::iterations_to_pass_three_boxes(
        LearnerSettings::Ppo(PpoSettings::default()),
        40,
    );
    eprintln!("PPO passed the three boxes after {iterations} iterations");
}

/// The evaluation's restarts after a crash (OBJECTS.md §7), with pure pursuit blind to the
/// boxes (it steers back to the centre line and so into the box again): each crash is logged
/// `crashed` with `is_crashed`, then `COLLISION_PENALTY` of `pause` steps with no reward call
/// while the car stands, then a restart from rest `RESET_BEHIND_DIST` behind the box on the
/// lane away from it; after the resets are used, the next crash ends the episode. Without
/// resets the first crash ends it, as in training.
#[test]
fn the_evaluation_restarts_the_car_behind_the_box_after_a_pause() {
    use reward_studio::deepracer::objects::Obstacles;
    use reward_studio::drivers::PurePursuit;
    use reward_studio::reward::host::Recorder;
    use reward_studio::sim::{CrashResets, Simulator, Status};
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.obstacles = Some(Obstacles::default());
    let blind = || {
        let mut driver = PurePursuit::default();
        driver.avoid_objects = false;
        driver
    };
    let training = sim.run_episode(&mut blind(), &mut Recorder::default(), 0.0);
    assert_eq!(training.status, Status::Crashed);
    assert_eq!(training.metrics().crashes, 1);
    sim.crash_resets = Some(CrashResets {
        resets: 2,
        penalty_secs: 1.0,
        behind_m: 1.0,
    });
    let evaluation = sim.run_episode(&mut blind(), &mut Recorder::default(), 0.0);
    assert_eq!(evaluation.status, Status::Crashed);
    assert_eq!(evaluation.metrics().crashes, 3);
    // The first crash is training's, step for step.
    let first = evaluation
        .steps
        .iter()
        .position(|s| s.status == Status::Crashed)
        .unwrap();
    assert_eq!(first + 1, training.steps.len());
    assert_eq!(evaluation.steps[first].params, training.steps[first].params);
    assert!(evaluation.steps[first].reward.is_some());
    // 15 pause steps (1 s at 15 Hz): no reward call, the car where it crashed, steps and time
    // running on.
    let pause = &evaluation.steps[first + 1..first + 16];
    for (k, s) in pause.iter().enumerate() {
        assert_eq!(s.status, Status::Pause, "pause step {k}");
        assert!(s.reward.is_none() && !s.params.is_crashed);
        assert_eq!(s.car.pose, evaluation.steps[first].car.pose);
        assert_eq!(
            s.params.steps,
            evaluation.steps[first].params.steps + 1.0 + k as f64
        );
    }
    // Then from rest 1 m behind the box it hit (the first, 15 % in, inside) on the outer lane.
    let restart = &evaluation.steps[first + 16];
    assert_eq!(restart.status, Status::InProgress);
    assert_eq!(restart.car.speed_mps, 0.0);
    let scene = restart.scene.as_ref().unwrap();
    let lanes = Lanes::new(&track);
    let behind = lanes.place(&track, scene.distance_along_m(0) - 1.0, Lane::Outer);
    assert!(restart.car.pose.position_m.distance(behind.position_m) < 1e-12);
    // Two pauses in all: the third crash ends the episode.
    let pauses = evaluation
        .steps
        .iter()
        .filter(|s| s.status == Status::Pause)
        .count();
    assert_eq!(pauses, 30);
}
