//! The reward engine: the paper's formulas ([`formulas`]), the curvature a reward function can
//! compute from `params` ([`curvature`]), the design document ([`design`]), its evaluation with
//! per-call state ([`engine`]), the racing line as the line terms see it ([`line`]), the objects as the object terms
//! see them ([`objects`]), the
//! additive terms ([`term`]), the AWS samples ([`samples`]), the built-in designs
//! ([`presets`]), what answers the calls of a run — a design or a Python module —
//! ([`function`]), the same in batches for a reward that answers later ([`host`]) and which of
//! the two the user chose ([`source`]).

pub mod curvature;
pub mod design;
pub mod engine;
pub mod formulas;
pub mod function;
pub mod host;
pub mod line;
pub mod objects;
pub mod presets;
pub mod samples;
pub mod source;
pub mod term;

pub use design::Design;
pub use engine::{Breakdown, RewardEngine};
pub use function::{DesignOnTrack, FailureKind, RewardFailure, RewardFunction, RewardProgram};
pub use source::{CodeOrigin, PythonSource, RewardSource};
pub use term::Term;
