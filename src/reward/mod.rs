//! The reward engine: the paper's formulas ([`formulas`]), the curvature a reward function can
//! compute from `params` ([`curvature`]), the design document ([`design`]), its evaluation with
//! per-call state ([`engine`]), the additive terms ([`term`]), the AWS samples ([`samples`])
//! and the built-in designs ([`presets`]).

pub mod curvature;
pub mod design;
pub mod engine;
pub mod formulas;
pub mod presets;
pub mod samples;
pub mod term;

pub use design::Design;
pub use engine::{Breakdown, RewardEngine};
pub use term::Term;
