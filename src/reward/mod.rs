//! The reward engine. So far: the paper's formulas as pure functions ([`formulas`]); the
//! composite, its per-call state and the design format follow (issue: reward engine).

pub mod formulas;
