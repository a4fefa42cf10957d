//! Reading episodes and designs for people: what a reward pays for before training
//! ([`audit`]), the lesson a design teaches (what the car learns
//! to do under it, [`lesson`]), the paper's figures computed from the engine ([`figures`]) and
//! the comparison of two designs ([`comparison`]), a run's analysis ([`run`]) and an
//! experiment's statistics ([`experiment`]).

pub mod audit;
pub mod comparison;
pub mod experiment;
pub mod figures;
pub mod landscape;
pub mod lesson;
pub mod preview;
pub mod run;
