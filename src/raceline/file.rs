//! A racing line as a file: our JSON, a `.npy` of N×2 points (as the community's race-line
//! files are), or CSV.
//!
//! Every format closes the loop as track files do: the last point repeats the first, and
//! `speed_mps` has one entry per point. Speeds are what to **command** (params `speed`, the
//! action space's units); the car holds `speed_gain` × that.
//!
//! ```
//! use reward_studio::raceline::file::RacelineFile;
//! let json = r#"{"format": "reward-studio-raceline", "version": 1, "track": "t",
//!   "points": [[0, 0], [1, 0], [0, 1], [0, 0]], "speed_mps": [1, 2, 1, 1], "lap_time_s": 3}"#;
//! let file = RacelineFile::from_json("line.json", json).unwrap();
//! assert_eq!(file.points.len(), 4);
//! let err = RacelineFile::from_json("line.json", r#"{"version": 2}"#).unwrap_err();
//! assert!(err.starts_with("line.json: "), "{err}");
//! ```

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::util::npy;

use super::{CarLimits, Plan, SpeedProfile};

pub const RACELINE_FORMAT: &str = "reward-studio-raceline";
pub const RACELINE_VERSION: u32 = 1;

/// The JSON document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RacelineFile {
    pub format: String,
    pub version: u32,
    /// The track's id or file name.
    pub track: String,
    pub points: Vec<[f64; 2]>,
    /// The command that holds the profile's speed at each point.
    pub speed_mps: Vec<f64>,
    /// The estimated flying lap.
    pub lap_time_s: f64,
    /// The estimated lap from a standing start at the first point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lap_from_rest_s: Option<f64>,
    /// The centre line's estimated flying lap under the same car.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_lap_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_m: Option<f64>,
}

impl RacelineFile {
    /// The file of `plan` on the track named `track`, speeds as commands for `limits`.
    pub fn of_plan(track: &str, plan: &Plan, limits: &CarLimits) -> Self {
        let line = &plan.line;
        Self {
            centre_lap_time_s: Some(plan.centre.lap_time_secs),
            method: Some(line.method.label().to_owned()),
            margin_m: Some(line.margin_m),
            ..Self::of_points(track, &line.points_m, &line.profile, limits)
        }
    }

    /// The file of the closed loop `points_m` driven at `profile` (its speeds as commands for
    /// `limits`), with nothing said of a centre line, a method or a margin.
    fn of_points(
        track: &str,
        points_m: &[DVec2],
        profile: &SpeedProfile,
        limits: &CarLimits,
    ) -> Self {
        let mut points: Vec<[f64; 2]> = points_m.iter().map(|p| [p.x, p.y]).collect();
        let mut speed_mps: Vec<f64> = profile
            .speed_mps
            .iter()
            .map(|v| limits.command_for_speed_mps(*v))
            .collect();
        if let (Some(first), Some(first_speed)) =
            (points.first().copied(), speed_mps.first().copied())
        {
            points.push(first);
            speed_mps.push(first_speed);
        }
        Self {
            format: RACELINE_FORMAT.to_owned(),
            version: RACELINE_VERSION,
            track: track.to_owned(),
            points,
            speed_mps,
            lap_time_s: profile.lap_time_secs,
            lap_from_rest_s: Some(profile.lap_from_rest_secs),
            centre_lap_time_s: None,
            method: None,
            margin_m: None,
        }
    }

    /// One field per line and a point per line, in the order of the struct: readable, and
    /// diffs well.
    pub fn to_json(&self) -> String {
        let points: Vec<String> = self
            .points
            .iter()
            .map(|p| format!("    {}", json(p)))
            .collect();
        let mut fields = vec![
            ("format", json(&self.format)),
            ("version", json(&self.version)),
            ("track", json(&self.track)),
            ("points", format!("[\n{}\n  ]", points.join(",\n"))),
            ("speed_mps", json(&self.speed_mps)),
            ("lap_time_s", json(&self.lap_time_s)),
        ];
        let optional = [
            ("lap_from_rest_s", self.lap_from_rest_s.map(|v| json(&v))),
            (
                "centre_lap_time_s",
                self.centre_lap_time_s.map(|v| json(&v)),
            ),
            ("method", self.method.as_deref().map(json)),
            ("margin_m", self.margin_m.map(|v| json(&v))),
        ];
        fields.extend(optional.into_iter().filter_map(|(k, v)| v.map(|v| (k, v))));
        let body: Vec<String> = fields
            .iter()
            .map(|(k, v)| format!("  \"{k}\": {v}"))
            .collect();
        format!("{{\n{}\n}}\n", body.join(",\n"))
    }

