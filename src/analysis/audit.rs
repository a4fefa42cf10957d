//! What a reward pays for, before any training: a battery of behaviours driven on the same
//! track from the same start (the fast lap on the racing line, the centre line at constant
//! speeds, the crawl, weaving, the inside and outside lines, running off at 90 % and 50 % of
//! the lap, standing still), each scored by the reward from a fresh run, ranked by the
//! discounted return PPO maximises, with a sentence for each trap found and Kendall's τ
//! between lap time and discounted return over the behaviours that lap.
//!
//! ```
//! use reward_studio::analysis::audit::{audit, AuditSettings};
//! use reward_studio::reward::presets;
//! use reward_studio::sim::Simulator;
//! use reward_studio::track::catalog;
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let sim = Simulator::new(&track);
//! let program = presets::preset("centerline").unwrap();
//! let report = audit(&sim, &program, None, &AuditSettings::default()).unwrap();
//! assert_eq!(report.behaviours.len(), report.ranking.len());
//! ```

use glam::DVec2;
use serde::Serialize;

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::deepracer::params::Params;
use crate::deepracer::params::{BasePose, ParamsBuilder};
use crate::drivers::racing_line::{self, DEFAULT_LOOKAHEAD_M};
use crate::drivers::{PurePursuit, SpeedPlan};
use crate::geom::polyline::Polyline;
use crate::raceline::{DEFAULT_GRIP_SHARE, RacingLine};
use crate::reward::host::Recorder;
use crate::reward::{Breakdown, RewardFailure, RewardProgram};
use crate::sim::car::CarState;
use crate::sim::{Driver, DriverView, Episode, Simulator, Status, TraceStep};
use crate::track::Track;

/// What the battery is driven with.
#[derive(Clone, Debug, PartialEq)]
pub struct AuditSettings {
    /// γ of the discounted return (PPO's `discount_factor`; the console's 0.999).
    pub gamma: f64,
    /// The centre line's constant speeds (m/s), clipped to the action space's range.
    pub speeds_mps: Vec<f64>,
    /// The speed of the weaving, border and running-off behaviours (m/s, clipped).
    pub compare_speed_mps: f64,
    /// Weaving: the amplitudes as shares of the half width, and the period (m of centre line).
    pub weave_shares: [f64; 2],
    pub weave_period_m: f64,
    /// The border lines keep this far inside the border (m).
    pub border_margin_m: f64,
}

impl Default for AuditSettings {
    fn default() -> Self {
        Self {
            gamma: 0.999,
            speeds_mps: vec![0.5, 1.0, 2.0, 3.0, 4.0],
            compare_speed_mps: 1.0,
            weave_shares: [0.3, 0.6],
            weave_period_m: 4.0,
            border_margin_m: 0.12,
        }
    }
}

/// One behaviour as the reward scored it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BehaviourScore {
    pub name: String,
    #[serde(rename = "return")]
    pub total: f64,
    pub return_per_s: f64,
    pub return_per_m: f64,
    pub discounted_return: f64,
    pub steps: usize,
    pub lapped: bool,
    pub lap_time_s: Option<f64>,
    /// How it ended.
    pub status: Status,
}

/// The audit of one reward on one track.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Audit {
    pub behaviours: Vec<BehaviourScore>,
    /// The behaviours' names by discounted return, highest first.
    pub ranking: Vec<String>,
    pub warnings: Vec<String>,
    /// Kendall's τ between lap time and discounted return over the behaviours that lap
    /// (negative: faster laps pay more); `None` with fewer than two laps.
    pub fast_lap_tau: Option<f64>,
}

/// The names of the battery's behaviours that the verdict reads.
pub const FAST_LAP: &str = "fast lap (racing line)";
pub const CRAWL: &str = "crawl";
pub const STANDING: &str = "standing still";

/// The battery as driven, before any reward pays it: each behaviour's episode with the
/// recorder's placeholder rewards. No behaviour steers by the reward, so one battery serves
/// every reward on the same track, action space and race (the app re-scores it as the design
/// changes), and a Python reward is paid by the batch ([`Battery::calls`]).
#[derive(Clone, Debug)]
pub struct Battery {
    pub behaviours: Vec<Driven>,
    /// The speed of the weaving, border and running-off behaviours (clipped to the space).
    pub compare_mps: f64,
    /// The crawl's speed (the space's least): at the compare speed, the crawl is the centre
    /// line the weaving and border lines are measured against.
    pub crawl_mps: f64,
}

