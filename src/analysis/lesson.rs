//! "What does this reward teach?": the trained policy's episode against pure pursuit's, with
//! warnings for the behaviours that usually mean the reward is being gamed, and the component
//! that pays for the behaviour most; and against the racing-line driver's lap (the fast lap the
//! track allows), how much slower it is and which term pays for the slowness.

use crate::reward::Term;
use crate::sim::{Episode, Status};

/// A trained lap slower than this many pure-pursuit laps is "crawling".
pub const SLOW_FACTOR: f64 = 1.5;

/// A trained lap more than this share slower than the racing-line driver's is worth a word.
pub const RACING_LINE_SLACK: f64 = 0.05;

#[derive(Clone, Debug, PartialEq)]
pub struct Lesson {
    pub trained_lap_secs: Option<f64>,
    pub reference_lap_secs: Option<f64>,
    /// Plain sentences, most serious first.
    pub warnings: Vec<String>,
    /// The term with the largest summed contribution over the trained episode, and its share of
    /// all positive contributions.
    pub top_term: Option<(Term, f64)>,
    /// Against the racing-line driver's lap, when it has one and the trained lap is slower.
    pub racing_line: Option<SlowerThanTheLine>,
}

/// A trained lap slower than the racing-line driver's, under the same reward.
#[derive(Clone, Debug, PartialEq)]
pub struct SlowerThanTheLine {
    pub trained_lap_secs: f64,
    pub line_lap_secs: f64,
    /// What the trained lap was paid minus what the racing line's lap was paid.
    pub extra_reward: f64,
    /// The term whose pay grows most with the slowness (the trained lap's sum minus the line
    /// lap's), and that difference.
    pub paying_term: Option<(Term, f64)>,
}

impl SlowerThanTheLine {
    /// The lesson in words.
    pub fn sentence(&self) -> String {
        let (t, l) = (self.trained_lap_secs, self.line_lap_secs);
        let mut text = format!(
            "It is {:.1} s ({:.0} %) slower than the racing-line driver ({l:.1} s against {t:.1} s).",
            t - l,
            (t / l - 1.0) * 100.0
        );
        if self.extra_reward > 0.0 {
            text.push_str(&format!(
                " The reward pays the slower lap {:.1} more",
                self.extra_reward
            ));
            if let Some((term, gain)) = self.paying_term {
                text.push_str(&format!(
                    ", most of it through {} (+{gain:.1}): a term paid every step pays a \
                     longer lap more; a larger finish bonus, a per-step cost or pay by \
                     progress counters it",
                    term.label()
                ));
            }
            text.push('.');
        } else {
            text.push_str(&format!(
                " The reward pays the racing line's lap {:.1} more: the policy has not found it \
                 yet (train longer), or cannot hold it with this action space.",
                -self.extra_reward
            ));
        }
        text
    }
}

/// What each term paid over an episode (each contribution through `keep`), and the total.
fn paid_by_term(episode: &Episode, keep: fn(f64) -> f64) -> ([f64; Term::COUNT], f64) {
    let mut paid = [0.0f64; Term::COUNT];
    let mut total = 0.0;
    for breakdown in episode.steps.iter().filter_map(|s| s.reward.as_ref()) {
        for (k, term) in breakdown.terms.iter().enumerate() {
            if term.enabled && term.contribution.is_finite() {
                paid[k] += keep(term.contribution);
            }
        }
        if breakdown.total.is_finite() {
            total += breakdown.total;
        }
    }
    (paid, total)
}

/// The trained lap against the racing-line driver's (both complete laps, paid by the same
/// reward): `None` unless the trained one is more than [`RACING_LINE_SLACK`] slower.
pub fn against_the_line(trained: &Episode, line: &Episode) -> Option<SlowerThanTheLine> {
    let trained_lap_secs = trained.metrics().lap_time_secs?;
    let line_lap_secs = line.metrics().lap_time_secs?;
    if trained_lap_secs <= line_lap_secs * (1.0 + RACING_LINE_SLACK) {
        return None;
    }
    let (mine, mine_total) = paid_by_term(trained, |c| c);
    let (theirs, theirs_total) = paid_by_term(line, |c| c);
    let paying_term = (0..Term::COUNT)
        .map(|k| (Term::ALL[k], mine[k] - theirs[k]))
        .filter(|(_, gain)| *gain > 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1));
    Some(SlowerThanTheLine {
        trained_lap_secs,
        line_lap_secs,
        extra_reward: mine_total - theirs_total,
        paying_term,
    })
}

