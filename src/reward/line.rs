//! The racing line as a reward function sees it ([`LineTable`]): the line's points and its
//! speed commands rounded to the digits the exported file carries, so that the engine and the
//! exported Python measure against the very same numbers; and where the car is against it
//! ([`LineTable::project`], [`LineTable::point_ahead`]).
//!
//! Every operation is spelled out in the float operations the Python repeats (no `hypot`: it
//! rounds differently in CPython and libm), so the two agree far inside 1e-9.
//!
//! ```
//! use glam::DVec2;
//! use reward_studio::reward::line::LineTable;
//! // A 2 m × 1 m rectangle driven anticlockwise at 1 m/s on the long sides, 0.5 m/s on the short.
//! let line = LineTable::new(
//!     vec![[0.0, 0.0, 1.0], [2.0, 0.0, 0.5], [2.0, 1.0, 1.0], [0.0, 1.0, 0.5]],
//!     12.0,
//! ).unwrap();
//! let at = line.project(1.0, -0.25);
//! assert_eq!((at.index, at.distance_m, at.along_m), (0, 0.25, 1.0));
//! assert_eq!(at.speed_mps, 0.75); // halfway from 1 to 0.5
//! assert_eq!(line.point_ahead(&at, 1.5), DVec2::new(2.0, 0.5));
//! assert_eq!(line.length_m(), 6.0);
//! ```

use glam::DVec2;

use crate::raceline::file::RacelineFile;
use crate::raceline::{self, CarLimits, LineSettings, RacelineError, RacingLine, SpeedProfile};
use crate::reward::design::LineSection;
use crate::track::Track;

/// Digits after the point of the exported coordinates (millimetres).
pub const POINT_DECIMALS: i32 = 3;
/// Digits of the exported speed commands (cm/s).
pub const SPEED_DECIMALS: i32 = 2;
/// Digits of the exported lap time (centiseconds).
pub const LAP_DECIMALS: i32 = 2;

/// `x` rounded to `decimals` digits after the point: the double nearest the decimal number the
/// file prints, which Python reads back as the same double.
pub fn rounded(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (x * scale).round() / scale;
    if r == 0.0 { 0.0 } else { r }
}

/// A closed racing line with a speed command per point: what the line terms measure against.
#[derive(Clone, Debug, PartialEq)]
pub struct LineTable {
    /// `[x_m, y_m, speed_cmd_mps]` per point, in driving order, without a closing copy.
    rows: Vec<[f64; 3]>,
    /// Arc length from the first point to each point, and the whole loop last (`rows.len() + 1`
    /// values).
    along_m: Vec<f64>,
    /// The line's estimated lap from a standing start at its commands, seconds.
    lap_from_rest_secs: f64,
}

/// Where a point is against the line: the nearest point of the nearest segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineProjection {
    /// The segment from row `index` to the next (the last closes the loop); ties go to the
    /// first.
    pub index: usize,
    /// How far along that segment, 0 … 1.
    pub t: f64,
    pub distance_m: f64,
    /// Arc length from the line's first point to the projection.
    pub along_m: f64,
    /// The speed command there, interpolated between the segment's ends.
    pub speed_mps: f64,
}

