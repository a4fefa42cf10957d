//! Action spaces fitted to the commands a driver sends: N discrete actions by k-means (as
//! the community clusters a racing line's (steering, speed) pairs), or the continuous
//! ranges that hold them, and how well a space covers the commands.
//!
//! Every command weighs the same, so a space fitted to a lap spends its actions where the
//! lap spends its time; the top speed straight ahead and the tightest turn each way are kept
//! whatever the clustering does with them, since a lap cannot do without either.
//!
//! ```
//! use reward_studio::deepracer::action_fit::{coverage, discrete_fit};
//! use reward_studio::deepracer::action_space::Action;
//! let at = |steering_angle_deg, speed_mps| Action { steering_angle_deg, speed_mps };
//! // A lap of 90 straight steps at 3 m/s and 10 at 20° left, 1.5 m/s.
//! let mut commands = vec![at(0.0, 3.0); 90];
//! commands.extend(vec![at(20.0, 1.5); 10]);
//! let space = discrete_fit(&commands, 2).unwrap();
//! assert_eq!(coverage(&space, &commands).share(), 1.0);
//! ```

use std::fmt;

use crate::deepracer::action_space::{
    Action, ActionSpace, Interval, MAX_DISCRETE_ACTIONS, MIN_DISCRETE_ACTIONS,
};
use crate::deepracer::{MAX_SPEED_MPS, MAX_STEERING_DEG, MIN_SPEED_MPS};
use crate::util::rng::SplitMix64;

/// A command is covered when a space's nearest action is within this much steering…
pub const COVER_STEERING_DEG: f64 = 3.0;
/// …and this much speed of it.
pub const COVER_SPEED_MPS: f64 = 0.2;

/// The k-means++ seed: a fit is the same on every run and platform.
const FIT_SEED: u64 = 0x00ac_7105;
/// Lloyd's iterations at most (a lap's commands settle in far fewer).
const MAX_ITERATIONS: usize = 200;
/// The console's lowest continuous speed.
const CONTINUOUS_MIN_SPEED_MPS: f64 = 0.5;

/// How a space covers a list of commands: each command against the action the space's
/// [`ActionSpace::nearest`] gives for it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Coverage {
    pub commands: usize,
    /// Commands within [`COVER_STEERING_DEG`] and [`COVER_SPEED_MPS`] of their action.
    pub covered: usize,
    pub mean_steering_error_deg: f64,
    pub mean_speed_error_mps: f64,
    pub max_steering_error_deg: f64,
    pub max_speed_error_mps: f64,
}

impl Coverage {
    /// The share of commands covered (0 for none).
    pub fn share(&self) -> f64 {
        if self.commands == 0 {
            0.0
        } else {
            self.covered as f64 / self.commands as f64
        }
    }
}

/// How `space` covers `commands`.
pub fn coverage(space: &ActionSpace, commands: &[Action]) -> Coverage {
    let mut out = Coverage {
        commands: commands.len(),
        ..Coverage::default()
    };
    for command in commands {
        let action = space.nearest(*command);
        let steering_error_deg = (action.steering_angle_deg - command.steering_angle_deg).abs();
        let speed_error_mps = (action.speed_mps - command.speed_mps).abs();
        // (A hair of slack so that a tolerance written in decimals holds in binary.)
        if steering_error_deg <= COVER_STEERING_DEG + 1e-9
            && speed_error_mps <= COVER_SPEED_MPS + 1e-9
        {
            out.covered += 1;
        }
        out.mean_steering_error_deg += steering_error_deg;
        out.mean_speed_error_mps += speed_error_mps;
        out.max_steering_error_deg = out.max_steering_error_deg.max(steering_error_deg);
        out.max_speed_error_mps = out.max_speed_error_mps.max(speed_error_mps);
    }
    if out.commands > 0 {
        out.mean_steering_error_deg /= out.commands as f64;
        out.mean_speed_error_mps /= out.commands as f64;
    }
    out
}

/// How many of `commands` each discrete action of `space` is the nearest to (empty for a
/// continuous space).
pub fn usage(space: &ActionSpace, commands: &[Action]) -> Vec<usize> {
    let ActionSpace::Discrete { actions } = space else {
        return Vec::new();
    };
    let mut counts = vec![0; actions.len()];
    for i in commands.iter().filter_map(|c| space.nearest_index(*c)) {
        counts[i] += 1;
    }
    counts
}

