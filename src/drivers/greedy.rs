//! [`Greedy`]: the action the reward pays most for over a short look-ahead.

use glam::DVec2;

use crate::deepracer::STEP_SECS;
use crate::deepracer::action_space::Action;
use crate::sim::car::HeadingCache;
use crate::sim::{Driver, DriverView};

/// The action with the highest reward over the next `horizon_steps` calls when held (this call
/// included): what the reward literally pays for, a short look-ahead deep. Ties go to the
/// action closest to the previous steering, then to the earlier candidate. Continuous spaces
/// are searched on a grid. It sees the boxes and bot cars as the reward does (their keys in
/// `params`), and a crash into one ends the look-ahead.
#[derive(Clone, Debug)]
pub struct Greedy {
    pub steering_count: usize,
    pub speed_count: usize,
    pub horizon_steps: u32,
}

impl Default for Greedy {
    fn default() -> Self {
        Self {
            steering_count: 11,
            speed_count: 3,
            horizon_steps: 5,
        }
    }
}

impl Greedy {
    /// The summed reward of holding `action` from this step (a failed call scores −∞: the
    /// action would end the run).
    fn score(&self, view: &DriverView<'_>, action: Action) -> f64 {
        let Some(mut reward) = view.reward.fork() else {
            // A reward without a copyable state (Python) cannot be looked ahead with;
            // `DriverSpec::check` refuses the pair before a run starts.
            return 0.0;
        };
        let mut builder = view.builder.clone();
        let mut car = *view.car;
        let mut steps = view.steps;
        let mut total = 0.0;
        // One stepper for the horizon (CarModel::step would build one per step).
        let stepper = view.model.stepper(STEP_SECS);
        let mut heading = HeadingCache::default();
        for _ in 0..self.horizon_steps.max(1) {
            let mut params = builder.params(
                &car.pose,
                action.speed_mps,
                action.steering_angle_deg,
                steps,
                None,
            );
            // A box or bot car in the way ends the look-ahead, as a crash ends the episode:
            // the rewards beyond it are not paid. (The objects hold still over the look-ahead;
            // every contact counts, also a bot's from behind.)
            let crashed = steps >= 2.0
                && builder.scene().is_some_and(|scene| {
                    scene
                        .collided(DVec2::new(params.x, params.y), car.pose.yaw_rad)
                        .is_some()
                });
            params.is_crashed = crashed;
            if steps >= 2.0 {
                match reward.call(&params) {
                    Ok(breakdown) => total += breakdown.total,
                    Err(_) => return f64::NEG_INFINITY,
                }
                car = stepper.step_carrying(
                    &car,
                    action.speed_mps,
                    action.steering_angle_deg,
                    &mut heading,
                );
            }
            if params.is_offtrack || crashed {
                break;
            }
            steps += 1.0;
        }
        total
    }
}

impl Driver for Greedy {
    fn act(&mut self, view: &DriverView<'_>) -> Action {
        let previous_steering = view.last_action.map_or(0.0, |a| a.steering_angle_deg);
        let mut best: Option<(f64, f64, Action)> = None;
        for action in view
            .action_space
            .candidates(self.steering_count, self.speed_count)
        {
            let score = self.score(view, action);
            let change = (action.steering_angle_deg - previous_steering).abs();
            let better = match best {
                None => true,
                Some((best_score, best_change, _)) => {
                    score > best_score + 1e-12
                        || ((score - best_score).abs() <= 1e-12 && change < best_change)
                }
            };
            if better {
                best = Some((score, change, action));
            }
        }
        best.map_or(
            Action {
                steering_angle_deg: 0.0,
                speed_mps: 1.0,
            },
            |(_, _, a)| a,
        )
    }
}
