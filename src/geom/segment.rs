//! Small pure 2-D helpers on `f64` points (`glam::DVec2`), shared by the track code.
//!
//! Points and vectors are both `DVec2`; names say which is which (`_point`, `_vec`, `_dir`).

use glam::DVec2;

/// Twice the signed area of a closed ring (shoelace formula): positive for counter-clockwise.
///
/// A repeated closing point is harmless (its term is zero).
///
/// ```
/// use glam::DVec2;
/// let square = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0)];
/// assert_eq!(reward_studio::geom::segment::signed_area_m2(&square), 1.0);
/// ```
pub fn signed_area_m2(ring: &[DVec2]) -> f64 {
    if ring.len() < 3 {
        return 0.0;
    }
    let mut twice = 0.0;
    for i in 0..ring.len() {
        let a = ring[i];
        let b = ring[(i + 1) % ring.len()];
        twice += a.perp_dot(b);
    }
    twice / 2.0
}

/// Whether the closed segments `a0–a1` and `b0–b1` share a point (touching counts).
///
/// Zero-length segments are treated as points.
///
/// ```
/// use glam::DVec2;
/// use reward_studio::geom::segment::segments_intersect;
/// let d = |x, y| DVec2::new(x, y);
/// assert!(segments_intersect(d(0.0, 0.0), d(2.0, 2.0), d(0.0, 2.0), d(2.0, 0.0)));
/// assert!(!segments_intersect(d(0.0, 0.0), d(1.0, 0.0), d(0.0, 1.0), d(1.0, 1.0)));
/// ```
pub fn segments_intersect(a0: DVec2, a1: DVec2, b0: DVec2, b1: DVec2) -> bool {
    let o1 = orientation(a0, a1, b0);
    let o2 = orientation(a0, a1, b1);
    let o3 = orientation(b0, b1, a0);
    let o4 = orientation(b0, b1, a1);
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on_segment(a0, a1, b0))
        || (o2 == 0.0 && on_segment(a0, a1, b1))
        || (o3 == 0.0 && on_segment(b0, b1, a0))
        || (o4 == 0.0 && on_segment(b0, b1, a1))
}

/// The crossing of a segment of `a` (`a[i]–a[i+1]`) with a segment of `b` that has the lowest
/// `(i, j)`, leaving out the pairs `skip` names and zero-length segments. A sweep over x: only
/// segments whose x ranges overlap are tested, so a track costs O(n·k) for k segments per
/// vertical strip, not O(n²).
///
/// ```
/// use glam::DVec2;
/// use reward_studio::geom::segment::first_crossing;
/// let d = DVec2::new;
/// let a = [d(0.0, 0.0), d(2.0, 2.0), d(4.0, 0.0)];
/// let b = [d(0.0, 2.0), d(2.0, 0.0), d(3.0, 3.0)];
/// assert_eq!(first_crossing(&a, &b, |_, _| false), Some((0, 0)));
/// assert_eq!(first_crossing(&a, &b, |i, j| (i, j) == (0, 0)), Some((1, 1)));
/// ```
pub fn first_crossing(
    a: &[DVec2],
    b: &[DVec2],
    skip: impl Fn(usize, usize) -> bool,
) -> Option<(usize, usize)> {
    // (x min, x max, index, from b) of every segment with a length, by x min.
    let mut events: Vec<(f64, f64, usize, bool)> = [(a, false), (b, true)]
        .iter()
        .flat_map(|(points, from_b)| {
            points
                .windows(2)
                .enumerate()
                .filter(|(_, w)| w[0] != w[1])
                .map(move |(i, w)| (w[0].x.min(w[1].x), w[0].x.max(w[1].x), i, *from_b))
        })
        .collect();
    events.sort_by(|p, q| p.0.total_cmp(&q.0));
    // The segments whose x range reaches the sweep line: (x max, index).
    let mut active_a: Vec<(f64, usize)> = Vec::new();
    let mut active_b: Vec<(f64, usize)> = Vec::new();
    let mut best: Option<(usize, usize)> = None;
    for (x_min, x_max, index, from_b) in events {
        active_a.retain(|(end, _)| *end >= x_min);
        active_b.retain(|(end, _)| *end >= x_min);
        let others = if from_b { &active_a } else { &active_b };
        for &(_, other) in others {
            let (i, j) = if from_b {
                (other, index)
            } else {
                (index, other)
            };
            if best.is_some_and(|found| found <= (i, j)) || skip(i, j) {
                continue;
            }
            let (p0, p1, q0, q1) = (a[i], a[i + 1], b[j], b[j + 1]);
            if p0.y.max(p1.y) < q0.y.min(q1.y) || q0.y.max(q1.y) < p0.y.min(p1.y) {
                continue;
            }
            if segments_intersect(p0, p1, q0, q1) {
                best = Some((i, j));
            }
        }
        if from_b {
            active_b.push((x_max, index));
        } else {
            active_a.push((x_max, index));
        }
    }
    best
}