/// Why no space was fitted.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// No finite command to fit.
    NoCommands,
    /// The console allows 2–30 discrete actions.
    ActionCount { count: usize },
    /// The commands hold fewer distinct actions than a discrete space needs.
    TooFewDistinct { distinct: usize },
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoCommands => write!(f, "there are no commands to fit an action space to"),
            Self::ActionCount { count } => write!(
                f,
                "a discrete action space has {MIN_DISCRETE_ACTIONS}–{MAX_DISCRETE_ACTIONS} \
                 actions, not {count}"
            ),
            Self::TooFewDistinct { distinct } => write!(
                f,
                "the commands hold {distinct} distinct action(s); a discrete space needs \
                 {MIN_DISCRETE_ACTIONS}"
            ),
        }
    }
}

impl std::error::Error for FitError {}

/// `count` discrete actions fitted to `commands`: the top speed straight ahead and the
/// tightest turn each way the commands take (a way turned by less than
/// [`COVER_STEERING_DEG`] is left to the straight), then k-means (k-means++ seeding from a
/// fixed seed, [`Action::scaled_distance2`]) for the rest, every command weighing the same.
/// Actions are rounded to 0.1° and 0.01 m/s and listed by steering, then speed; actions that
/// round to the same one are merged, so the space can hold fewer than `count`.
pub fn discrete_fit(commands: &[Action], count: usize) -> Result<ActionSpace, FitError> {
    if !(MIN_DISCRETE_ACTIONS..=MAX_DISCRETE_ACTIONS).contains(&count) {
        return Err(FitError::ActionCount { count });
    }
    let points = finite_clipped(commands);
    if points.is_empty() {
        return Err(FitError::NoCommands);
    }
    let anchors = anchors(&points, count);
    let centres = kmeans(&points, anchors, count);
    let mut actions: Vec<Action> = centres.into_iter().map(rounded).collect();
    actions.sort_by(|a, b| {
        a.steering_angle_deg
            .total_cmp(&b.steering_angle_deg)
            .then(a.speed_mps.total_cmp(&b.speed_mps))
    });
    actions.dedup();
    if actions.len() < MIN_DISCRETE_ACTIONS {
        return Err(FitError::TooFewDistinct {
            distinct: actions.len(),
        });
    }
    Ok(ActionSpace::Discrete { actions })
}

/// The continuous space holding `commands`: steering out to the next whole degree each way
/// (0 always inside, as the console requires), speed out to the next 0.1 m/s within the
/// console's 0.5–4 m/s.
pub fn continuous_fit(commands: &[Action]) -> Result<ActionSpace, FitError> {
    let points = finite_clipped(commands);
    let Some(first) = points.first() else {
        return Err(FitError::NoCommands);
    };
    let (mut steer_low, mut steer_high) = (first.steering_angle_deg, first.steering_angle_deg);
    let (mut speed_low, mut speed_high) = (first.speed_mps, first.speed_mps);
    for p in &points {
        steer_low = steer_low.min(p.steering_angle_deg);
        steer_high = steer_high.max(p.steering_angle_deg);
        speed_low = speed_low.min(p.speed_mps);
        speed_high = speed_high.max(p.speed_mps);
    }
    let steer_low = steer_low.floor().clamp(-MAX_STEERING_DEG, 0.0);
    let mut steer_high = steer_high.ceil().clamp(0.0, MAX_STEERING_DEG);
    if steer_low == steer_high {
        steer_high = 1.0;
    }
    // Tenths as integers, so that the bounds print as the tenths they are.
    let tenths = |x: f64| x / 10.0;
    let speed_low = tenths((speed_low * 10.0 - 1e-9).floor())
        .clamp(CONTINUOUS_MIN_SPEED_MPS, MAX_SPEED_MPS - 0.1);
    let speed_high =
        tenths((speed_high * 10.0 + 1e-9).ceil()).clamp(speed_low + 0.1, MAX_SPEED_MPS);
    Ok(ActionSpace::Continuous {
        speed_mps: Interval {
            low: speed_low,
            high: (speed_high * 10.0).round() / 10.0,
        },
        steering_angle_deg: Interval {
            low: steer_low,
            high: steer_high,
        },
    })
}

/// The finite commands, clipped to the console's limits.
fn finite_clipped(commands: &[Action]) -> Vec<Action> {
    commands
        .iter()
        .filter(|c| c.steering_angle_deg.is_finite() && c.speed_mps.is_finite())
        .map(|c| Action {
            steering_angle_deg: c
                .steering_angle_deg
                .clamp(-MAX_STEERING_DEG, MAX_STEERING_DEG),
            speed_mps: c.speed_mps.clamp(MIN_SPEED_MPS, MAX_SPEED_MPS),
        })
        .collect()
}

