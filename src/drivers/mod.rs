//! Drivers: what chooses the action at each step, each an implementation of the simulator's
//! [`Driver`](crate::sim::Driver) trait.
//!
//! - [`PurePursuit`]: steer at a point `lookahead_m` ahead on a line (the centre line unless a
//!   racing line is given), with a constant speed or a curvature-based speed plan, mapped onto
//!   the action space in use.
//! - [`Greedy`]: the action with the highest summed reward over the next few steps when held
//!   (`horizon_steps`) — it shows what the reward literally pays for.
//! - [`Recorded`]: a list of actions played back.
//! - [`racing_line`]: pure pursuit on the racing line at its speed profile, the reference lap
//!   a trained policy can be measured against.
//!
//! [`DriverSpec`] describes a driver by its settings and builds it (the app and the CLI both
//! go through it); [`EpisodeSource`] adds a policy and a replayed log, and runs the episode.
//!
//! Replaying a log is not a driver (the poses come from the log): see [`crate::sim::replay`].

mod greedy;
mod pure_pursuit;
pub mod racing_line;
mod recorded;
mod spec;

pub use greedy::Greedy;
pub use pure_pursuit::{PurePursuit, SpeedPlan, max_curvature_ahead};
pub use recorded::Recorded;
pub use spec::{DriverSpec, EpisodeSource, SpeedChoice};