impl LineTable {
    /// A table of at least three rows of finite numbers and a finite positive lap time; the
    /// rows as given ([`LineTable::of_line`] and [`LineTable::of_file`] round them).
    pub fn new(rows: Vec<[f64; 3]>, lap_from_rest_secs: f64) -> Option<Self> {
        let finite = rows.iter().flatten().all(|v| v.is_finite());
        if rows.len() < 3
            || !finite
            || !(lap_from_rest_secs.is_finite() && lap_from_rest_secs > 0.0)
        {
            return None;
        }
        let n = rows.len();
        let mut along_m = Vec::with_capacity(n + 1);
        let mut s = 0.0;
        along_m.push(s);
        for i in 0..n {
            let (a, b) = (rows[i], rows[(i + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            s += (dx * dx + dy * dy).sqrt();
            along_m.push(s);
        }
        (s > 0.0).then_some(Self {
            rows,
            along_m,
            lap_from_rest_secs,
        })
    }

    /// The table of a computed line, its speeds cornering at `grip_share` of the grip
    /// ([`RacingLine::profile_at_grip`]): its points in millimetres, the commands that hold
    /// the profile under `limits` in cm/s, its lap from rest in centiseconds.
    pub fn of_line(line: &RacingLine, limits: &CarLimits, grip_share: f64) -> Option<Self> {
        let profile = line.profile_at_grip(limits, grip_share);
        let commands = profile
            .speed_mps
            .iter()
            .map(|v| limits.command_for_speed_mps(*v));
        Self::rounded(&line.points_m, commands, profile.lap_from_rest_secs)
    }

    /// The table of `points` with a speed command each, everything rounded to the digits the
    /// export prints.
    fn rounded(
        points: &[DVec2],
        commands: impl Iterator<Item = f64>,
        lap_from_rest_secs: f64,
    ) -> Option<Self> {
        let rows = points
            .iter()
            .zip(commands)
            .map(|(p, v)| {
                [
                    rounded(p.x, POINT_DECIMALS),
                    rounded(p.y, POINT_DECIMALS),
                    rounded(v, SPEED_DECIMALS),
                ]
            })
            .collect();
        Self::new(rows, rounded(lap_from_rest_secs, LAP_DECIMALS))
    }

    /// The line of `track` the design's `line` section asks for: found under `limits`, its
    /// speeds cornering at the section's share of the grip.
    pub fn for_track(
        track: &Track,
        section: &LineSection,
        limits: &CarLimits,
    ) -> Result<Self, RacelineError> {
        let settings = LineSettings {
            margin_m: section.margin_m,
            method: section.method,
            ..LineSettings::default()
        };
        let line = raceline::plan(track, &settings, limits)?.line;
        Self::of_line(&line, limits, section.grip_share)
            .ok_or_else(|| RacelineError::Solver("the line's numbers are not finite".to_owned()))
    }

    /// The table of a line file ([`RacelineFile::read`]): its points and speed commands as
    /// given, its lap from rest as written (or, when the file has none, the profile's of its
    /// points under `limits`), rounded as [`LineTable::of_line`] rounds.
    pub fn of_file(file: &RacelineFile, limits: &CarLimits) -> Option<Self> {
        let n = file.points.len().saturating_sub(1); // the closing copy
        let points: Vec<DVec2> = file.points[..n]
            .iter()
            .map(|p| DVec2::new(p[0], p[1]))
            .collect();
        let lap_from_rest_secs = file
            .lap_from_rest_s
            .unwrap_or_else(|| SpeedProfile::of_loop(&points, limits).lap_from_rest_secs);
        Self::rounded(&points, file.speed_mps.iter().copied(), lap_from_rest_secs)
    }

    pub fn rows(&self) -> &[[f64; 3]] {
        &self.rows
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Never true: a table has at least three rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn length_m(&self) -> f64 {
        self.along_m[self.rows.len()]
    }

    pub fn lap_from_rest_secs(&self) -> f64 {
        self.lap_from_rest_secs
    }

    /// The nearest point of the line to (x, y), by every segment in turn.
    pub fn project(&self, x: f64, y: f64) -> LineProjection {
        let n = self.rows.len();
        let mut best = (0, 0.0, f64::INFINITY);
        for i in 0..n {
            let (a, b) = (self.rows[i], self.rows[(i + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let length2 = dx * dx + dy * dy;
            let mut t = 0.0;
            if length2 > 0.0 {
                t = ((x - a[0]) * dx + (y - a[1]) * dy) / length2;
                t = t.clamp(0.0, 1.0);
            }
            let (ex, ey) = (x - (a[0] + t * dx), y - (a[1] + t * dy));
            let distance2 = ex * ex + ey * ey;
            if distance2 < best.2 {
                best = (i, t, distance2);
            }
        }
        let (index, t, distance2) = best;
        if !distance2.is_finite() {
            // (x, y) not finite: the first point, nothing measured.
            return LineProjection {
                index: 0,
                t: 0.0,
                distance_m: 0.0,
                along_m: 0.0,
                speed_mps: self.rows[0][2],
            };
        }
        let (a, b) = (self.rows[index], self.rows[(index + 1) % n]);
        LineProjection {
            index,
            t,
            distance_m: distance2.sqrt(),
            along_m: self.along_m[index] + t * (self.along_m[index + 1] - self.along_m[index]),
            speed_mps: a[2] + t * (b[2] - a[2]),
        }
    }

    /// The point of the line `ahead_m` further along than `from` (round the loop as often as
    /// it takes).
    pub fn point_ahead(&self, from: &LineProjection, ahead_m: f64) -> DVec2 {
        let n = self.rows.len();
        let length = self.length_m();
        let mut target = from.along_m + ahead_m.max(0.0);
        while target >= length {
            target -= length;
        }
        // The segment holding `target`: walk forward from the projection's, wrapping once.
        let mut i = from.index;
        if target < self.along_m[i] {
            i = 0;
        }
        while i + 1 < n && self.along_m[i + 1] <= target {
            i += 1;
        }
        let (a, b) = (self.rows[i], self.rows[(i + 1) % n]);
        let span = self.along_m[i + 1] - self.along_m[i];
        let t = if span > 0.0 {
            (target - self.along_m[i]) / span
        } else {
            0.0
        };
        DVec2::new(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> LineTable {
        // 1 m square, anticlockwise, speeds 1, 2, 3, 4.
        LineTable::new(
            vec![
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 2.0],
                [1.0, 1.0, 3.0],
                [0.0, 1.0, 4.0],
            ],
            10.0,
        )
        .unwrap()
    }

    #[test]
    fn projection_by_hand() {
        let line = square();
        // Outside the closing segment (0,1) → (0,0), a quarter up from the bottom.
        let at = line.project(-0.5, 0.25);
        assert_eq!(at.index, 3);
        assert_eq!(at.t, 0.75);
        assert_eq!(at.distance_m, 0.5);
        assert_eq!(at.along_m, 3.75);
        assert_eq!(at.speed_mps, 4.0 + 0.75 * (1.0 - 4.0));
        // Beyond a corner: the corner point, on the first segment that reaches it.
        let at = line.project(1.3, -0.4);
        assert_eq!((at.index, at.t), (0, 1.0));
        assert!((at.distance_m - 0.5).abs() < 1e-15);
        // The centre is equally far from all four sides: the first wins.
        assert_eq!(line.project(0.5, 0.5).index, 0);
    }

    #[test]
    fn point_ahead_wraps_the_loop() {
        let line = square();
        let at = line.project(0.5, -0.1); // along 0.5
        assert_eq!(line.point_ahead(&at, 0.0), DVec2::new(0.5, 0.0));
        assert_eq!(line.point_ahead(&at, 1.0), DVec2::new(1.0, 0.5));
        assert_eq!(line.point_ahead(&at, 3.75), DVec2::new(0.25, 0.0));
        assert_eq!(line.point_ahead(&at, 4.0), DVec2::new(0.5, 0.0));
        assert_eq!(line.point_ahead(&at, 9.0), DVec2::new(1.0, 0.5));
        let late = line.project(-0.1, 0.2); // along 3.8
        let ahead = line.point_ahead(&late, 0.5);
        assert!(ahead.distance(DVec2::new(0.3, 0.0)) < 1e-15, "{ahead}");
    }

    #[test]
    fn degenerate_tables_are_refused() {
        assert!(LineTable::new(vec![[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]], 1.0).is_none());
        assert!(LineTable::new(vec![[0.0, 0.0, 1.0]; 4], 1.0).is_none());
        let rows = vec![[0.0, 0.0, 1.0], [1.0, 0.0, f64::NAN], [0.0, 1.0, 1.0]];
        assert!(LineTable::new(rows, 1.0).is_none());
        let rows = vec![[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]];
        assert!(LineTable::new(rows.clone(), 0.0).is_none());
        assert!(LineTable::new(rows, 1.0).is_some());
    }

    #[test]
    fn a_point_that_is_not_finite_projects_to_the_start() {
        let at = square().project(f64::NAN, 0.0);
        assert_eq!((at.index, at.distance_m, at.speed_mps), (0, 0.0, 1.0));
    }

    #[test]
    fn rounding_gives_the_printed_decimal() {
        assert_eq!(rounded(1.23456, 3), 1.235);
        assert_eq!(format!("{:?}", rounded(-0.0004, 3)), "0.0");
        assert_eq!(format!("{:?}", rounded(2.6751, 2)), "2.68");
    }
}
