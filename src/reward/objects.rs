//! What the object terms measure: the boxes and bot cars that `closest_objects` names (the
//! one behind the car and the one ahead, OBJECTS.md §6), read as the simulator defines the
//! keys — `objects_distance` is a position along the centre line, not a distance from the car.
//!
//! ```
//! use reward_studio::reward::design::ObjectClearanceTerm;
//! use reward_studio::reward::objects::{near, overlap};
//! let term = ObjectClearanceTerm::default(); // 1.5 m ahead, 0.5 m behind, 0.4 m across
//! assert_eq!(near(&term, 0.75), 0.5); // halfway through the look-ahead
//! assert_eq!(near(&term, -0.25), 1.0); // alongside
//! assert_eq!(near(&term, -0.75), 0.0); // passed
//! assert_eq!(overlap(&term, 0.1), 0.75);
//! ```

use serde::Serialize;

use crate::deepracer::params::Params;
use crate::reward::design::ObjectClearanceTerm;
use crate::reward::formulas::finite_or_zero;
use crate::util::math;

/// The objects bracketing the car, as the object terms see them (all 0 without objects).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ObjectMeasures {
    /// The gap along the centre line to the object that counts most (the next one when none
    /// is near): metres ahead of the front point, negative behind it.
    pub gap_m: f64,
    /// The lateral distance between the car and that object's offsets from the centre line.
    pub lateral_m: f64,
    /// The largest `near` of the two, whatever the lane (the steering relaxation's weight).
    pub near: f64,
    /// The largest `near · overlap`: minus the clearance term.
    pub risk: f64,
}

/// How near an object `gap_m` ahead counts: 1 alongside (−behind_m ≤ gap ≤ 0), falling
/// linearly to 0 at `ahead_m`, 0 beyond and once passed.
pub fn near(term: &ObjectClearanceTerm, gap_m: f64) -> f64 {
    if -term.behind_m <= gap_m && gap_m <= 0.0 {
        1.0
    } else if 0.0 < gap_m && gap_m < term.ahead_m {
        1.0 - gap_m / term.ahead_m
    } else {
        0.0
    }
}

/// How far an object `lateral_m` to the side is in the car's path: 1 in line, 0 from
/// `clear_m` on.
pub fn overlap(term: &ObjectClearanceTerm, lateral_m: f64) -> f64 {
    (1.0 - lateral_m / term.clear_m).max(0.0)
}

/// The measures of `params`' objects under `term`'s distances. Nothing is measured (all 0)
/// without objects or when the track's length is not positive; an index of `closest_objects`
/// outside the lists is skipped.
pub fn measure(term: &ObjectClearanceTerm, params: &Params) -> ObjectMeasures {
    let length_m = finite_or_zero(params.track_length);
    let mut measures = ObjectMeasures::default();
    if length_m <= 0.0 {
        return measures;
    }
    let projection_m = finite_or_zero(params.projection_distance);
    let car_m = signed(
        finite_or_zero(params.distance_from_center),
        params.is_left_of_center,
    );
    let count = params
        .objects_distance
        .len()
        .min(params.objects_distance_from_center.len())
        .min(params.objects_left_of_center.len());
    let [behind, ahead] = params.closest_objects;
    let candidates: &[usize] = if behind == ahead {
        &[ahead]
    } else {
        &[ahead, behind]
    };
    let mut first = true;
    for &i in candidates {
        if i >= count {
            continue;
        }
        let mut gap_m = math::rem_euclid(
            finite_or_zero(params.objects_distance[i]) - projection_m,
            length_m,
        );
        if gap_m > 0.5 * length_m {
            gap_m -= length_m;
        }
        let object_m = signed(
            finite_or_zero(params.objects_distance_from_center[i]),
            params.objects_left_of_center[i],
        );
        let lateral_m = (car_m - object_m).abs();
        let near = near(term, gap_m);
        let risk = near * overlap(term, lateral_m);
        if first || risk > measures.risk {
            measures.gap_m = gap_m;
            measures.lateral_m = lateral_m;
            measures.risk = risk;
        }
        measures.near = measures.near.max(near);
        first = false;
    }
    measures
}

/// An offset from the centre line, + on the left.
fn signed(distance_m: f64, left: bool) -> f64 {
    if left { distance_m } else { -distance_m }
}
