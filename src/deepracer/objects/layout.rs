//! Where the obstacles go (OBJECTS.md §4.2–4.5): a fixed layout of `"frac,lane"` entries,
//! evenly spaced (the default), or random; and the spacing that shrinks at every reset.

use crate::util::rng::SplitMix64;

use super::lanes::Lane;

/// One entry of `OBJECT_POSITIONS`: a fraction of the centre line's length from waypoint 0,
/// and a lane.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FixedObstacle {
    pub fraction: f64,
    pub lane: Lane,
}

impl FixedObstacle {
    /// Parse an entry as the simulator does (OBJECTS.md §4.2 step 1): split on `,`, Python's
    /// `float` of the first part and `int` of the second (spaces around each allowed; "1.0"
    /// stops the job, and so it is an error here).
    ///
    /// ```
    /// use reward_studio::deepracer::objects::{FixedObstacle, Lane};
    /// assert_eq!(FixedObstacle::parse("0.15, 1").unwrap(), FixedObstacle { fraction: 0.15, lane: Lane::Inner });
    /// assert_eq!(FixedObstacle::parse("0.3,-1").unwrap().lane, Lane::Outer);
    /// assert_eq!(FixedObstacle::parse("0.3,2").unwrap().lane, Lane::Inner);
    /// assert!(FixedObstacle::parse("0.3,1.0").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Self, String> {
        let parts: Vec<&str> = text.split(',').collect();
        let [fraction, lane] = parts[..] else {
            return Err(format!(
                "{text:?} is not \"fraction,lane\" (two parts split by a comma)"
            ));
        };
        let fraction: f64 = fraction
            .trim()
            .parse()
            .map_err(|_| format!("{text:?}: {:?} is not a number", fraction.trim()))?;
        if !fraction.is_finite() {
            return Err(format!("{text:?}: the fraction must be finite"));
        }
        let lane: i64 = lane.trim().parse().map_err(|_| {
            format!(
                "{text:?}: the lane {:?} is not an integer (-1 the outer lane, 1 the inner)",
                lane.trim()
            )
        })?;
        Ok(Self {
            fraction,
            lane: Lane::from_code(lane),
        })
    }
}

/// The obstacles' spacing after `calls` layouts, in metres: `p·(L/100)^calls` (OBJECTS.md
/// §4.5: the simulator overwrites its percentage with metres at every reset, so from the
/// second call on the metres are read as a percentage again). `calls` ≥ 1.
///
/// ```
/// use reward_studio::deepracer::objects::layout::spacing_m;
/// // reinvent_base, the default 2 %: 0.354 m, then 0.0627 m.
/// assert!((spacing_m(2.0, 17.709, 1) - 0.354).abs() < 1e-3);
/// assert!((spacing_m(2.0, 17.709, 2) - 0.0627).abs() < 1e-4);
/// ```
pub fn spacing_m(percent: f64, length_m: f64, calls: u32) -> f64 {
    let mut spacing = percent;
    for _ in 0..calls.max(1) {
        spacing = spacing / 100.0 * length_m;
    }
    spacing
}

/// `numpy.linspace(start, stop, n)`: `start + i·step`, the last exactly `stop`.
pub fn linspace(start: f64, stop: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![start],
        _ => {
            let step = (stop - start) / (n - 1) as f64;
            let mut values: Vec<f64> = (0..n).map(|i| start + i as f64 * step).collect();
            values[n - 1] = stop;
            values
        }
    }
}

/// The evenly spaced layout (OBJECTS.md §4.3): `n` centre-line distances from `start_m` (the
/// spacing) to `L − 1`, on the inner, outer, inner… lanes.
pub fn even(n: usize, start_m: f64, length_m: f64) -> Vec<(f64, Lane)> {
    linspace(start_m, length_m - 1.0, n)
        .into_iter()
        .enumerate()
        .map(|(i, d)| (d, if i % 2 == 0 { Lane::Inner } else { Lane::Outer }))
        .collect()
}

/// The random layout (OBJECTS.md §4.4) drawn from `rng`: the even distances, perturbed one
/// by one in a shuffled order within their moved neighbours less `spacing_m`, so the order
/// along the track holds; then a lane per obstacle. The simulator draws from Python's unseeded
/// `random`, so its layouts cannot be reproduced; this one is the same algorithm from a seed.
pub fn random(n: usize, spacing_m: f64, length_m: f64, rng: &mut SplitMix64) -> Vec<(f64, Lane)> {
    let start_m = spacing_m;
    let mut distances = linspace(start_m, length_m - 1.0, n);
    let mut order: Vec<usize> = (0..n).collect();
    // Fisher–Yates, as `random.shuffle` does it (from the end).
    for i in (1..n).rev() {
        let j = (rng.next_f64() * (i + 1) as f64) as usize;
        order.swap(i, j.min(i));
    }
    for &i in &order {
        let lo = if i == 0 {
            start_m
        } else {
            distances[i - 1] + spacing_m
        };
        let hi = if i == n - 1 {
            length_m - 1.0
        } else {
            distances[i + 1] - spacing_m
        };
        if lo < hi {
            distances[i] = rng.uniform(lo, hi);
        }
    }
    distances
        .into_iter()
        .map(|d| {
            let outer = rng.next_f64() < 0.5;
            (d, if outer { Lane::Outer } else { Lane::Inner })
        })
        .collect()
}