/// Signed doubled area of the triangle `a, b, c` (> 0 when `c` is left of `a→b`).
fn orientation(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// For a point `p` collinear with `a–b`: does it lie within the segment's bounding box?
fn on_segment(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Signed curvature (1/m, + = turning left) of the circle through three points — the Menger
/// curvature `κ = 2·((b−a)×(c−b)) / (|b−a|·|c−b|·|c−a|)`.
///
/// `None` when two of the points coincide (no circle is defined); collinear distinct points give
/// `Some(0.0)`.
///
/// ```
/// use glam::DVec2;
/// use reward_studio::geom::segment::menger_curvature;
/// // Three points on a circle of radius 2 around the origin, counter-clockwise.
/// let on_circle = |deg: f64| DVec2::new(2.0 * deg.to_radians().cos(), 2.0 * deg.to_radians().sin());
/// let k = menger_curvature(on_circle(0.0), on_circle(30.0), on_circle(60.0)).unwrap();
/// assert!((k - 0.5).abs() < 1e-12);
/// assert_eq!(menger_curvature(DVec2::ZERO, DVec2::ZERO, DVec2::X), None);
/// ```
pub fn menger_curvature(a: DVec2, b: DVec2, c: DVec2) -> Option<f64> {
    let ab = b - a;
    let bc = c - b;
    let ac = c - a;
    let denominator = ab.length() * bc.length() * ac.length();
    if denominator == 0.0 {
        return None;
    }
    Some(2.0 * ab.perp_dot(bc) / denominator)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_finds_the_same_first_crossing_as_a_full_scan() {
        let mut rng = crate::util::rng::SplitMix64::new(11);
        let mut line = |n: usize| -> Vec<DVec2> {
            (0..n)
                .map(|_| DVec2::new(rng.uniform(0.0, 10.0), rng.uniform(0.0, 10.0)))
                .collect()
        };
        let skip = |i: usize, j: usize| (i + j).is_multiple_of(7);
        let mut found = 0;
        for _ in 0..200 {
            let (a, b) = (line(12), line(9));
            let mut scan = None;
            'outer: for i in 0..a.len() - 1 {
                for j in 0..b.len() - 1 {
                    if !skip(i, j) && segments_intersect(a[i], a[i + 1], b[j], b[j + 1]) {
                        scan = Some((i, j));
                        break 'outer;
                    }
                }
            }
            found += usize::from(scan.is_some());
            assert_eq!(first_crossing(&a, &b, skip), scan);
        }
        assert!(found > 150, "the random lines mostly cross ({found})");
    }

    #[test]
    fn clockwise_ring_has_negative_area() {
        let ring = [
            DVec2::new(0.0, 0.0),
            DVec2::new(0.0, 2.0),
            DVec2::new(3.0, 2.0),
            DVec2::new(3.0, 0.0),
            DVec2::new(0.0, 0.0),
        ];
        assert_eq!(signed_area_m2(&ring), -6.0);
    }

    #[test]
    fn touching_and_collinear_segments() {
        let d = DVec2::new;
        // T junction: the end of one segment lies on the other.
        assert!(segments_intersect(
            d(0.0, 0.0),
            d(2.0, 0.0),
            d(1.0, 0.0),
            d(1.0, 1.0)
        ));
        // Collinear, overlapping.
        assert!(segments_intersect(
            d(0.0, 0.0),
            d(2.0, 0.0),
            d(1.0, 0.0),
            d(3.0, 0.0)
        ));
        // Collinear, apart.
        assert!(!segments_intersect(
            d(0.0, 0.0),
            d(1.0, 0.0),
            d(2.0, 0.0),
            d(3.0, 0.0)
        ));
    }

    #[test]
    fn clockwise_turn_has_negative_curvature() {
        let k = menger_curvature(
            DVec2::new(0.0, 1.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, -1.0),
        )
        .unwrap();
        assert!((k + 1.0).abs() < 1e-12, "{k}");
    }
}
