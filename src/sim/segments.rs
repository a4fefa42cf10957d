//! Smoothness split by segment: each called step of an episode is on a curve when the centre
//! line's curvature at the car — κ at waypoint `closest_waypoints[1]` with the design's window,
//! what the reward itself reads — is at least a threshold, else on a straight. The step's
//! steering change (from the previous call's command), its steering rate and its distance
//! from the centre line count to that segment.
//!
//! ```
//! use reward_studio::sim::segments::{SegmentSplit, Smoothness};
//! use reward_studio::track::catalog;
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let split = SegmentSplit::new(&track, 2, 0.5);
//! // re:Invent 2018's centre line is on curves (κ ≥ 0.5 /m) for part of its waypoints.
//! let share = split.curve_waypoint_share();
//! assert!(share > 0.2 && share < 0.8, "{share}");
//! assert_eq!(Smoothness::default().mean_abs_steering_change_deg(), None);
//! ```

use serde::{Deserialize, Serialize};

use crate::deepracer::STEP_SECS;
use crate::reward::curvature::curvature_at_waypoint;
use crate::sim::{Episode, TraceStep};
use crate::track::Track;

/// Which waypoints are on curves: κ (1/m) per waypoint and the threshold.
#[derive(Clone, Debug)]
pub struct SegmentSplit {
    curvature_per_m: Vec<f64>,
    /// κ is read through this many waypoints each side.
    pub window: u32,
    pub threshold_per_m: f64,
}

impl SegmentSplit {
    /// κ at every waypoint of `track` through `window` waypoints each side; `threshold_per_m`
    /// and above is a curve.
    pub fn new(track: &Track, window: u32, threshold_per_m: f64) -> Self {
        let waypoints = track.waypoints_m();
        Self {
            curvature_per_m: (0..waypoints.len())
                .map(|i| curvature_at_waypoint(waypoints, i, window as usize))
                .collect(),
            window,
            threshold_per_m,
        }
    }

    /// Whether the step's car is on a curve (by its next waypoint, as the reward reads κ).
    pub fn is_curve(&self, step: &TraceStep) -> bool {
        self.curvature_per_m
            .get(step.params.closest_waypoints[1])
            .is_some_and(|&k| k >= self.threshold_per_m)
    }

    /// The share of the track's waypoints on curves.
    pub fn curve_waypoint_share(&self) -> f64 {
        if self.curvature_per_m.is_empty() {
            return 0.0;
        }
        let curves = self
            .curvature_per_m
            .iter()
            .filter(|&&k| k >= self.threshold_per_m)
            .count();
        curves as f64 / self.curvature_per_m.len() as f64
    }

    /// Add every called step of `episode` to `curves` or `straights`.
    pub fn add_episode(&self, episode: &Episode, split: &mut SegmentSmoothness) {
        let mut previous_deg: Option<f64> = None;
        for step in episode.steps.iter().filter(|s| s.reward.is_some()) {
            let into = if self.is_curve(step) {
                &mut split.curves
            } else {
                &mut split.straights
            };
            let steering_deg = step.action.steering_angle_deg;
            into.add(
                previous_deg.map(|p| (steering_deg - p).abs()),
                step.params.distance_from_center,
            );
            previous_deg = Some(steering_deg);
        }
    }
}

/// Sums over steps from which the smoothness metrics follow; pooled over episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Smoothness {
    pub steps: usize,
    /// Steps with a previous call (the steering changes counted).
    pub changes: usize,
    pub abs_change_sum_deg: f64,
    pub change_sq_sum_deg2: f64,
    pub cross_track_sq_sum_m2: f64,
}

impl Smoothness {
    /// One step: its steering change from the previous call (none on the first call) and its
    /// distance from the centre line.
    pub fn add(&mut self, change_deg: Option<f64>, distance_from_center_m: f64) {
        self.steps += 1;
        if let Some(d) = change_deg {
            self.changes += 1;
            self.abs_change_sum_deg += d;
            self.change_sq_sum_deg2 += d * d;
        }
        self.cross_track_sq_sum_m2 += distance_from_center_m * distance_from_center_m;
    }

