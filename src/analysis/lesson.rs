//! "What does this reward teach?": the trained policy's episode against pure pursuit's, with
//! warnings for the behaviours that usually mean the reward is being gamed, and the component
//! that pays for the behaviour most.

use crate::reward::Term;
use crate::sim::{Episode, Status};

/// A trained lap slower than this many pure-pursuit laps is "crawling".
pub const SLOW_FACTOR: f64 = 1.5;

#[derive(Clone, Debug, PartialEq)]
pub struct Lesson {
    pub trained_lap_secs: Option<f64>,
    pub reference_lap_secs: Option<f64>,
    /// Plain sentences, most serious first.
    pub warnings: Vec<String>,
    /// The term with the largest summed contribution over the trained episode, and its share of
    /// all positive contributions.
    pub top_term: Option<(Term, f64)>,
}

/// Compare the trained policy's episode with the reference (pure pursuit) on the same track.
pub fn lesson(trained: &Episode, reference: &Episode) -> Lesson {
    let t = trained.metrics();
    let r = reference.metrics();
    let mut warnings = Vec::new();
    match t.status {
        Status::LapComplete => {}
        Status::Immobilized => {
            warnings.push("It stops: the car stands still until the episode ends.".to_owned())
        }
        Status::Reversed => warnings.push(
            "It turns back or circles: the car drove the wrong way for 15 steps (a U-turn, \
                 or half of a circle)."
                .to_owned(),
        ),
        status => warnings.push(format!(
            "It does not finish a lap ({} at {:.0} %).",
            status.label(),
            t.completion_pct
        )),
    }
    if let (Some(lap), Some(reference_lap)) = (t.lap_time_secs, r.lap_time_secs)
        && lap > SLOW_FACTOR * reference_lap
    {
        warnings.push(format!(
            "It crawls: a {lap:.1} s lap against {reference_lap:.1} s for pure pursuit. A reward \
             paid every step pays more for a slower lap; a per-step cost or a reward for speed \
             counters it."
        ));
    }
    if t.mean_abs_steering_change_deg > 5.0
        && t.mean_abs_steering_change_deg > 2.0 * r.mean_abs_steering_change_deg
    {
        warnings.push(format!(
            "It zig-zags: mean |Δsteering| {:.1}° against {:.1}° for pure pursuit.",
            t.mean_abs_steering_change_deg, r.mean_abs_steering_change_deg
        ));
    }
    let mut paid = [0.0f64; Term::COUNT];
    for breakdown in trained.steps.iter().filter_map(|s| s.reward.as_ref()) {
        for (k, term) in breakdown.terms.iter().enumerate() {
            if term.enabled && term.contribution.is_finite() {
                paid[k] += term.contribution.max(0.0);
            }
        }
    }
    let total: f64 = paid.iter().sum();
    let top_term = (total > 0.0)
        .then(|| {
            paid.iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, v)| (Term::ALL[k], v / total))
        })
        .flatten();
    Lesson {
        trained_lap_secs: t.lap_time_secs,
        reference_lap_secs: r.lap_time_secs,
        warnings,
        top_term,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drivers::{PurePursuit, SpeedPlan};
    use crate::reward::{RewardEngine, presets};
    use crate::sim::Simulator;
    use crate::track::catalog;

    #[test]
    fn a_slow_lap_is_called_crawling_and_the_paying_term_named() {
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let sim = Simulator::new(&track);
        let design = presets::preset("centerline").unwrap();
        let run = |speed_mps: f64| {
            let mut driver = PurePursuit::new(0.5, SpeedPlan::Constant { speed_mps });
            sim.run_episode(&mut driver, &mut RewardEngine::new(design.clone()), 0.0)
        };
        let (slow, fast) = (run(0.5), run(1.0));
        let l = lesson(&slow, &fast);
        assert!(l.trained_lap_secs.unwrap() > SLOW_FACTOR * l.reference_lap_secs.unwrap());
        assert!(l.warnings[0].starts_with("It crawls"), "{:?}", l.warnings);
        // The centre-line preset pays through its one term.
        assert_eq!(l.top_term.map(|t| t.0), Some(Term::Centerline));
        assert!(lesson(&fast, &fast).warnings.is_empty());
    }

    #[test]
    fn a_car_at_full_lock_circles_and_is_said_to_turn_back() {
        use crate::deepracer::action_space::Action;
        use crate::drivers::Recorded;
        // A wide ring road (radius 6 m, 4 m wide): room to circle on the spot.
        let ring = |r: f64| {
            (0..=120)
                .map(|k| {
                    let a = k as f64 / 120.0 * std::f64::consts::TAU;
                    glam::DVec2::new(r * a.cos(), r * a.sin())
                })
                .collect::<Vec<_>>()
        };
        let track = crate::track::Track::new(ring(6.0), ring(4.0), ring(8.0)).unwrap();
        let sim = Simulator::new(&track);
        let design = presets::preset("centerline").unwrap();
        let reference = sim.run_episode(
            &mut PurePursuit::default(),
            &mut RewardEngine::new(design.clone()),
            0.0,
        );
        let full_lock = Action {
            steering_angle_deg: 30.0,
            speed_mps: 0.4,
        };
        let circling = sim.run_episode(
            &mut Recorded::new(vec![full_lock]),
            &mut RewardEngine::new(design),
            0.0,
        );
        // Circling drives backwards half of every turn: DeepRacer's reversed rule ends it.
        assert_eq!(circling.status, crate::sim::Status::Reversed);
        let l = lesson(&circling, &reference);
        assert!(
            l.warnings[0].starts_with("It turns back or circles"),
            "{:?}",
            l.warnings
        );
        assert!(lesson(&reference, &reference).warnings.is_empty());
    }
}