/// The actions a lap cannot do without, most needed first, at most `count`: the top speed
/// straight ahead, the tightest turn of the way turned harder, then of the other way.
fn anchors(points: &[Action], count: usize) -> Vec<Action> {
    let top_mps = points.iter().map(|p| p.speed_mps).fold(0.0, f64::max);
    let straight = Action {
        steering_angle_deg: 0.0,
        speed_mps: top_mps,
    };
    let by_steering =
        |a: &&Action, b: &&Action| a.steering_angle_deg.total_cmp(&b.steering_angle_deg);
    let leftmost = points.iter().max_by(by_steering).copied();
    let rightmost = points.iter().min_by(by_steering).copied();
    let mut turns: Vec<Action> = [leftmost, rightmost]
        .into_iter()
        .flatten()
        .filter(|a| a.steering_angle_deg.abs() > COVER_STEERING_DEG)
        .collect();
    turns.sort_by(|a, b| {
        b.steering_angle_deg
            .abs()
            .total_cmp(&a.steering_angle_deg.abs())
    });
    let mut out = vec![straight];
    out.extend(turns);
    out.truncate(count);
    out
}

/// Lloyd's k-means over `points` into `count` centres, the `fixed` ones held in place; the
/// others seeded by k-means++. Fewer centres when the points run out of distinct places.
fn kmeans(points: &[Action], fixed: Vec<Action>, count: usize) -> Vec<Action> {
    let held = fixed.len();
    let mut centres = fixed;
    let nearest = |centres: &[Action], p: Action| {
        centres
            .iter()
            .enumerate()
            .map(|(i, c)| (i, c.scaled_distance2(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::INFINITY))
    };
    // k-means++: each new centre drawn with probability proportional to the squared
    // distance to the centres so far.
    let mut rng = SplitMix64::new(FIT_SEED);
    while centres.len() < count {
        let d2: Vec<f64> = points.iter().map(|p| nearest(&centres, *p).1).collect();
        let total: f64 = d2.iter().sum();
        if total.is_nan() || total <= 0.0 {
            break;
        }
        let mut pick = rng.next_f64() * total;
        let mut chosen = points.len() - 1;
        for (i, d) in d2.iter().enumerate() {
            if pick < *d {
                chosen = i;
                break;
            }
            pick -= d;
        }
        centres.push(points[chosen]);
    }
    let mut assignment = vec![usize::MAX; points.len()];
    for _ in 0..MAX_ITERATIONS {
        let mut changed = false;
        for (slot, p) in assignment.iter_mut().zip(points) {
            let (i, _) = nearest(&centres, *p);
            if *slot != i {
                *slot = i;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        let mut sums = vec![(0.0, 0.0, 0usize); centres.len()];
        for (i, p) in assignment.iter().zip(points) {
            let sum = &mut sums[*i];
            sum.0 += p.steering_angle_deg;
            sum.1 += p.speed_mps;
            sum.2 += 1;
        }
        for (j, (steer, speed, n)) in sums.into_iter().enumerate().skip(held) {
            if n > 0 {
                centres[j] = Action {
                    steering_angle_deg: steer / n as f64,
                    speed_mps: speed / n as f64,
                };
            } else {
                // An empty cluster moves to the point worst served.
                let worst = points.iter().max_by(|a, b| {
                    nearest(&centres, **a)
                        .1
                        .total_cmp(&nearest(&centres, **b).1)
                });
                if let Some(worst) = worst {
                    centres[j] = *worst;
                }
            }
        }
    }
    centres
}

/// An action as a file lists it: steering to 0.1°, speed to 0.01 m/s, within the limits.
fn rounded(a: Action) -> Action {
    Action {
        steering_angle_deg: ((a.steering_angle_deg * 10.0).round() / 10.0)
            .clamp(-MAX_STEERING_DEG, MAX_STEERING_DEG),
        speed_mps: ((a.speed_mps * 100.0).round() / 100.0).clamp(MIN_SPEED_MPS, MAX_SPEED_MPS),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(steering_angle_deg: f64, speed_mps: f64) -> Action {
        Action {
            steering_angle_deg,
            speed_mps,
        }
    }

    fn continuous((slow, fast): (f64, f64), (right, left): (f64, f64)) -> ActionSpace {
        ActionSpace::Continuous {
            speed_mps: Interval {
                low: slow,
                high: fast,
            },
            steering_angle_deg: Interval {
                low: right,
                high: left,
            },
        }
    }

    fn actions(space: &ActionSpace) -> Vec<(f64, f64)> {
        let ActionSpace::Discrete { actions } = space else {
            panic!("not discrete: {space:?}");
        };
        actions
            .iter()
            .map(|a| (a.steering_angle_deg, a.speed_mps))
            .collect()
    }

    #[test]
    fn three_blobs_fall_into_three_actions_at_their_means() {
        // Straight at 3.0 and 3.2 m/s; left 10° and 12° at 2 m/s; right −20° at 1.5 and 1.7.
        let mut commands = Vec::new();
        for _ in 0..10 {
            commands.extend([at(0.0, 3.0), at(0.0, 3.2)]);
            commands.extend([at(10.0, 2.0), at(12.0, 2.0)]);
            commands.extend([at(-20.0, 1.5), at(-20.0, 1.7)]);
        }
        // Three actions are the anchors alone: (0°, 3.2) the top straight, −20° at 1.5 m/s
        // (the first of the tightest), 12° at 2 m/s. With six, the three free ones go to the
        // blobs' other halves.
        let three = discrete_fit(&commands, 3).unwrap();
        assert_eq!(actions(&three), vec![(-20.0, 1.5), (0.0, 3.2), (12.0, 2.0)]);
        assert_eq!(usage(&three, &commands), vec![20, 20, 20]);
        let c = coverage(&three, &commands);
        // 3.0 is 0.2 from 3.2 (covered); 10° is 2° from 12° (covered); 1.7 is 0.2 from 1.5.
        assert_eq!(c.covered, c.commands);
        assert!((c.max_steering_error_deg - 2.0).abs() < 1e-12);
        let six = discrete_fit(&commands, 6).unwrap();
        assert_eq!(
            actions(&six),
            vec![
                (-20.0, 1.5),
                (-20.0, 1.7),
                (0.0, 3.0),
                (0.0, 3.2),
                (10.0, 2.0),
                (12.0, 2.0)
            ]
        );
        assert_eq!(coverage(&six, &commands).mean_steering_error_deg, 0.0);
    }

    #[test]
    fn the_free_centres_settle_at_the_mean_of_their_commands() {
        // Anchors: straight at 4 m/s and the left turn at 25°. The free centre gets the
        // three commands near 5° and settles at their mean, (5°, 2 m/s).
        let commands = [
            at(0.0, 4.0),
            at(25.0, 1.0),
            at(4.0, 1.9),
            at(5.0, 2.0),
            at(6.0, 2.1),
        ];
        let space = discrete_fit(&commands, 3).unwrap();
        assert_eq!(actions(&space), vec![(0.0, 4.0), (5.0, 2.0), (25.0, 1.0)]);
    }

    #[test]
    fn a_fit_is_the_same_every_time_and_keeps_the_limits() {
        let mut rng = SplitMix64::new(3);
        let commands: Vec<Action> = (0..500)
            .map(|_| at(rng.uniform(-40.0, 40.0), rng.uniform(0.0, 5.0)))
            .collect();
        let a = discrete_fit(&commands, 12).unwrap();
        assert_eq!(a, discrete_fit(&commands, 12).unwrap());
        assert_eq!(a.validate(), Ok(()));
        assert_eq!(actions(&a).len(), 12);
        assert_eq!(continuous_fit(&commands).unwrap().validate(), Ok(()));
    }

    #[test]
    fn the_continuous_fit_rounds_out_and_keeps_the_console_limits() {
        let commands = [at(-3.2, 0.73), at(17.1, 2.31), at(0.0, 1.0)];
        assert_eq!(
            continuous_fit(&commands).unwrap(),
            continuous((0.7, 2.4), (-4.0, 18.0))
        );
        // Slower than the console's continuous floor: 0.5; all left: 0 stays inside.
        let left = [at(2.0, 0.2), at(9.5, 0.25)];
        let space = continuous_fit(&left).unwrap();
        assert_eq!(space, continuous((0.5, 0.6), (0.0, 10.0)));
        assert_eq!(space.validate(), Ok(()));
        // The slow commands are outside it; coverage says so.
        assert_eq!(coverage(&space, &left).covered, 0);
    }

    #[test]
    fn degenerate_inputs_are_errors_not_panics() {
        assert_eq!(discrete_fit(&[], 5), Err(FitError::NoCommands));
        assert_eq!(
            discrete_fit(&[at(f64::NAN, 1.0)], 5),
            Err(FitError::NoCommands)
        );
        assert_eq!(
            discrete_fit(&[at(0.0, 1.0)], 31),
            Err(FitError::ActionCount { count: 31 })
        );
        assert_eq!(
            discrete_fit(&[at(0.0, 1.0); 4], 5),
            Err(FitError::TooFewDistinct { distinct: 1 })
        );
        assert_eq!(continuous_fit(&[]), Err(FitError::NoCommands));
        assert_eq!(coverage(&ActionSpace::default(), &[]).share(), 0.0);
    }
}