    /// Mean |Δ commanded steering| per call (degrees); `None` without a change.
    pub fn mean_abs_steering_change_deg(&self) -> Option<f64> {
        (self.changes > 0).then(|| self.abs_change_sum_deg / self.changes as f64)
    }

    /// RMS of the commanded steering rate (degrees per second); `None` without a change.
    pub fn steering_rate_rms_degps(&self) -> Option<f64> {
        (self.changes > 0)
            .then(|| (self.change_sq_sum_deg2 / self.changes as f64).sqrt() / STEP_SECS)
    }

    /// RMS distance of the front point from the centre line; `None` without a step.
    pub fn cross_track_rms_m(&self) -> Option<f64> {
        (self.steps > 0).then(|| (self.cross_track_sq_sum_m2 / self.steps as f64).sqrt())
    }
}

/// The smoothness of the steps on curves and on straights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SegmentSmoothness {
    pub curves: Smoothness,
    pub straights: Smoothness,
}

impl SegmentSmoothness {
    /// The share of the called steps driven on curves.
    pub fn curve_step_share(&self) -> f64 {
        let all = self.curves.steps + self.straights.steps;
        if all == 0 {
            0.0
        } else {
            self.curves.steps as f64 / all as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drivers::PurePursuit;
    use crate::sim::Simulator;

    #[test]
    fn smoothness_sums_give_the_means_by_hand() {
        let mut s = Smoothness::default();
        s.add(None, 0.1);
        s.add(Some(2.0), 0.0);
        s.add(Some(4.0), 0.2);
        assert_eq!(s.mean_abs_steering_change_deg(), Some(3.0));
        let rms = (10.0f64).sqrt() / STEP_SECS;
        assert!((s.steering_rate_rms_degps().unwrap() - rms).abs() < 1e-12);
        assert!((s.cross_track_rms_m().unwrap() - (0.05f64 / 3.0).sqrt()).abs() < 1e-15);
    }

    /// Split by segment, the steps and changes add up to the whole lap's, and every change is
    /// counted where the car is when it commands it.
    #[test]
    fn the_split_partitions_the_lap() {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let sim = Simulator::new(&track);
        let mut reward =
            crate::reward::RewardEngine::new(crate::reward::presets::preset("paper").unwrap());
        let episode = sim.run_episode(&mut PurePursuit::default(), &mut reward, 0.0);
        let split = SegmentSplit::new(&track, 2, 0.5);
        let mut by_segment = SegmentSmoothness::default();
        split.add_episode(&episode, &mut by_segment);
        let metrics = episode.metrics();
        let called = episode.steps.iter().filter(|s| s.reward.is_some()).count();
        assert_eq!(by_segment.curves.steps + by_segment.straights.steps, called);
        assert_eq!(
            by_segment.curves.changes + by_segment.straights.changes,
            called - 1
        );
        let all_changes =
            by_segment.curves.abs_change_sum_deg + by_segment.straights.abs_change_sum_deg;
        assert!(
            (all_changes / (called - 1) as f64 - metrics.mean_abs_steering_change_deg).abs()
                < 1e-12
        );
        let share = by_segment.curve_step_share();
        assert!(share > 0.1 && share < 0.9, "{share}");
        // Everything is a curve at threshold 0, nothing at a threshold above any κ.
        let mut all = SegmentSmoothness::default();
        SegmentSplit::new(&track, 2, 0.0).add_episode(&episode, &mut all);
        assert_eq!(all.straights.steps, 0);
        let mut none = SegmentSmoothness::default();
        SegmentSplit::new(&track, 2, 1e9).add_episode(&episode, &mut none);
        assert_eq!(none.curves.steps, 0);
    }
}
