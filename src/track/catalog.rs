//! The official DeepRacer tracks: every one embedded in the binary; in the wasm module the
//! default one, the others fetched from the site's `tracks/` folder when first used
//! ([`Entry::path`], [`Entry::provide`]).
//!
//! Each entry is one route file of `tracks/` (a two-direction track has a `_ccw` and a `_cw`
//! file), named by the official display name from `tracks/tracks.json`.
//!
//! ```
//! use reward_studio::track::catalog;
//! let ace = catalog::find("2022_april_open_cw").unwrap();
//! assert_eq!(ace.name, "Ace Speedway");
//! assert_eq!(ace.track_id, "2022_april_open");
//! assert_eq!(ace.direction, catalog::Direction::Clockwise);
//! assert_eq!(catalog::entries().len(), 91);
//! ```

use std::sync::OnceLock;

use serde::Deserialize;

use crate::track::{Track, TrackError};

include!(concat!(env!("OUT_DIR"), "/track_files.rs"));

const TRACKS_JSON: &str = include_str!("../../tracks/tracks.json");

/// The track a new user sees first: re:Invent 2018, the classic DeepRacer oval-ish loop.
pub const DEFAULT_TRACK: &str = "reinvent_base";

/// The direction the route file runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Clockwise,
    CounterClockwise,
}

impl Direction {
    pub fn label(self) -> &'static str {
        match self {
            Self::Clockwise => "clockwise",
            Self::CounterClockwise => "counter-clockwise",
        }
    }
}

/// One built-in route file.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The file name without `.npy`: what the simulator calls the world (`reinvent_base`,
    /// `2022_april_open_cw`), and the id the CLI and saved state use.
    pub file_stem: &'static str,
    /// The key into `tracks.json` (`2022_april_open`).
    pub track_id: String,
    /// The official display name (`Ace Speedway`).
    pub name: String,
    pub description: String,
    pub direction: Direction,
    /// Whether the track ships in both directions (then `file_stem` carries `_cw`/`_ccw`).
    pub has_both_directions: bool,
    centre_length_m: f64,
    /// The route file when it is in the binary (every one natively, the default one on the web).
    embedded: Option<&'static [u8]>,
    /// The route file fetched since (the web), checked by [`Entry::provide`].
    provided: OnceLock<Vec<u8>>,
}

impl Entry {
    /// The name to show in a list: the official name, plus the direction for two-way tracks.
    pub fn display_name(&self) -> String {
        if self.has_both_directions {
            format!("{} ({})", self.name, self.direction.label())
        } else {
            self.name.clone()
        }
    }

    /// Parse the route file ([`TrackError::NotDownloaded`] while the web build has not
    /// fetched it: [`Self::is_available`]).
    pub fn load(&self) -> Result<Track, TrackError> {
        Track::from_npy(self.npy_bytes().ok_or(TrackError::NotDownloaded)?)
    }

    /// The centre line's length as [`Track::length_m`] sums it (`sqrt(dx² + dy²)` per segment,
    /// in order), computed when the crate was built: for matching a log's `track_len` against
    /// all tracks at once, before any of them is loaded or fetched.
    pub fn centre_length_m(&self) -> f64 {
        self.centre_length_m
    }

    /// The raw `.npy` bytes, as shipped; `None` while not fetched (the web).
    pub fn npy_bytes(&self) -> Option<&[u8]> {
        self.embedded
            .or_else(|| self.provided.get().map(Vec::as_slice))
    }

    /// Whether [`Self::load`] can parse the route file now: always natively; on the web once
    /// it is embedded or [provided](Self::provide).
    pub fn is_available(&self) -> bool {
        self.npy_bytes().is_some()
    }

    /// Where the site serves the route file, relative to the page: `tracks/<file stem>.npy`
    /// (the web build copies `tracks/` there).
    pub fn path(&self) -> String {
        format!("tracks/{}.npy", self.file_stem)
    }

