//! [`Recorded`]: a list of actions played back, one per step.

use crate::deepracer::action_space::Action;
use crate::sim::{Driver, DriverView};

/// Plays back a list of actions, one per step, from the first (cycling when it runs out): a
/// recorded episode driven again, e.g. under another car model or for benchmarks.
#[derive(Clone, Debug)]
pub struct Recorded {
    pub actions: Vec<Action>,
    next: usize,
}

impl Recorded {
    pub fn new(actions: Vec<Action>) -> Self {
        Self { actions, next: 0 }
    }
}

impl Driver for Recorded {
    fn act(&mut self, _: &DriverView<'_>) -> Action {
        let action = self
            .actions
            .get(self.next % self.actions.len().max(1))
            .copied()
            .unwrap_or(Action {
                steering_angle_deg: 0.0,
                speed_mps: 0.0,
            });
        self.next += 1;
        action
    }
}
