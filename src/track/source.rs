//! [`TrackSource`]: where a track comes from — a built-in track by file stem, a loaded track
//! file's polylines (our JSON track format), or a drawing's control points. The app keeps the
//! track in use as one, and a share link carries one.

use serde::{Deserialize, Serialize};

use crate::track::catalog;
use crate::track::drawn::DrawnTrack;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrackSource {
    Builtin {
        stem: String,
    },
    /// Drawn in the editor: the track is the drawing's spline.
    Drawn {
        drawn: DrawnTrack,
    },
    /// A track file the user loaded (`.npy` or JSON), kept as our JSON track under its name.
    File {
        name: String,
        json: String,
    },
}

impl Default for TrackSource {
    /// The built-in default track (re:Invent 2018).
    fn default() -> Self {
        Self::builtin(catalog::DEFAULT_TRACK)
    }
}

impl TrackSource {
    pub fn builtin(stem: &str) -> Self {
        Self::Builtin {
            stem: stem.to_owned(),
        }
    }

    /// The built-in track's file stem, if it is one.
    pub fn builtin_stem(&self) -> Option<&str> {
        match self {
            Self::Builtin { stem } => Some(stem),
            _ => None,
        }
    }

    /// The drawing, if the track is drawn.
    pub fn drawn(&self) -> Option<&DrawnTrack> {
        match self {
            Self::Drawn { drawn } => Some(drawn),
            _ => None,
        }
    }
}
