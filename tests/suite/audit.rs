//! The reward audit on hand-worked rewards (issue 41's first "Done when" line): what each must
//! rank first, warn of, and say of fast laps.

use std::cell::Cell;

use reward_studio::analysis::audit::{Audit, AuditSettings, CRAWL, FAST_LAP, STANDING, audit};
use reward_studio::deepracer::action_space::ActionSpace;
use reward_studio::deepracer::params::Params;
use reward_studio::reward::engine::Breakdown;
use reward_studio::reward::{Design, RewardFailure, RewardFunction, RewardProgram, presets};
use reward_studio::sim::Simulator;
use reward_studio::track::catalog;

/// A reward written as a function of the params and the previous call's progress.
struct Written(fn(&Params, f64) -> f64);

struct WrittenRun {
    f: fn(&Params, f64) -> f64,
    previous: Cell<f64>,
    calls: u64,
}

impl RewardProgram for Written {
    fn start(&self) -> Result<Box<dyn RewardFunction>, RewardFailure> {
        Ok(Box::new(WrittenRun {
            f: self.0,
            previous: Cell::new(0.0),
            calls: 0,
        }))
    }
}

impl RewardFunction for WrittenRun {
    fn call(&mut self, params: &Params) -> Result<Breakdown, RewardFailure> {
        let value = (self.f)(params, self.previous.get());
        self.previous.set(params.progress.value());
        self.calls += 1;
        Ok(Breakdown::total_only(value, self.calls))
    }

    fn fork(&self) -> Option<Box<dyn RewardFunction>> {
        None
    }
}

fn audit_on(program: &dyn RewardProgram) -> Audit {
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.action_space = ActionSpace::continuous(0.5, 4.0, 30.0);
    audit(&sim, program, None, &AuditSettings::default()).unwrap()
}

/// One of the report's warnings says `text`.
fn assert_warns(report: &Audit, text: &str) {
    assert!(
        report.warnings.iter().any(|w| w.contains(text)),
        "no warning says {text:?}: {:?}",
        report.warnings
    );
}

fn score<'a>(report: &'a Audit, name: &str) -> &'a reward_studio::analysis::audit::BehaviourScore {
    report
        .behaviours
        .iter()
        .find(|b| b.name == name)
        .unwrap_or_else(|| panic!("no {name} in {:?}", report.ranking))
}

#[test]
fn a_constant_reward_ranks_the_crawl_first_and_warns() {
    // `return 1.0`: a design with no term and a base reward of 1.
    let design = Design {
        base_reward: 1.0,
        ..Design::default()
    };
    let report = audit_on(&design);
    assert!(
        report.ranking[0] == CRAWL || report.ranking[0] == STANDING,
        "{:?}",
        report.ranking
    );
    assert_warns(&report, "expect a slow car");
    // Every lap pays one per step: the longer, the more.
    assert!(score(&report, CRAWL).lapped && score(&report, FAST_LAP).lapped);
    assert!(score(&report, CRAWL).total > score(&report, FAST_LAP).total);
}

#[test]
fn a_progress_per_step_reward_ranks_the_fast_lap_first_and_faster_laps_pay_more() {
    // The progress made this step (0 off track): a lap pays 100 however long it takes, so the
    // discount alone prefers the fast one.
    let report = audit_on(&Written(|p, previous| {
        if p.is_offtrack {
            0.0
        } else {
            (p.progress.value() - previous).max(0.0)
        }
    }));
    assert_eq!(report.ranking[0], FAST_LAP, "{:?}", report.behaviours);
    let tau = report.fast_lap_tau.unwrap();
    assert!(tau < 0.0, "τ = {tau}");
    // It pays only on track: running off earns less than finishing, and nothing warns of it.
    assert!(
        !report.warnings.iter().any(|w| w.contains("running")),
        "{:?}",
        report.warnings
    );
    assert!(score(&report, "off track at 90 %").total < score(&report, FAST_LAP).total);
}

#[test]
fn the_aws_centre_line_sample_ranks_the_centre_line_above_both_border_lines() {
    let report = audit_on(&presets::preset("centerline").unwrap());
    let centre = score(&report, "centre line at 1 m/s").discounted_return;
    for side in ["left", "right"] {
        let border = score(&report, &format!("{side} border line at 1 m/s"));
        assert!(
            centre > border.discounted_return,
            "{side}: {} against the centre's {centre}",
            border.discounted_return
        );
    }
}

