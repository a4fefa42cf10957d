//! Track files a user brings: DeepRacer route files (`.npy`) and our JSON track format (for
//! drawn tracks). Errors name the file and the problem; nothing here touches the file system.
//!
//! The JSON format, version 1:
//!
//! ```json
//! { "format": "reward-studio-track", "version": 1, "name": "My loop",
//!   "centre": [[x, y], ...], "inner": [[x, y], ...], "outer": [[x, y], ...] }
//! ```
//!
//! Three polylines of equal length in driving order, metres, closed by repeating the first row
//! (as DeepRacer's files are).
//!
//! ```
//! use reward_studio::track::{catalog, file as track_file};
//! let track = catalog::find("reinvent_base").unwrap().load().unwrap();
//! let json = track_file::to_json("re:Invent copy", &track);
//! let back = track_file::load("copy.json", json.as_bytes()).unwrap();
//! assert_eq!(back.track, track);
//! assert_eq!(back.name, "re:Invent copy");
//! ```

use std::fmt;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::track::{Track, TrackError};

pub const FORMAT_TAG: &str = "reward-studio-track";
pub const FORMAT_VERSION: u32 = 1;

/// A track loaded from a file, with the name to show for it.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedTrack {
    pub name: String,
    pub track: Track,
}

/// What is wrong with a track file, and which file.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackFileError {
    pub file: String,
    pub problem: TrackFileProblem,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TrackFileProblem {
    Track(TrackError),
    /// The JSON could not be read (serde's message names the line and column).
    Json(String),
    WrongFormat(String),
    UnsupportedVersion(u32),
    /// The three polylines have different lengths.
    LengthMismatch {
        centre: usize,
        inner: usize,
        outer: usize,
    },
    /// Neither `.npy` magic bytes nor a JSON object.
    UnknownKind,
}

impl fmt::Display for TrackFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.file)?;
        match &self.problem {
            TrackFileProblem::Track(e) => e.fmt(f),
            TrackFileProblem::Json(e) => write!(f, "not a valid track JSON file: {e}"),
            TrackFileProblem::WrongFormat(tag) => write!(
                f,
                "\"format\" is {tag:?}, expected {FORMAT_TAG:?} (is this a design file?)"
            ),
            TrackFileProblem::UnsupportedVersion(v) => write!(
                f,
                "track format version {v} is newer than this Reward Studio reads \
                 (version {FORMAT_VERSION}); update the app"
            ),
            TrackFileProblem::LengthMismatch {
                centre,
                inner,
                outer,
            } => write!(
                f,
                "\"centre\", \"inner\" and \"outer\" must have the same number of points \
                 (found {centre}, {inner} and {outer})"
            ),
            TrackFileProblem::UnknownKind => write!(
                f,
                "neither a DeepRacer route file (.npy) nor a Reward Studio track (.json)"
            ),
        }
    }
}

impl std::error::Error for TrackFileError {}

#[derive(Serialize, Deserialize)]
struct TrackJson {
    format: String,
    version: u32,
    #[serde(default)]
    name: String,
    centre: Vec<[f64; 2]>,
    inner: Vec<[f64; 2]>,
    outer: Vec<[f64; 2]>,
}

