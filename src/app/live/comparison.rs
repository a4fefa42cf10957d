//! A's episodes while a design is pinned.

use crate::app::state::CompareMode;
use crate::sim::Episode;

/// A's episodes.
pub struct Comparison {
    /// B's trajectory scored by A (the trail's B − A colours use it in either mode).
    pub same: Episode,
    /// A's own run: driven only while that mode is chosen (a greedy run is costly).
    pub own: Option<Episode>,
}

impl Comparison {
    pub fn a(&self, mode: CompareMode) -> &Episode {
        match (mode, &self.own) {
            (CompareMode::OwnTrajectories, Some(own)) => own,
            _ => &self.same,
        }
    }
}