    /// Hand over the route file fetched from [`Self::path`]; it is kept when it parses as a
    /// track with this entry's centre length (a server's error page or another file does not),
    /// else the error says why. Giving it again changes nothing.
    ///
    /// ```
    /// use reward_studio::track::{catalog, TrackError};
    /// let oval = catalog::find("Oval_track").unwrap();
    /// let bytes = oval.npy_bytes().unwrap().to_vec(); // natively every file is embedded
    /// assert!(oval.provide(bytes).is_ok());
    /// let other = catalog::find("reinvent_base").unwrap().npy_bytes().unwrap().to_vec();
    /// assert!(matches!(oval.provide(other), Err(TrackError::NotThisTrack { .. })));
    /// assert!(oval.provide(b"<html>404</html>".to_vec()).is_err());
    /// ```
    pub fn provide(&self, bytes: Vec<u8>) -> Result<(), TrackError> {
        let found_m = Track::from_npy(&bytes)?.length_m();
        if found_m.to_bits() != self.centre_length_m.to_bits() {
            return Err(TrackError::NotThisTrack {
                expected_m: self.centre_length_m,
                found_m,
            });
        }
        if self.embedded.is_none() {
            let _ = self.provided.set(bytes);
        }
        Ok(())
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct TracksJson {
    tracks: Vec<TrackJson>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct TrackJson {
    track_id: String,
    name: String,
    #[serde(default)]
    description: String,
    enabled_directions: Vec<String>,
}

/// Every built-in route file, sorted by display name (then by file name).
pub fn entries() -> &'static [Entry] {
    static ENTRIES: OnceLock<Vec<Entry>> = OnceLock::new();
    ENTRIES.get_or_init(build_entries)
}

/// The entry with this file stem (`reinvent_base`, `2022_april_open_cw`).
pub fn find(file_stem: &str) -> Option<&'static Entry> {
    entries().iter().find(|e| e.file_stem == file_stem)
}

fn build_entries() -> Vec<Entry> {
    // tracks.json ships with the crate and is checked by the tests: a parse failure here is a
    // build defect, not user input.
    let meta: TracksJson = serde_json::from_str(TRACKS_JSON).expect("tracks/tracks.json parses");
    let mut entries: Vec<Entry> = TRACK_FILES
        .iter()
        .map(|&(file_stem, centre_length_m, embedded)| {
            let (base, suffix) = match file_stem.rsplit_once('_') {
                Some((base, s @ ("cw" | "ccw"))) => (base, Some(s)),
                _ => (file_stem, None),
            };
            let info = meta
                .tracks
                .iter()
                .find(|t| suffix.is_some() && t.track_id == base)
                .or_else(|| meta.tracks.iter().find(|t| t.track_id == file_stem));
            let has_both_directions = info.is_some_and(|t| t.enabled_directions.len() > 1);
            let direction = match (suffix, info) {
                (Some("cw"), _) => Direction::Clockwise,
                (Some(_), _) => Direction::CounterClockwise,
                (None, Some(t)) if t.enabled_directions.iter().any(|d| d == "CLOCKWISE") => {
                    Direction::Clockwise
                }
                _ => Direction::CounterClockwise,
            };
            Entry {
                file_stem,
                track_id: info.map_or(file_stem, |t| &t.track_id).to_owned(),
                name: info.map_or(file_stem, |t| &t.name).to_owned(),
                description: info.map(|t| t.description.clone()).unwrap_or_default(),
                direction,
                has_both_directions,
                centre_length_m,
                embedded,
                provided: OnceLock::new(),
            }
        })
        .collect();
    entries.sort_by(|a, b| {
        (a.name.to_lowercase(), a.file_stem).cmp(&(b.name.to_lowercase(), b.file_stem))
    });
    entries
}

/// Whether a logged `track_len` is `length_m`: to 1 µm when the log prints it in full, else at
/// the decimals it prints (DRfC prints two: its 52.87 is 52.8749… rounded).
///
/// ```
/// use reward_studio::track::catalog::logged_length_matches;
/// assert!(logged_length_matches(17.709159380834848, 17.709159380834848));
/// assert!(logged_length_matches(17.71, 17.709159380834848));
/// assert!(!logged_length_matches(17.72, 17.709159380834848));
/// assert!(!logged_length_matches(17.709, 17.7081)); // three decimals: 17.708 ≠ 17.709
/// ```
pub fn logged_length_matches(logged_m: f64, length_m: f64) -> bool {
    if (logged_m - length_m).abs() <= 1e-6 {
        return true;
    }
    // The fewest decimals that print the logged value (five or more is "in full").
    let scale = |decimals: i32| 10f64.powi(decimals);
    (0..5)
        .find(|&d| ((logged_m * scale(d)).round() / scale(d) - logged_m).abs() < 1e-9)
        .is_some_and(|d| (length_m * scale(d)).round() == (logged_m * scale(d)).round())
}

/// The built-in track a log was recorded on, from one logged row: the same `track_len`
/// ([`logged_length_matches`]); of those (the two directions of a track share their length),
/// one whose driving direction at the row's `closest_waypoint` agrees with the car's yaw, and
/// of those the one whose `closest_waypoint` lies nearest the logged position `point_m`.
pub fn recorded_on(
    track_len_m: f64,
    point_m: glam::DVec2,
    yaw_deg: f64,
    closest_waypoint: usize,
) -> Option<&'static Entry> {
    let heading = glam::DVec2::from_angle(yaw_deg.to_radians());
    let mut best: Option<(&'static Entry, (bool, f64))> = None;
    for entry in entries() {
        if !logged_length_matches(track_len_m, entry.centre_length_m()) {
            continue;
        }
        let Ok(track) = entry.load() else { continue };
        let waypoints = track.waypoints_m();
        let Some(&at) = waypoints.get(closest_waypoint) else {
            continue;
        };
        let next = waypoints[(closest_waypoint + 1) % waypoints.len()];
        let against = (next - at).dot(heading) < 0.0;
        let score = (against, at.distance(point_m));
        if best.is_none_or(|(_, b)| score < b) {
            best = Some((entry, score));
        }
    }
    best.map(|(entry, _)| entry)
}
