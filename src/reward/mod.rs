//! The reward engine. So far: the paper's formulas as pure functions ([`formulas`]) and the
//! curvature a reward function can compute from `params` ([`curvature`]); the composite, its
//! per-call state and the design format follow (issue: reward engine).

pub mod curvature;
pub mod formulas;