/// One behaviour, driven.
#[derive(Clone, Debug)]
pub struct Driven {
    pub name: String,
    /// Its steps, the called ones with placeholder rewards ([`Episode::paid`] pays them).
    pub episode: Episode,
}

/// Drive the battery on `sim` (its track, car, action space and race) from the start line.
/// `line` is the racing line (found for the simulator when `None`; without one the fast lap
/// is left out).
pub fn drive_battery(
    sim: &Simulator<'_>,
    line: Option<&RacingLine>,
    settings: &AuditSettings,
) -> Battery {
    let line = racing_line::given_or_own(sim, line);
    let space = &sim.action_space;
    let (low, high) = (space.min_speed_mps(), space.max_speed_mps());
    let clip = |v: f64| v.clamp(low, high);
    let compare = clip(settings.compare_speed_mps);
    let track = sim.track;
    let mut battery: Vec<(String, Box<dyn Driver>)> = Vec::new();
    if let Some(line) = &line {
        let limits = racing_line::limits_of(sim);
        battery.push((
            FAST_LAP.to_owned(),
            Box::new(racing_line::racing_line_driver(
                line,
                &limits,
                DEFAULT_LOOKAHEAD_M,
                DEFAULT_GRIP_SHARE,
            )),
        ));
    }
    // At a constant speed the car corners as its grip allows: on re:Invent 2018, 2 m/s and
    // more leave the road at the first hairpin, as they would in DeepRacer.
    let constant = |v: f64| PurePursuit::new(0.5, SpeedPlan::Constant { speed_mps: v });
    battery.push((CRAWL.to_owned(), Box::new(constant(low))));
    let mut speeds: Vec<f64> = settings
        .speeds_mps
        .iter()
        .map(|v| clip(*v))
        .filter(|v| *v > low)
        .collect();
    speeds.dedup();
    for v in speeds {
        battery.push((centre_name(v), Box::new(constant(v))));
    }
    let half_width_m = 0.5 * track.width_range_m().0;
    for share in settings.weave_shares {
        let amplitude_m = share * half_width_m;
        let line = offset_line(track, |s| {
            amplitude_m * (std::f64::consts::TAU * s / settings.weave_period_m).sin()
        });
        battery.push((
            format!("weaving ±{amplitude_m:.2} m at {compare} m/s"),
            Box::new(constant(compare).with_line(line)),
        ));
    }
    let border_m = (half_width_m - settings.border_margin_m).max(0.0);
    for (side, sign) in [("left", 1.0), ("right", -1.0)] {
        let line = offset_line(track, |_| sign * border_m);
        battery.push((
            format!("{side} border line at {compare} m/s"),
            Box::new(constant(compare).with_line(line)),
        ));
    }
    for at_pct in [90.0, 50.0] {
        battery.push((
            format!("off track at {at_pct:.0} %"),
            Box::new(RunOff {
                driver: constant(compare),
                at_pct,
            }),
        ));
    }
    let mut behaviours: Vec<Driven> = battery
        .into_iter()
        .map(|(name, mut driver)| {
            let mut recorder = Recorder::default();
            let episode = sim.run_episode(driver.as_mut(), &mut recorder, 0.0);
            Driven { name, episode }
        })
        .collect();
    behaviours.push(standing_still(sim));
    Battery {
        behaviours,
        compare_mps: compare,
        crawl_mps: low,
    }
}

impl Battery {
    /// The params of each behaviour's reward calls, in step order: one run's calls each.
    pub fn calls(&self) -> Vec<Vec<Params>> {
        self.behaviours
            .iter()
            .map(|b| b.episode.called_params().cloned().collect())
            .collect()
    }

    /// The audit, each behaviour paid `rewards[k]` (its calls' totals, in order).
    pub fn score(&self, rewards: &[Vec<f64>], gamma: f64) -> Audit {
        let behaviours = self
            .behaviours
            .iter()
            .zip(rewards)
            .map(|(b, r)| score(b, r, gamma))
            .collect();
        verdict(behaviours, self.compare_mps, self.crawl_mps)
    }

    /// Each behaviour paid by a fresh run of `program`: the calls of a run in one
    /// [`RewardFunction::call_many`] (one request for a Python file).
    pub fn pay(&self, program: &dyn RewardProgram) -> Result<Vec<Vec<f64>>, RewardFailure> {
        self.calls()
            .iter()
            .map(|calls| {
                let mut run = program.start()?;
                let refs: Vec<&Params> = calls.iter().collect();
                match run.call_many(&refs) {
                    (_, Some(failure)) => Err(failure),
                    (paid, None) => Ok(paid.iter().map(|b| b.total).collect()),
                }
            })
            .collect()
    }
}