/// Load a track from a file's bytes; `file` is the name to report. The kind is told by the
/// content (`.npy` magic or a JSON object), not the extension.
pub fn load(file: &str, bytes: &[u8]) -> Result<NamedTrack, TrackFileError> {
    let fail = |problem| TrackFileError {
        file: file.to_owned(),
        problem,
    };
    let looks_like_json = bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{');
    if bytes.starts_with(b"\x93NUMPY") || (!looks_like_json && file.ends_with(".npy")) {
        let track = Track::from_npy(bytes).map_err(|e| fail(TrackFileProblem::Track(e)))?;
        return Ok(NamedTrack {
            name: file_stem(file),
            track,
        });
    }
    if !looks_like_json {
        return Err(fail(TrackFileProblem::UnknownKind));
    }
    let text = String::from_utf8_lossy(bytes);
    let json: TrackJson =
        serde_json::from_str(&text).map_err(|e| fail(TrackFileProblem::Json(e.to_string())))?;
    if json.format != FORMAT_TAG {
        return Err(fail(TrackFileProblem::WrongFormat(json.format)));
    }
    if json.version > FORMAT_VERSION || json.version == 0 {
        return Err(fail(TrackFileProblem::UnsupportedVersion(json.version)));
    }
    if json.centre.len() != json.inner.len() || json.centre.len() != json.outer.len() {
        return Err(fail(TrackFileProblem::LengthMismatch {
            centre: json.centre.len(),
            inner: json.inner.len(),
            outer: json.outer.len(),
        }));
    }
    let points = |v: &[[f64; 2]]| v.iter().map(|p| DVec2::new(p[0], p[1])).collect();
    let track = Track::new(
        points(&json.centre),
        points(&json.inner),
        points(&json.outer),
    )
    .map_err(|e| fail(TrackFileProblem::Track(e)))?;
    Ok(NamedTrack {
        name: name_or_stem(file, &json.name),
        track,
    })
}

/// The name a JSON track is shown under: its `name`, or the file's stem when that is blank.
pub fn name_or_stem(file: &str, name: &str) -> String {
    if name.trim().is_empty() {
        file_stem(file)
    } else {
        name.to_owned()
    }
}

fn file_stem(file: &str) -> String {
    std::path::Path::new(file)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(file)
        .to_owned()
}

/// Our JSON track format for `track` (round-trips exactly: serde_json writes the shortest
/// representation that parses back to the same `f64`).
pub fn to_json(name: &str, track: &Track) -> String {
    let points = |p: &[DVec2]| p.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>();
    let json = TrackJson {
        format: FORMAT_TAG.to_owned(),
        version: FORMAT_VERSION,
        name: name.to_owned(),
        centre: points(track.waypoints_m()),
        inner: points(track.inner_border_m()),
        outer: points(track.outer_border_m()),
    };
    serde_json::to_string(&json).expect("a track serialises")
}

/// A DeepRacer route file (`.npy`, shape (N, 6)) for `track`.
pub fn to_npy(track: &Track) -> Vec<u8> {
    let n = track.waypoints_m().len();
    let mut data = Vec::with_capacity(n * 6);
    for i in 0..n {
        for p in [
            track.waypoints_m()[i],
            track.inner_border_m()[i],
            track.outer_border_m()[i],
        ] {
            data.extend([p.x, p.y]);
        }
    }
    crate::util::npy::write_f64_matrix(n, 6, &data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::catalog;

    #[test]
    fn npy_written_then_read_is_the_same_track() {
        let track = catalog::find("Albert").unwrap().load().unwrap();
        let bytes = to_npy(&track);
        assert_eq!(load("albert.npy", &bytes).unwrap().track, track);
        // Byte-identical to the shipped file, apart from the header padding NumPy chose.
        let shipped = catalog::find("Albert").unwrap().npy_bytes().unwrap();
        assert_eq!(
            &bytes[bytes.len() - 344 * 48..],
            &shipped[shipped.len() - 344 * 48..]
        );
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let e = load(
            "my.json",
            br#"{"format": "reward-studio-track", "version": 1, "centre": [[0, 0]]"#,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("my.json: not a valid track JSON file: "),
            "{e}"
        );
        let e = load("design.json", br#"{"format": "reward-studio-design", "version": 1, "centre": [], "inner": [], "outer": []}"#)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "design.json: \"format\" is \"reward-studio-design\", expected \"reward-studio-track\" (is this a design file?)"
        );
        let e = load("future.json", br#"{"format": "reward-studio-track", "version": 7, "centre": [], "inner": [], "outer": []}"#)
            .unwrap_err();
        assert!(matches!(e.problem, TrackFileProblem::UnsupportedVersion(7)));
        let e = load("short.json", br#"{"format": "reward-studio-track", "version": 1, "centre": [[0,0],[1,0]], "inner": [[0,0]], "outer": [[0,0],[1,1]]}"#)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "short.json: \"centre\", \"inner\" and \"outer\" must have the same number of points (found 2, 1 and 2)"
        );
        let e = load("notes.txt", b"hello").unwrap_err();
        assert_eq!(e.problem, TrackFileProblem::UnknownKind);
        let e = load("bad.npy", b"\x93NUMPY\x01\x00").unwrap_err();
        assert!(
            e.to_string().starts_with("bad.npy: file is truncated"),
            "{e}"
        );
    }
}
