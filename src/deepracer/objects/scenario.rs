//! An object-avoidance scenario's obstacles as the simulator's keys describe them
//! (OBJECTS.md §2.1): how many, their layout, the minimum gap, and a seed for random layouts.

use serde::{Deserialize, Serialize};

use crate::track::Track;
use crate::util::rng::SplitMix64;

use super::keys::{Scene, boxes};
use super::lanes::Lane;
use super::layout::{self, FixedObstacle};

/// Where the obstacles go.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ObstacleLayout {
    /// `OBJECT_POSITIONS`: the entries in their order (the count is their number).
    Fixed { positions: Vec<FixedObstacle> },
    /// Neither positions nor `RANDOMIZE_OBSTACLE_LOCATIONS`: evenly spaced, alternating lanes
    /// from the inner one.
    Even,
    /// `RANDOMIZE_OBSTACLE_LOCATIONS`: a new layout every episode.
    Random,
}

/// The obstacles of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Obstacles {
    /// `NUMBER_OF_OBSTACLES` (a fixed layout counts its entries instead).
    pub count: usize,
    pub layout: ObstacleLayout,
    /// `MIN_DISTANCE_BETWEEN_OBSTACLES`: per cent of the centre line's length (not metres),
    /// the first box's distance in the even layout and the least gap of the random one.
    pub min_gap_pct: f64,
    /// The simulator's bug (OBJECTS.md §4.5): the gap is rescaled at every reset, so it shrinks
    /// episode by episode on every track shorter than 100 m. Episode `i` is laid out after
    /// `i + 1` rescalings, the fewest the simulator makes (it makes at least two before the
    /// first episode and about one per episode after). Off: every episode uses the first
    /// call's gap.
    pub shrinking_gap: bool,
    /// Seeds the random layouts: episode `i` draws from the seed and `i`, so a run repeats
    /// (the simulator's own generator is unseeded: its layouts cannot be repeated).
    pub seed: u64,
}

impl Default for Obstacles {
    /// DeepRacer-on-AWS's default for a new model: three boxes at 0.15 inside, 0.30 outside
    /// and 0.45 inside.
    fn default() -> Self {
        Self {
            count: 3,
            layout: ObstacleLayout::Fixed {
                positions: [
                    (0.15, Lane::Inner),
                    (0.30, Lane::Outer),
                    (0.45, Lane::Inner),
                ]
                .map(|(fraction, lane)| FixedObstacle { fraction, lane })
                .to_vec(),
            },
            min_gap_pct: 2.0,
            shrinking_gap: true,
            seed: 0,
        }
    }
}

impl Obstacles {
    /// The obstacles' centre-line distances and lanes in episode `episode` of a run on a
    /// track `length_m` long, in list order.
    pub fn positions(&self, length_m: f64, episode: u64) -> Vec<(f64, Lane)> {
        let calls = if self.shrinking_gap {
            u32::try_from(episode.saturating_add(1)).unwrap_or(u32::MAX)
        } else {
            1
        };
        let gap_m = layout::spacing_m(self.min_gap_pct, length_m, calls);
        match &self.layout {
            ObstacleLayout::Fixed { positions } => positions
                .iter()
                .map(|p| (p.fraction * length_m, p.lane))
                .collect(),
            ObstacleLayout::Even => layout::even(self.count, gap_m, length_m),
            ObstacleLayout::Random => {
                let mut rng = SplitMix64::new(
                    self.seed ^ episode.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15),
                );
                layout::random(self.count, gap_m, length_m, &mut rng)
            }
        }
    }

    /// The boxes of episode `episode` on `track`.
    pub fn scene(&self, track: &Track, episode: u64) -> Scene {
        let positions = self.positions(track.length_m(), episode);
        Scene::new(track, boxes(track, &positions), None)
    }
}