#[test]
fn the_audit_pays_each_behaviour_from_a_fresh_run_and_says_standing_still_once() {
    let design = Design {
        base_reward: 1.0,
        ..Design::default()
    };
    let report = audit_on(&design);
    // Every call pays 1: a behaviour's return is its count of calls (steps less PREPARE).
    for b in &report.behaviours {
        assert_eq!(b.total, (b.steps - 1) as f64, "{}", b.name);
    }
    let standing = report
        .warnings
        .iter()
        .filter(|w| w.contains("standing still"))
        .count();
    assert_eq!(standing, 1, "{:?}", report.warnings);
}

mod landscape {
    use reward_studio::analysis::landscape::{
        LandscapeSettings, action_grid, landscape_grid, pay, probe_runs, values_of_runs,
    };
    use reward_studio::deepracer::action_space::ActionSpace;
    use reward_studio::reward::{RewardEngine, RewardFunction, presets};
    use reward_studio::sim::Simulator;
    use reward_studio::track::catalog;

    fn reinvent() -> reward_studio::track::Track {
        catalog::find("reinvent_base").unwrap().load().unwrap()
    }

    #[test]
    fn the_probes_stand_where_the_grid_says_heading_and_speed_as_asked() {
        let track = reinvent();
        let sim = Simulator::new(&track);
        let settings = LandscapeSettings {
            speed_mps: 2.0,
            heading_offset_deg: 10.0,
            ..LandscapeSettings::default()
        };
        let grid = landscape_grid(&sim, &settings);
        assert_eq!(grid.shares.len(), 11);
        assert_eq!(grid.probes.len(), grid.stations_m.len() * 11);
        let mut last_progress = 0.0;
        for (i, s_m) in grid.stations_m.iter().enumerate() {
            let centre = &grid.probes[grid.index(i, 5)].at;
            // The centre share is on the centre line, its progress the station's share of
            // the lap (past the first step's travel: before it the episode starts a step
            // behind the line), rising station by station.
            assert!(
                centre.distance_from_center < 1e-9,
                "{}",
                centre.distance_from_center
            );
            if *s_m > 2.0 / 15.0 {
                let expected = 100.0 * s_m / track.length_m();
                let got = centre.progress.value();
                assert!((got - expected).abs() < 0.05, "{i}: {got} for {expected}");
                assert!(centre.progress.value() > last_progress);
                last_progress = centre.progress.value();
            }
            for (j, share) in grid.shares.iter().enumerate() {
                let p = &grid.probes[grid.index(i, j)];
                assert_eq!(p.at.speed, 2.0);
                assert_eq!(p.at.steering_angle, 0.0);
                assert_eq!(p.at.steps, p.before.steps + 1.0);
                if share.abs() > 0.05 {
                    assert_eq!(p.at.is_left_of_center, *share > 0.0, "{i} {share}");
                }
                // The step before is a step's travel (2 m/s × 1/15 s) behind on the heading.
                let before = glam::DVec2::new(p.before.x, p.before.y);
                let at = glam::DVec2::new(p.at.x, p.at.y);
                assert!((before.distance(at) - 2.0 / 15.0).abs() < 1e-9);
                assert!(p.at.heading == p.before.heading);
            }
            // Half the width to each side at ±1 (within the border's bends).
            let left = &grid.probes[grid.index(i, 10)].at;
            let right = &grid.probes[grid.index(i, 0)].at;
            let across = left.distance_from_center + right.distance_from_center;
            assert!(
                (across - centre.track_width).abs() < 0.05 * centre.track_width,
                "{i}: {across} across a road {} wide",
                centre.track_width
            );
        }
        // Heading: the centre line's direction plus 10° (first station, on a straight).
        let first = &grid.probes[grid.index(0, 5)].at;
        let [a, b] = first.closest_waypoints;
        let w = &track.waypoints_m();
        let direction = (w[b].y - w[a].y).atan2(w[b].x - w[a].x).to_degrees();
        assert!(
            (first.heading - direction - 10.0).abs() < 1.0,
            "{}",
            first.heading
        );
    }

