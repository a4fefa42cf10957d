//! What a user would lose on reload: the persisted [`State`], saved by eframe under
//! [`STORAGE_KEY`] (RON) and restored on the next start.

use serde::{Deserialize, Serialize};

use crate::app::canvas::{editor, track_view::TrackViewState};
use crate::app::panels::{compare, plot_panel};
use crate::deepracer::action_space::ActionSpace;
use crate::drivers::{DriverSpec, Greedy, SpeedChoice};
use crate::reward::{Design, presets};
use crate::track::catalog;
use crate::track::drawn::DrawnTrack;
use crate::train::Algorithm;
use crate::train::ppo::Hyperparameters;

/// The key of the saved state in eframe's storage (the browser's local storage).
pub const STORAGE_KEY: &str = "reward-studio-state";

/// Everything a user would lose on reload. `#[serde(default)]` keeps old saves loading after
/// fields are added.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct State {
    /// The built-in track in use, by file stem (`reinvent_base`), when no user track is.
    pub track_stem: String,
    /// A track the user loaded from a file; while set, it is the track in use.
    pub user_track: Option<UserTrack>,
    /// Drive the track the other way (`REVERSE_DIR`: all polylines reversed, `is_reversed`).
    pub reverse: bool,
    /// The community simulator's rule (≥ 2026-03-12): drop duplicated waypoints.
    pub drop_duplicate_waypoints: bool,
    pub view: TrackViewState,
    /// The reward design being edited.
    pub design: Design,
    /// The preset the design started from (for "Reset to preset").
    pub preset: String,
    pub driver: DriverSettings,
    /// The action space the driver maps its commands onto (and the export's metadata).
    pub action_space: ActionSpace,
    /// The export panel is open.
    pub show_export: bool,
    /// The plots beside the reward plot, stacked (linked x axes).
    pub traces: Vec<plot_panel::TraceKind>,
    /// The track editor's drawing (kept while another track is in use).
    pub drawn: DrawnTrack,
    /// The centre of the window shows the track editor.
    pub editing: bool,
    /// Zoom and pan of the editor, and the area it shows at zoom 1 (min x, min y, max x,
    /// max y in metres).
    pub editor_view: TrackViewState,
    pub editor_frame_m: [f64; 4],
    /// Design A of a comparison (the live design is B).
    pub pinned: Option<Design>,
    pub compare_mode: compare::CompareMode,
    /// Colour the trail by B − A (while a design is pinned) instead of by B's reward.
    pub trail_by_difference: bool,
    /// The paper's figures, drawn from the live design.
    pub show_paper: bool,
}

impl Default for State {
    fn default() -> Self {
        Self {
            track_stem: catalog::DEFAULT_TRACK.to_owned(),
            user_track: None,
            reverse: false,
            drop_duplicate_waypoints: false,
            view: TrackViewState::default(),
            design: presets::preset(DEFAULT_PRESET).expect("the default preset exists"),
            preset: DEFAULT_PRESET.to_owned(),
            driver: DriverSettings::default(),
            action_space: ActionSpace::default(),
            show_export: false,
            traces: vec![plot_panel::TraceKind::default()],
            drawn: DrawnTrack::default(),
            editing: false,
            editor_view: TrackViewState::default(),
            editor_frame_m: editor::DEFAULT_FRAME_M,
            pinned: None,
            compare_mode: compare::CompareMode::default(),
            trail_by_difference: false,
            show_paper: false,
        }
    }
}

pub const DEFAULT_PRESET: &str = "paper";

/// Who drives the live episode, and how.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DriverSettings {
    pub kind: DriverKind,
    pub lookahead_m: f64,
    pub speed_plan: SpeedPlanKind,
    /// The curvature speed plan's lateral acceleration.
    pub max_lateral_accel_mps2: f64,
    /// The constant speed plan's speed.
    pub constant_speed_mps: f64,
    pub greedy_horizon_steps: u32,
    /// The episode of the loaded log that the replay shows.
    pub replay_episode: usize,
    /// The trained driver's trainer, and PPO's hyperparameters.
    pub algorithm: Algorithm,
    pub hyperparameters: Hyperparameters,
}

impl DriverSettings {
    /// The driver these settings describe, when it is one the settings alone make (pure
    /// pursuit stands in for a replay without a log and a policy driver without a policy).
    pub fn spec(&self) -> DriverSpec {
        match self.kind {
            DriverKind::Greedy => DriverSpec::Greedy {
                horizon_steps: self.greedy_horizon_steps,
            },
            _ => DriverSpec::PurePursuit {
                lookahead_m: self.lookahead_m,
                speed: match self.speed_plan {
                    SpeedPlanKind::Curvature => SpeedChoice::Curvature {
                        max_lateral_accel_mps2: self.max_lateral_accel_mps2,
                    },
                    SpeedPlanKind::Constant => SpeedChoice::Constant {
                        speed_mps: self.constant_speed_mps,
                    },
                },
            },
        }
    }
}

impl Default for DriverSettings {
    fn default() -> Self {
        Self {
            kind: DriverKind::PurePursuit,
            lookahead_m: 0.5,
            speed_plan: SpeedPlanKind::Curvature,
            max_lateral_accel_mps2: 2.0,
            constant_speed_mps: 1.0,
            greedy_horizon_steps: Greedy::default().horizon_steps,
            replay_episode: 0,
            algorithm: Algorithm::default(),
            hyperparameters: Hyperparameters::default(),
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverKind {
    #[default]
    PurePursuit,
    Greedy,
    /// The loaded log's episode (pure pursuit while no log is loaded).
    Replay,
    /// A policy the fast trainer learns from the design's reward, live.
    Trained,
    /// A policy file the user loaded (pure pursuit while none is).
    LoadedPolicy,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedPlanKind {
    #[default]
    Curvature,
    Constant,
}

/// A user's track, kept in the saved state in our JSON track format.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UserTrack {
    /// The file it came from.
    pub file: String,
    pub json: String,
    /// The drawing it was made from, when it was drawn in the editor (links then carry the
    /// control points instead of the polylines).
    #[serde(default)]
    pub drawn: Option<DrawnTrack>,
}
