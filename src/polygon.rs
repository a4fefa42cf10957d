//! Point-in-polygon tests for the road (the outer border with the inner border as a hole), with
//! shapely's strict `contains`: a point on a boundary is not inside.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::polygon::RingWithHole;
//! let square = |r: f64| vec![DVec2::new(-r, -r), DVec2::new(r, -r), DVec2::new(r, r), DVec2::new(-r, r)];
//! let road = RingWithHole::new(square(2.0), square(1.0));
//! assert!(road.contains(DVec2::new(1.5, 0.0)));
//! assert!(!road.contains(DVec2::new(0.0, 0.0))); // in the hole
//! assert!(!road.contains(DVec2::new(2.0, 0.0))); // on the boundary
//! ```

use glam::DVec2;

/// A polygon shell with one hole. Rings may repeat their first point at the end.
#[derive(Clone, Debug, PartialEq)]
pub struct RingWithHole {
    shell: Vec<DVec2>,
    hole: Vec<DVec2>,
}

impl RingWithHole {
    pub fn new(shell: Vec<DVec2>, hole: Vec<DVec2>) -> Self {
        Self { shell, hole }
    }

    /// Strictly inside the shell and strictly outside the hole (boundaries excluded).
    pub fn contains(&self, p: DVec2) -> bool {
        ring_location(&self.shell, p) == Location::Inside
            && ring_location(&self.hole, p) == Location::Outside
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Location {
    Inside,
    Boundary,
    Outside,
}

/// Where `p` lies relative to a closed ring: crossing-number test, with exact on-segment
/// detection so that boundary points are reported as such.
fn ring_location(ring: &[DVec2], p: DVec2) -> Location {
    let n = ring.len();
    if n < 3 {
        return Location::Outside;
    }
    let mut inside = false;
    for i in 0..n {
        let a = ring[i];
        let b = ring[(i + 1) % n];
        if a == b {
            continue;
        }
        // On the segment?
        let cross = (b - a).perp_dot(p - a);
        if cross == 0.0
            && p.x >= a.x.min(b.x)
            && p.x <= a.x.max(b.x)
            && p.y >= a.y.min(b.y)
            && p.y <= a.y.max(b.y)
        {
            return Location::Boundary;
        }
        // Does the edge cross the horizontal ray to the right of p? (half-open in y)
        if (a.y > p.y) != (b.y > p.y) {
            let x_at = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x_at {
                inside = !inside;
            }
        }
    }
    if inside {
        Location::Inside
    } else {
        Location::Outside
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concave_ring() {
        // An L shape.
        let ring = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0, 1.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 2.0),
            DVec2::new(0.0, 2.0),
            DVec2::new(0.0, 0.0),
        ];
        assert_eq!(ring_location(&ring, DVec2::new(0.5, 1.5)), Location::Inside);
        assert_eq!(
            ring_location(&ring, DVec2::new(1.5, 1.5)),
            Location::Outside
        );
        assert_eq!(
            ring_location(&ring, DVec2::new(1.5, 1.0)),
            Location::Boundary
        );
        assert_eq!(
            ring_location(&ring, DVec2::new(0.0, 0.0)),
            Location::Boundary
        );
        // A ray through a vertex is counted once.
        assert_eq!(ring_location(&ring, DVec2::new(0.5, 1.0)), Location::Inside);
    }
}
