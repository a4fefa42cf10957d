//! The two lanes objects sit on, and how a centre-line distance becomes a pose on one
//! (OBJECTS.md §4.1–4.2).

use glam::DVec2;

use crate::geom::polyline::{Polyline, bracketing};
use crate::track::Track;
use crate::util::math;

/// A lane: the inner one lies towards the border enclosing the smaller area (the left when
/// driving counter-clockwise, the right when clockwise).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Lane {
    Inner,
    Outer,
}

impl Lane {
    /// The simulator's lane code: -1 is the outer lane, any other integer the inner one
    /// (OBJECTS.md §2.5 item 2).
    pub fn from_code(code: i64) -> Self {
        if code == -1 { Self::Outer } else { Self::Inner }
    }

    /// The other lane.
    pub fn other(self) -> Self {
        match self {
            Self::Inner => Self::Outer,
            Self::Outer => Self::Inner,
        }
    }

    /// The code a layout writes for it (DeepRacer-on-AWS's: 1 inside, -1 outside).
    pub fn code(self) -> i64 {
        match self {
            Self::Inner => 1,
            Self::Outer => -1,
        }
    }
}

/// Where an object stands: its position and heading in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Pose {
    pub position_m: DVec2,
    pub yaw_rad: f64,
}

/// The lane lines of a track, in its driving direction: row by row the mean of the centre
/// line and a border (the same N rows as the track, its closing row included).
#[derive(Clone, Debug)]
pub struct Lanes {
    inner: Polyline,
    outer: Polyline,
    inner_fractions: Vec<f64>,
    outer_fractions: Vec<f64>,
}

impl Lanes {
    pub fn new(track: &Track) -> Self {
        let mean = |border: &[DVec2]| -> Polyline {
            Polyline::new(
                track
                    .waypoints_m()
                    .iter()
                    .zip(border)
                    .map(|(c, b)| (*c + *b) / 2.0)
                    .collect(),
            )
        };
        let inner = mean(track.inner_border_m());
        let outer = mean(track.outer_border_m());
        Self {
            inner_fractions: inner.vertex_fractions(),
            outer_fractions: outer.vertex_fractions(),
            inner,
            outer,
        }
    }

    pub fn line(&self, lane: Lane) -> &Polyline {
        match lane {
            Lane::Inner => &self.inner,
            Lane::Outer => &self.outer,
        }
    }

    /// The lane nearer to `p` (the inner one on a tie).
    pub fn nearest(&self, p: DVec2) -> Lane {
        let inner = self.inner.project(p).distance_m;
        let outer = self.outer.project(p).distance_m;
        if inner <= outer {
            Lane::Inner
        } else {
            Lane::Outer
        }
    }

    /// The pose of an object placed `distance_m` along the centre line from waypoint 0, in
    /// `lane` (OBJECTS.md §4.2 steps 2–4): the centre point there (shapely clamps past the
    /// end and counts a negative distance from it), snapped to the lane by projection, heading
    /// along the lane vertices that bracket it (a central difference; 0 where they coincide).
    ///
    /// ```
    /// use reward_studio::deepracer::objects::{Lane, Lanes};
    /// use reward_studio::track::catalog;
    /// let track = catalog::find("reinvent_base").unwrap().load().unwrap();
    /// // OBJECTS.md §4.3: the first evenly spaced box, 2 % of the lap in, on the inner lane.
    /// let pose = Lanes::new(&track).place(&track, 0.3542, Lane::Inner);
    /// assert!((pose.position_m.x - 3.4139).abs() < 1e-3 && (pose.position_m.y - 0.8739).abs() < 1e-3);
    /// ```
    pub fn place(&self, track: &Track, distance_m: f64, lane: Lane) -> Pose {
        let centre = track.centre_line();
        let distance_m = if distance_m < 0.0 {
            centre.length_m() + distance_m
        } else {
            distance_m
        };
        let on_centre = centre.interpolate(distance_m);
        let line = self.line(lane);
        let s_m = line.project(on_centre).s_m;
        let fractions = match lane {
            Lane::Inner => &self.inner_fractions,
            Lane::Outer => &self.outer_fractions,
        };
        let [prev, next] = bracketing(fractions, s_m / line.length_m());
        let (a, b) = (line.points_m()[prev], line.points_m()[next]);
        Pose {
            position_m: line.interpolate(s_m),
            yaw_rad: math::atan2(b.y - a.y, b.x - a.x),
        }
    }
}
