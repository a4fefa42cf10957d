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
    assert!(
        report
            .warnings
            .iter()
            .any(|w| w.contains("expect a slow car")),
        "{:?}",
        report.warnings
    );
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