    /// Reads our JSON; errors name `file` and the problem.
    pub fn from_json(file: &str, text: &str) -> Result<Self, String> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("{file}: not JSON ({e})"))?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(RACELINE_FORMAT) => {}
            other => {
                return Err(format!(
                    "{file}: \"format\" is {other:?}, not \"{RACELINE_FORMAT}\""
                ));
            }
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(RACELINE_VERSION) => {}
            other => {
                return Err(format!(
                    "{file}: \"version\" is {other:?}; this build reads version {RACELINE_VERSION}"
                ));
            }
        }
        let line: Self = serde_json::from_value(value).map_err(|e| format!("{file}: {e}"))?;
        if line.points.len() != line.speed_mps.len() {
            return Err(format!(
                "{file}: {} points but {} speeds",
                line.points.len(),
                line.speed_mps.len()
            ));
        }
        if line
            .points
            .iter()
            .flatten()
            .chain(&line.speed_mps)
            .any(|x| !x.is_finite())
        {
            return Err(format!("{file}: a point or speed is not a finite number"));
        }
        Ok(line)
    }

    /// A line from a file as the user gives it: our JSON (by its `.json` name), or points
    /// only — an N×2 (or wider: the first two columns) `.npy` as the community's race-line
    /// files are, or a CSV of `x,y[,…]` rows with an optional header — whose speeds are the
    /// profile of the points under `limits`. A loop given open is closed. Errors name `file`.
    pub fn read(file: &str, bytes: &[u8], limits: &CarLimits) -> Result<Self, String> {
        let lower = file.to_ascii_lowercase();
        if lower.ends_with(".json") {
            let text = std::str::from_utf8(bytes).map_err(|_| format!("{file}: not UTF-8 text"))?;
            let mut line = Self::from_json(file, text)?;
            if line.points.len() < 4 {
                return Err(format!(
                    "{file}: {} points; a line needs at least three and the closing copy",
                    line.points.len()
                ));
            }
            if line.points.first() != line.points.last() {
                line.points.extend(line.points.first().copied());
                line.speed_mps.extend(line.speed_mps.first().copied());
            }
            return Ok(line);
        }
        let mut points: Vec<DVec2> = if lower.ends_with(".npy") {
            let m = npy::read_f64_matrix(bytes).map_err(|e| format!("{file}: {e}"))?;
            if m.cols < 2 {
                return Err(format!(
                    "{file}: {} column(s); a line needs x and y",
                    m.cols
                ));
            }
            (0..m.rows)
                .map(|i| DVec2::new(m.row(i)[0], m.row(i)[1]))
                .collect()
        } else if lower.ends_with(".csv") {
            csv_points(file, bytes)?
        } else {
            return Err(format!(
                "{file}: not a racing line (.json from `reward-studio raceline`, .npy or .csv)"
            ));
        };
        if points.iter().any(|p| !p.is_finite()) {
            return Err(format!("{file}: a point is not a finite number"));
        }
        if points.len() >= 2 && points.first() == points.last() {
            points.pop();
        }
        if points.len() < 3 {
            return Err(format!(
                "{file}: {} points; a line needs at least three",
                points.len()
            ));
        }
        let profile = SpeedProfile::of_loop(&points, limits);
        Ok(Self::of_points(file, &points, &profile, limits))
    }

    /// The points as an N×2 `.npy`.
    pub fn to_npy(&self) -> Vec<u8> {
        let data: Vec<f64> = self.points.iter().flatten().copied().collect();
        npy::write_f64_matrix(self.points.len(), 2, &data)
    }

    /// `x_m,y_m,speed_mps` with a header row.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("x_m,y_m,speed_mps\n");
        for (p, v) in self.points.iter().zip(&self.speed_mps) {
            out.push_str(&format!("{},{},{}\n", p[0], p[1], v));
        }
        out
    }

    /// The least and the greatest speed command.
    pub fn speed_range_mps(&self) -> (f64, f64) {
        self.speed_mps
            .iter()
            .fold((f64::INFINITY, 0.0), |(lo, hi), v| (lo.min(*v), hi.max(*v)))
    }
}

/// The `x,y` of each row of a CSV (more columns are ignored; a first row that is not numbers
/// is a header).
fn csv_points(file: &str, bytes: &[u8]) -> Result<Vec<DVec2>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| format!("{file}: not UTF-8 text"))?;
    let mut points = Vec::new();
    for (k, row) in text.lines().enumerate() {
        let row = row.trim();
        if row.is_empty() {
            continue;
        }
        let mut cells = row.split(',').map(|c| c.trim().parse::<f64>());
        match (cells.next(), cells.next()) {
            (Some(Ok(x)), Some(Ok(y))) => points.push(DVec2::new(x, y)),
            _ if k == 0 => {} // a header
            _ => return Err(format!("{file}: line {}: expected x,y numbers", k + 1)),
        }
    }
    Ok(points)
}

/// A value as compact JSON.
fn json<T: Serialize + ?Sized>(value: &T) -> String {
    serde_json::to_string(value).expect("plain data serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_file_reads_back_and_closes_its_loop() {
        let track = crate::track::catalog::find("reinvent_base")
            .unwrap()
            .load()
            .unwrap();
        let limits = CarLimits {
            speed_gain: 1.25,
            ..CarLimits::example()
        };
        let settings = super::super::LineSettings {
            method: super::super::LineMethod::MinCurvature,
            spacing_m: 0.3,
            ..Default::default()
        };
        let plan = super::super::plan(&track, &settings, &limits).unwrap();
        let file = RacelineFile::of_plan("reinvent_base", &plan, &limits);
        assert_eq!(file.points.len(), plan.line.points_m.len() + 1);
        assert_eq!(file.points[0], file.points[file.points.len() - 1]);
        // Commands: the car's speed over the gain.
        assert_eq!(file.speed_mps[3], plan.line.profile.speed_mps[3] / 1.25);
        let back = RacelineFile::from_json("x.json", &file.to_json()).unwrap();
        assert_eq!(back, file);
        let matrix = npy::read_f64_matrix(&file.to_npy()).unwrap();
        assert_eq!((matrix.rows, matrix.cols), (file.points.len(), 2));
        assert_eq!(matrix.row(5), &file.points[5]);
        let csv = file.to_csv();
        assert_eq!(csv.lines().count(), file.points.len() + 1);
        let row: Vec<f64> = csv
            .lines()
            .nth(6)
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(
            row,
            [file.points[5][0], file.points[5][1], file.speed_mps[5]]
        );
        let mut short = file.clone();
        short.speed_mps.pop();
        let err = RacelineFile::from_json("x.json", &short.to_json()).unwrap_err();
        assert!(err.contains("points but"), "{err}");
    }
}
