//! The drawing as the app derives it: whether the editor's points make a track, the track
//! they make, and the warnings and the waypoints to mark ([`DrawingStatus`]), rebuilt on every
//! change of the drawing or of the action space (its top speed sets the tight-turn check).

use crate::deepracer::action_space::ActionSpace;
use crate::sim::car::CarModel;
use crate::track::Track;
use crate::track::drawn::{DrawnTrack, Polylines, Warning};

/// The name a drawing is shown under as the track in use.
pub fn file_name(name: &str) -> String {
    let name = name.trim();
    format!(
        "{} (drawn)",
        if name.is_empty() {
            "Unnamed track"
        } else {
            name
        }
    )
}

/// What the editor knows of the drawing, rebuilt on every change.
#[derive(Default)]
pub struct DrawingStatus {
    pub polylines: Option<Polylines>,
    /// The track, when the drawing is one.
    pub track: Option<Track>,
    /// Why the drawing is not a track (yet).
    pub error: Option<String>,
    pub warnings: Vec<String>,
    /// Waypoints to mark (where the warnings are).
    pub marks: Vec<usize>,
}

impl DrawingStatus {
    pub fn of(drawn: &DrawnTrack, action_space: &ActionSpace) -> Self {
        let mut status = Self::default();
        let lines = match drawn.polylines() {
            Ok(lines) => lines,
            Err(e) => {
                status.error = Some(e.to_string());
                return status;
            }
        };
        let speed_mps = action_space.max_speed_mps();
        let checked = lines.checked(
            CarModel::default().max_curvature_per_m(speed_mps),
            speed_mps,
        );
        match checked.track {
            Ok(track) => status.track = Some(track),
            Err(e) => status.error = Some(format!("not drivable: {e}")),
        }
        status.marks = checked
            .warnings
            .iter()
            .flat_map(Warning::waypoints)
            .collect();
        status.warnings = checked.warnings.iter().map(ToString::to_string).collect();
        status.polylines = Some(checked.polylines);
        status
    }
}
