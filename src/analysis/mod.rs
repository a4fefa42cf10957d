//! Reading episodes and designs for people: the lesson a design teaches (what the car learns
//! to do under it, [`lesson`]) and the paper's figures computed from the engine ([`figures`]).

pub mod figures;
pub mod lesson;