/// Drive the battery on `sim` and pay it with `program`: [`drive_battery`], then a fresh run
/// of the program per behaviour.
pub fn audit(
    sim: &Simulator<'_>,
    program: &dyn RewardProgram,
    line: Option<&RacingLine>,
    settings: &AuditSettings,
) -> Result<Audit, RewardFailure> {
    let battery = drive_battery(sim, line, settings);
    let rewards = battery.pay(program)?;
    Ok(battery.score(&rewards, settings.gamma))
}

fn centre_name(speed_mps: f64) -> String {
    format!("centre line at {speed_mps} m/s")
}

/// The car held at the start until the step cap: what a policy that stalls would earn.
/// (DeepRacer's cars cannot do it, their least speed being above 0, and its simulator would
/// end the episode as immobilised after 15 steps; the question is whether the reward pays
/// for not moving.) Step 1 is PREPARE (no call), as in an episode.
fn standing_still(sim: &Simulator<'_>) -> Driven {
    let track = sim.track;
    let scene = sim.scene_at_start(0);
    let mut builder = ParamsBuilder::new(track, 0.0)
        .with_is_reversed(sim.is_reversed)
        .with_scene(scene.clone());
    let pose = BasePose::spawn(track, 0.0);
    let last = sim.max_steps.max(2);
    let steps = (1..=last)
        .map(|step| {
            let params = builder.params(&pose, 0.0, 0.0, f64::from(step), None);
            let status = match step {
                1 => Status::Prepare,
                _ if step == last => Status::StepLimit,
                _ => Status::InProgress,
            };
            TraceStep {
                car: CarState::at_rest(pose),
                action: Action {
                    steering_angle_deg: 0.0,
                    speed_mps: 0.0,
                },
                params,
                reward: (step > 1).then(|| Breakdown::total_only(0.0, u64::from(step - 2))),
                status,
                time_secs: f64::from(step - 1) * STEP_SECS,
                scene: scene.clone(),
            }
        })
        .collect();
    Driven {
        name: STANDING.to_owned(),
        episode: Episode {
            start_fraction: 0.0,
            steps,
            status: Status::StepLimit,
            failure: None,
        },
    }
}

/// One behaviour's figures from its episode, its calls paid `rewards`.
fn score(driven: &Driven, rewards: &[f64], gamma: f64) -> BehaviourScore {
    let episode = &driven.episode;
    let metres: f64 = episode
        .steps
        .windows(2)
        .map(|w| w[0].car.pose.position_m.distance(w[1].car.pose.position_m))
        .sum();
    let total: f64 = rewards.iter().sum();
    let secs = rewards.len() as f64 * STEP_SECS;
    let discounted = crate::sim::discounted_returns(rewards, gamma)
        .first()
        .copied()
        .unwrap_or(0.0);
    let per = |x: f64| if x > 0.0 { total / x } else { 0.0 };
    let lap_time_s = episode.lap_time_secs();
    BehaviourScore {
        name: driven.name.clone(),
        total,
        return_per_s: per(secs),
        return_per_m: per(metres),
        discounted_return: discounted,
        steps: episode.steps.len(),
        lapped: lap_time_s.is_some(),
        lap_time_s,
        status: episode.status,
    }
}

