//! The [`Driver`] trait: what chooses the action at each step, and the [`DriverView`] it
//! chooses from. The simulator owns it; the drivers (`crate::drivers`) and the policies
//! (`crate::policy`) implement it, so they depend on the simulator and never the reverse.

use crate::deepracer::action_space::{Action, ActionSpace};
use crate::deepracer::params::ParamsBuilder;
use crate::reward::RewardFunction;
use crate::sim::car::{CarModel, CarState};
use crate::track::Track;

/// What a driver may look at when it chooses the action of a step.
pub struct DriverView<'a> {
    pub track: &'a Track,
    pub model: &'a CarModel,
    pub action_space: &'a ActionSpace,
    /// The car as it will be read at this step.
    pub car: &'a CarState,
    /// The episode's params state before this step (clone it to look ahead).
    pub builder: &'a ParamsBuilder<'a>,
    /// The reward function's state before this step ([`RewardFunction::fork`] it to look
    /// ahead).
    pub reward: &'a dyn RewardFunction,
    /// This step's `steps` (1 on PREPARE).
    pub steps: f64,
    /// The action of the previous moving step.
    pub last_action: Option<Action>,
}

pub trait Driver {
    fn act(&mut self, view: &DriverView<'_>) -> Action;
}
