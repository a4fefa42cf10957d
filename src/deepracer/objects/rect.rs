//! The logical rectangles of the crash test and the camera test (OBJECTS.md §3, §7.1): a box
//! is 0.5 m along its lane × 0.4 m across, a car 0.32352 m along × 0.1961 m across, each
//! centred on its pose (a car's on base_link, 0.14 m behind the front point of `params`).

use glam::DVec2;

use crate::deepracer::params::FRONT_POINT_OFFSET_M;
use crate::util::math;

/// A box's rectangle: (length along, width across), metres (`ObstacleDimensions` (0.4, 0.5)
/// read as width across, length along).
pub const BOX_LENGTH_WIDTH_M: (f64, f64) = (0.5, 0.4);

/// A car's rectangle, the racecar's and a bot's: (length along, width across), metres.
pub const CAR_LENGTH_WIDTH_M: (f64, f64) = (0.32352, 0.1961);

/// A rectangle centred on `centre_m`, its length along `yaw_rad`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub centre_m: DVec2,
    pub yaw_rad: f64,
    pub half_length_m: f64,
    pub half_width_m: f64,
}

impl Rect {
    pub fn new(centre_m: DVec2, yaw_rad: f64, length_m: f64, width_m: f64) -> Self {
        Self {
            centre_m,
            yaw_rad,
            half_length_m: length_m / 2.0,
            half_width_m: width_m / 2.0,
        }
    }

    /// The racecar's rectangle, from the front point and heading that `params` report.
    pub fn of_car(front_m: DVec2, heading_rad: f64) -> Self {
        let (sin, cos) = math::sin_cos(heading_rad);
        let base_m = front_m - DVec2::new(cos, sin) * FRONT_POINT_OFFSET_M;
        let (length_m, width_m) = CAR_LENGTH_WIDTH_M;
        Self::new(base_m, heading_rad, length_m, width_m)
    }

    /// The four corners: (±L/2, ±W/2) rotated by the yaw, plus the centre (front left, front
    /// right, rear right, rear left).
    pub fn corners_m(&self) -> [DVec2; 4] {
        let (sin, cos) = math::sin_cos(self.yaw_rad);
        let along = DVec2::new(cos, sin);
        let across = DVec2::new(-sin, cos);
        let (l, w) = (self.half_length_m, self.half_width_m);
        [(l, w), (l, -w), (-l, -w), (-l, w)].map(|(a, c)| self.centre_m + along * a + across * c)
    }

    /// Whether `p` is strictly inside (a point on an edge is not: shapely's `contains`).
    pub fn strictly_contains(&self, p: DVec2) -> bool {
        let corners = self.corners_m();
        // Inside a convex polygon, strictly: on the same strict side of every edge.
        let side = |a: DVec2, b: DVec2| (b - a).perp_dot(p - a);
        let sides = [
            side(corners[0], corners[1]),
            side(corners[1], corners[2]),
            side(corners[2], corners[3]),
            side(corners[3], corners[0]),
        ];
        sides.iter().all(|s| *s < 0.0) || sides.iter().all(|s| *s > 0.0)
    }
}

/// The first object (in list order) whose rectangle strictly contains a corner of `car`: the
/// simulator's crash test (OBJECTS.md §7.1: corners only, one way, boundaries excluded).
pub fn first_hit(car: &Rect, objects: impl IntoIterator<Item = Rect>) -> Option<usize> {
    let corners = car.corners_m();
    objects
        .into_iter()
        .position(|object| corners.iter().any(|c| object.strictly_contains(*c)))
}