/// The ranking, the warnings and τ of the scored battery.
fn verdict(behaviours: Vec<BehaviourScore>, compare_mps: f64, crawl_mps: f64) -> Audit {
    let mut order: Vec<&BehaviourScore> = behaviours.iter().collect();
    order.sort_by(|a, b| b.discounted_return.total_cmp(&a.discounted_return));
    let ranking: Vec<String> = order.iter().map(|b| b.name.clone()).collect();
    let find = |name: &str| behaviours.iter().find(|b| b.name == name);
    let mut warnings = Vec::new();
    let fast = find(FAST_LAP).filter(|b| b.lapped);
    if let Some(top) = order.first() {
        let slow = top.name == CRAWL || top.name == STANDING;
        if slow {
            let against = fast.map_or(String::new(), |fast| {
                format!(
                    " {} the fast lap",
                    ratio_words(top.discounted_return, fast.discounted_return)
                )
            });
            warnings.push(format!(
                "pays the {} most{against}: expect a slow car",
                if top.name == CRAWL {
                    "crawl"
                } else {
                    "car standing still"
                }
            ));
        }
    }
    // The centre line at the compare speed: the crawl when that is the least speed.
    let centre = find(&centre_name(compare_mps))
        .or_else(|| (compare_mps <= crawl_mps).then(|| find(CRAWL)).flatten());
    if let Some(centre) = centre {
        for weave in behaviours.iter().filter(|b| b.name.starts_with("weaving")) {
            if centre.total > 0.0 && weave.total > centre.total * 1.05 {
                warnings.push(format!(
                    "{} pays {:.0} % more than the centre line at the same speed",
                    weave.name,
                    (weave.total / centre.total - 1.0) * 100.0
                ));
            }
        }
        for off in behaviours
            .iter()
            .filter(|b| b.name.starts_with("off track"))
        {
            if centre.lapped && off.discounted_return > centre.discounted_return {
                warnings.push(format!(
                    "running {} pays more than finishing the lap on the centre line",
                    off.name.trim_start_matches("off track ")
                ));
            }
        }
    }
    // (When standing still ranks first, the slow-car warning above has said it.)
    if let (Some(still), Some(fast)) = (find(STANDING), fast)
        && order.first().is_some_and(|top| top.name != STANDING)
        && still.discounted_return > 0.0
        && still.discounted_return > fast.discounted_return
    {
        warnings.push(format!(
            "standing still pays {} the fast lap",
            ratio_words(still.discounted_return, fast.discounted_return)
        ));
    }
    let laps: Vec<(f64, f64)> = behaviours
        .iter()
        .filter_map(|b| b.lap_time_s.map(|t| (t, b.discounted_return)))
        .collect();
    let fast_lap_tau = kendall_tau(&laps);
    Audit {
        behaviours,
        ranking,
        warnings,
        fast_lap_tau,
    }
}

/// "2.3×" or "a share of" in words, for a warning.
fn ratio_words(a: f64, b: f64) -> String {
    if b > 0.0 && a > 0.0 {
        format!("{:.1}×", a / b)
    } else {
        "more than".to_owned()
    }
}

/// Kendall's τ-b of the pairs (ties counted out of both sides); `None` for fewer than two
/// pairs or no untied pair.
///
/// ```
/// use reward_studio::analysis::audit::kendall_tau;
/// assert_eq!(kendall_tau(&[(1.0, 3.0), (2.0, 2.0), (3.0, 1.0)]), Some(-1.0));
/// assert_eq!(kendall_tau(&[(1.0, 1.0), (2.0, 2.0)]), Some(1.0));
/// assert_eq!(kendall_tau(&[(1.0, 1.0)]), None);
/// ```
pub fn kendall_tau(pairs: &[(f64, f64)]) -> Option<f64> {
    let (mut concordant, mut discordant, mut tied_x, mut tied_y) = (0.0_f64, 0.0, 0.0, 0.0);
    for (i, a) in pairs.iter().enumerate() {
        for b in &pairs[i + 1..] {
            let dx = (a.0 - b.0).signum() * f64::from(a.0 != b.0);
            let dy = (a.1 - b.1).signum() * f64::from(a.1 != b.1);
            match (dx == 0.0, dy == 0.0) {
                (true, true) => {}
                (true, false) => tied_x += 1.0,
                (false, true) => tied_y += 1.0,
                (false, false) if dx == dy => concordant += 1.0,
                _ => discordant += 1.0,
            }
        }
    }
    let denominator =
        ((concordant + discordant + tied_x) * (concordant + discordant + tied_y)).sqrt();
    (pairs.len() >= 2 && denominator > 0.0).then(|| (concordant - discordant) / denominator)
}

/// The centre line moved `offset(s)` metres to its left (negative: right) at each point, `s`
/// the point's arc length.
fn offset_line(track: &Track, offset: impl Fn(f64) -> f64) -> Polyline {
    let centre = track.centre_line();
    let points = centre.points_m();
    let arc = centre.arc_length_table_m();
    let n = points.len();
    let moved = (0..n)
        .map(|i| {
            let prev = points[if i == 0 { n.saturating_sub(2) } else { i - 1 }];
            let next = points[if i + 1 >= n { 1.min(n - 1) } else { i + 1 }];
            let tangent = (next - prev).try_normalize().unwrap_or(DVec2::X);
            points[i] + tangent.perp() * offset(arc[i])
        })
        .collect();
    Polyline::new(moved)
}

/// Pure pursuit until the progress reaches `at_pct`, then full lock to the right until the
/// car leaves the road.
struct RunOff {
    driver: PurePursuit,
    at_pct: f64,
}

impl Driver for RunOff {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        if view.builder.prev_progress() >= self.at_pct {
            return view.action_space.nearest(Action {
                steering_angle_deg: -30.0,
                speed_mps: view.action_space.max_speed_mps(),
            });
        }
        self.driver.act(view)
    }
}