/// Compare the trained policy's episode with the reference (pure pursuit) on the same track,
/// and with the racing-line driver's episode when there is one.
pub fn lesson(trained: &Episode, reference: &Episode, line: Option<&Episode>) -> Lesson {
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
    let (paid, _) = paid_by_term(trained, |c| c.max(0.0));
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
        racing_line: line.and_then(|line| against_the_line(trained, line)),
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
        let l = lesson(&slow, &fast, None);
        assert!(l.trained_lap_secs.unwrap() > SLOW_FACTOR * l.reference_lap_secs.unwrap());
        assert!(l.warnings[0].starts_with("It crawls"), "{:?}", l.warnings);
        // The centre-line preset pays through its one term.
        assert_eq!(l.top_term.map(|t| t.0), Some(Term::Centerline));
        assert!(lesson(&fast, &fast, None).warnings.is_empty());
    }

    #[test]
    fn slower_than_the_racing_line_says_how_much_and_which_term_pays() {
        use crate::reward::DesignOnTrack;
        let track = catalog::find("reinvent_base").unwrap().load().unwrap();
        let sim = Simulator::new(&track);
        let limits = crate::drivers::racing_line::limits_of(&sim);
        let line = crate::drivers::racing_line::line_of(&sim).unwrap();
        // The racing-line driver at the line's speeds, and on the same line at 0.6 m/s.
        let driver = |limits: &crate::raceline::CarLimits| {
            crate::drivers::racing_line::racing_line_driver(
                &line,
                limits,
                crate::drivers::racing_line::DEFAULT_LOOKAHEAD_M,
                crate::raceline::DEFAULT_GRIP_SHARE,
            )
        };
        let crawl = crate::raceline::CarLimits {
            top_speed_mps: 0.6 * limits.speed_gain,
            ..limits.clone()
        };
        let episodes = |design: crate::reward::Design| {
            let bound = DesignOnTrack::new(design, &track, &limits).unwrap();
            let slow = sim.run_episode(&mut driver(&crawl), &mut bound.engine(), 0.0);
            let fast = sim.run_episode(&mut driver(&limits), &mut bound.engine(), 0.0);
            (slow, fast)
        };
        // Paid every step for holding the line: the slow lap on it collects more.
        let mut on_the_line = crate::reward::Design::default();
        on_the_line.line_distance.enabled = true;
        let (slow, fast) = episodes(on_the_line);
        let l = lesson(&slow, &slow, Some(&fast)).racing_line.unwrap();
        assert!(l.trained_lap_secs > 1.5 * l.line_lap_secs, "{l:?}");
        assert!(l.extra_reward > 0.0, "{l:?}");
        let (term, gain) = l.paying_term.unwrap();
        assert_eq!(term, Term::LineDistance);
        assert!((gain - l.extra_reward).abs() < 1e-9, "{l:?}");
        let text = l.sentence();
        assert!(
            text.starts_with("It is ") && text.contains(term.label()),
            "{text}"
        );
        // Paid mostly at the finish, by its pace: the fast lap is paid more.
        let mut finish_only = crate::reward::Design::default();
        finish_only.pace.enabled = true;
        finish_only.pace.weight = 0.01;
        finish_only.pace.finish_bonus_per_step = 40.0;
        finish_only.pace.slow_share = 5.0;
        let (slow, fast) = episodes(finish_only);
        let l = lesson(&slow, &slow, Some(&fast)).racing_line.unwrap();
        assert!(l.extra_reward < 0.0, "{l:?}");
        assert!(
            l.sentence().contains("pays the racing line's lap"),
            "{}",
            l.sentence()
        );
        // As fast as the line: nothing to say.
        assert_eq!(against_the_line(&fast, &fast), None);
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
        let l = lesson(&circling, &reference, None);
        assert!(
            l.warnings[0].starts_with("It turns back or circles"),
            "{:?}",
            l.warnings
        );
        assert!(lesson(&reference, &reference, None).warnings.is_empty());
    }
}