    #[test]
    fn the_centre_line_sample_pays_its_markers_across_the_road() {
        let track = reinvent();
        let sim = Simulator::new(&track);
        let grid = landscape_grid(&sim, &LandscapeSettings::default());
        let values = pay(&presets::preset("centerline").unwrap(), &grid.probes).unwrap();
        // AWS: 1 within 0.1 of the width, 0.5 within 0.25, 0.1 within 0.5, else 1e-3.
        // Shares 0, ±0.4 and ±0.8 of the half width are 0, 0.2 and 0.4 of the width.
        for i in 0..grid.stations_m.len() {
            for (j, expected) in [(5, 1.0), (3, 0.5), (7, 0.5), (1, 0.1), (9, 0.1)] {
                assert_eq!(values[grid.index(i, j)], expected, "station {i} share {j}");
            }
        }
    }

    #[test]
    fn a_design_pays_each_probe_as_a_fresh_engine_does() {
        let track = reinvent();
        let sim = Simulator::new(&track);
        let design = presets::preset("paper").unwrap();
        let grid = landscape_grid(&sim, &LandscapeSettings::default());
        let values = pay(&design, &grid.probes).unwrap();
        for (k, probe) in grid.probes.iter().enumerate().step_by(37) {
            let mut engine = RewardEngine::new(design.clone());
            engine.call(&probe.before).unwrap();
            let expected = engine.call(&probe.at).unwrap().total;
            assert!((values[k] - expected).abs() <= 1e-9, "{k}");
            assert!(values[k].is_finite());
        }
        // One run through all the probes pays otherwise: the paper keeps a history.
        let mut engine = RewardEngine::new(design);
        let [calls]: [Vec<_>; 1] = probe_runs(&grid.probes, true).try_into().unwrap();
        let one_run: Vec<f64> = calls
            .iter()
            .map(|p| engine.call(p).unwrap().total)
            .collect();
        let from_one_run = values_of_runs(&[one_run]);
        assert_eq!(from_one_run.len(), values.len());
        assert_eq!(from_one_run[0], values[0]);
    }

    #[test]
    fn the_probes_see_the_objects_where_the_first_step_of_an_episode_sees_them() {
        use reward_studio::deepracer::objects::Bots;
        let track = reinvent();
        let mut sim = Simulator::new(&track);
        sim.bots = Some(Bots::default());
        let mut recorder = reward_studio::reward::host::Recorder::default();
        let mut driver = reward_studio::drivers::PurePursuit::default();
        let episode = sim.run_episode(&mut driver, &mut recorder, 0.0);
        let first = &episode.steps[0].params;
        assert_eq!(first.objects_location.len(), 3);
        let grid = landscape_grid(&sim, &LandscapeSettings::default());
        for probe in grid.probes.iter().step_by(101) {
            assert_eq!(probe.at.objects_location, first.objects_location);
        }
    }

    #[test]
    fn the_action_grid_spans_the_space_and_the_paper_charges_for_steering() {
        let track = reinvent();
        let sim = Simulator::new(&track);
        let space = ActionSpace::discrete_grid(30.0, 3, 3.0, 2);
        let grid = action_grid(&sim, 1.0, 0.0, 0.0, &space);
        assert_eq!(grid.steerings_deg.first(), Some(&-30.0));
        assert_eq!(grid.steerings_deg.last(), Some(&30.0));
        assert_eq!(
            grid.speeds_mps,
            (0..9).map(|i| 1.5 + 0.1875 * i as f64).collect::<Vec<_>>()
        );
        assert_eq!(grid.actions.len(), 6);
        let values = pay(&presets::preset("paper").unwrap(), &grid.probes).unwrap();
        let n = grid.steerings_deg.len();
        for i in 0..grid.speeds_mps.len() {
            let straight = values[i * n + n / 2];
            assert!(straight > values[i * n], "speed row {i}");
            assert!(straight > values[i * n + n - 1], "speed row {i}");
        }
    }
}

#[test]
fn weaving_is_measured_against_the_crawl_when_the_compare_speed_is_the_least() {
    // A space from 1 m/s: the centre line at 1 m/s is the crawl, and weaving at 1 m/s is
    // measured against it. The reward pays being away from the centre.
    let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    let mut sim = Simulator::new(&track);
    sim.action_space = ActionSpace::continuous(1.0, 4.0, 30.0);
    let report = audit(
        &sim,
        &Written(|p, _| p.distance_from_center),
        None,
        &AuditSettings::default(),
    )
    .unwrap();
    assert!(
        !report.ranking.iter().any(|n| n == "centre line at 1 m/s"),
        "{:?}",
        report.ranking
    );
    assert_warns(&report, "weaving ±0.23 m at 1 m/s pays");
}
