//! What a user would lose on reload: the persisted [`State`], saved in eframe's storage under
//! [`STORAGE_KEY`] (JSON; RON before 0.4.0, still read) and restored on the next start.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::deepracer::action_space::ActionSpace;
use crate::drivers::{DriverSpec, Greedy, SpeedChoice};
use crate::reward::{Design, PythonSource, RewardSource, presets};
use crate::track::drawn::DrawnTrack;
use crate::track::source::TrackSource;
use crate::train::Algorithm;
use crate::train::ppo::Hyperparameters;

/// The app's name: the window's title, and natively where eframe keeps its save
/// ([`eframe::storage_dir`]).
pub const APP_NAME: &str = "Reward Studio";

/// The key of the saved state in eframe's storage (the browser's local storage).
pub const STORAGE_KEY: &str = "reward-studio-state";

/// The default of [`State::unpack_limit_mib`]: 2 GiB natively, 512 MiB in the page.
pub const DEFAULT_UNPACK_LIMIT_MIB: u64 =
    crate::deepracer::archive::DEFAULT_UNPACK_LIMIT_BYTES >> 20;

/// The range of [`State::unpack_limit_mib`]: the page's memory is 4 GiB in all.
pub const UNPACK_LIMIT_RANGE_MIB: std::ops::RangeInclusive<u64> = if cfg!(target_arch = "wasm32") {
    16..=2048
} else {
    16..=65_536
};

/// Where a save that no longer reads is kept aside (never overwritten by the next save).
pub const UNREADABLE_STORAGE_KEY: &str = "reward-studio-state-unreadable";

/// The name that save downloads under.
pub const UNREADABLE_SAVE_FILE: &str = "reward-studio-unreadable-save.json";

/// The save format this version writes, in [`State::save_format`]. 1: RON, Reward Studio
/// 0.1.0–0.3.x (0.1.0's `track_stem`, `user_track` and `preset` migrate); 2: JSON without the
/// field, 0.4.x; 3: JSON with it, from 0.5.0. A save of a later format is not read (it is kept
/// aside, as an unreadable one is): its fields may mean something this version does not know.
pub const SAVE_FORMAT: u32 = 3;

/// Everything a user would lose on reload. `#[serde(default)]` keeps old saves loading after
/// fields are added; saves whose fields were since replaced are migrated on load
/// ([`State::migrate`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, remote = "Self")]
pub struct State {
    /// The format of the save ([`SAVE_FORMAT`]); saves before format 3 lack it.
    pub save_format: u32,
    /// The track in use: a built-in one, a loaded file, or the drawing.
    pub track: TrackSource,
    /// Drive the track the other way (`REVERSE_DIR`: all polylines reversed, `is_reversed`).
    pub reverse: bool,
    /// The community simulator's rule (≥ 2026-03-12): drop duplicated waypoints.
    pub drop_duplicate_waypoints: bool,
    pub view: TrackViewState,
    /// The reward design being edited.
    pub design: Design,
    /// Where the design came from (a preset can be reset to).
    pub design_origin: DesignOrigin,
    /// The user's own `reward_function.py` (kept while the design is in use).
    pub python: Option<PythonSource>,
    /// The live reward is the Python file rather than the design.
    pub use_python: bool,
    pub driver: DriverSettings,
    /// The action space the driver maps its commands onto (and the export's metadata).
    pub action_space: ActionSpace,
    /// The race: a time trial, or boxes or bots on the track (OBJECTS.md).
    pub race: crate::deepracer::objects::Race,
    /// The export panel is open.
    pub show_export: bool,
    /// The plots beside the reward plot, stacked (linked x axes).
    pub traces: Vec<TraceKind>,
    /// The track editor's drawing (kept while another track is in use).
    pub drawn: DrawnTrack,
    /// The centre of the window shows the track editor.
    pub editing: bool,
    /// Zoom and pan of the editor, and the area it shows at zoom 1 (min x, min y, max x,
    /// max y in metres).
    pub editor_view: TrackViewState,
    pub editor_frame_m: [f64; 4],
    /// Design A of a comparison (the live reward is B); set whenever A is pinned.
    pub pinned: Option<Design>,
    /// A is this Python file (pinned while it was the reward); `pinned` then keeps the design.
    pub pinned_python: Option<PythonSource>,
    /// What the last yes to a Python file from elsewhere replaced, while its undo stands.
    pub replaced_python: Option<crate::app::code_offer::Replaced>,
    /// The most one archive or file may unpack to (MiB): a bomb stops there.
    pub unpack_limit_mib: u64,
    pub compare_mode: CompareMode,
    /// Colour the trail by B − A (while a design is pinned) instead of by B's reward.
    pub trail_by_difference: bool,
    /// The paper's figures, drawn from the live design.
    pub show_paper: bool,
    /// The reward audit's window.
    pub show_audit: bool,
    /// The "Train for real" window, and what it writes beside the preview's own settings.
    pub show_bundle: bool,
    pub bundle: crate::export::bundle::BundleSettings,
    /// How the action-space panel fits an action space to the racing line.
    pub action_fit: ActionFitSettings,
    /// The run window (a loaded run's facts, learning curves, episodes, evaluation).
    pub show_run: bool,
    /// Saves of 0.1.0 (read, never written; [`State::migrate`] moves them
    /// into `track` and `design_origin`). Plain strings, empty when absent, as RON wrote them
    /// (an `Option` would want `Some("…")`).
    #[doc(hidden)]
    #[serde(rename = "track_stem", skip_serializing)]
    pub legacy_track_stem: String,
    #[doc(hidden)]
    #[serde(rename = "user_track", skip_serializing)]
    pub legacy_user_track: Option<LegacyUserTrack>,
    #[doc(hidden)]
    #[serde(rename = "preset", skip_serializing)]
    pub legacy_preset: String,
}

impl Serialize for State {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        State::serialize(self, serializer)
    }
}

impl<'de> Deserialize<'de> for State {
    /// The fields as saved, then [`State::migrate`].
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let mut state = State::deserialize(deserializer)?;
        if state.save_format > SAVE_FORMAT {
            return Err(serde::de::Error::custom(format!(
                "it was saved by a newer Reward Studio (save format {}; this version reads up \
                 to {SAVE_FORMAT})",
                state.save_format
            )));
        }
        state.migrate();
        Ok(state)
    }
}

impl State {
    /// The reward in use: the Python file when it is chosen and loaded, else the design.
    pub fn reward(&self) -> RewardSource {
        match (&self.python, self.use_python) {
            (Some(python), true) => RewardSource::Python(python.clone()),
            _ => RewardSource::from(self.design.clone()),
        }
    }

    /// A of the comparison: the pinned Python file, else the pinned design.
    pub fn reward_a(&self) -> Option<RewardSource> {
        match (&self.pinned_python, &self.pinned) {
            (Some(python), _) => Some(RewardSource::Python(python.clone())),
            (None, Some(design)) => Some(RewardSource::from(design.clone())),
            (None, None) => None,
        }
    }

    /// The Python file in use, when it is the reward.
    pub fn active_python(&self) -> Option<&PythonSource> {
        self.python.as_ref().filter(|_| self.use_python)
    }

    /// Move what an older save holds into today's fields: `track_stem` and `user_track`
    /// (0.1.0) become `track`, `preset` (a preset's name, `"link"` or a file's name)
    /// becomes `design_origin`.
    pub fn migrate(&mut self) {
        self.save_format = SAVE_FORMAT;
        let stem = std::mem::take(&mut self.legacy_track_stem);
        match self.legacy_user_track.take() {
            Some(LegacyUserTrack {
                drawn: Some(drawn), ..
            }) => self.track = TrackSource::Drawn { drawn },
            Some(LegacyUserTrack { file, json, .. }) => {
                self.track = TrackSource::File { name: file, json }
            }
            None => {
                if !stem.is_empty() {
                    self.track = TrackSource::Builtin { stem };
                }
            }
        }
        let preset = std::mem::take(&mut self.legacy_preset);
        if !preset.is_empty() {
            self.design_origin = if preset == "link" {
                DesignOrigin::Link
            } else if presets::preset(&preset).is_some() {
                DesignOrigin::Preset { name: preset }
            } else {
                DesignOrigin::File { name: preset }
            };
        }
    }
}

/// Where the design being edited came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "from", rename_all = "snake_case")]
pub enum DesignOrigin {
    /// A built-in preset, by name ("Reset to preset" goes back to it).
    Preset { name: String },
    /// A design file the user loaded.
    File { name: String },
    /// A share link.
    Link,
}

impl Default for DesignOrigin {
    fn default() -> Self {
        Self::Preset {
            name: DEFAULT_PRESET.to_owned(),
        }
    }
}

impl DesignOrigin {
    /// The preset's name, when the design started from one.
    pub fn preset(&self) -> Option<&str> {
        match self {
            Self::Preset { name } => Some(name),
            _ => None,
        }
    }

    /// As the preset picker shows it.
    pub fn label(&self) -> &str {
        match self {
            Self::Preset { name } | Self::File { name } => name,
            Self::Link => "link",
        }
    }
}

impl Default for State {
    fn default() -> Self {
        Self {
            save_format: SAVE_FORMAT,
            track: TrackSource::default(),
            reverse: false,
            drop_duplicate_waypoints: false,
            view: TrackViewState::default(),
            design: presets::preset(DEFAULT_PRESET).expect("the default preset exists"),
            design_origin: DesignOrigin::default(),
            python: None,
            use_python: false,
            driver: DriverSettings::default(),
            action_space: ActionSpace::default(),
            race: crate::deepracer::objects::Race::default(),
            show_export: false,
            traces: vec![TraceKind::default()],
            drawn: DrawnTrack::default(),
            editing: false,
            editor_view: TrackViewState::default(),
            editor_frame_m: DEFAULT_FRAME_M,
            pinned: None,
            pinned_python: None,
            replaced_python: None,
            unpack_limit_mib: DEFAULT_UNPACK_LIMIT_MIB,
            compare_mode: CompareMode::default(),
            trail_by_difference: false,
            show_paper: false,
            show_audit: false,
            show_bundle: false,
            bundle: Default::default(),
            action_fit: ActionFitSettings::default(),
            show_run: true,
            legacy_track_stem: String::new(),
            legacy_user_track: None,
            legacy_preset: String::new(),
        }
    }
}

pub const DEFAULT_PRESET: &str = "paper";

/// How an action space is fitted to the racing line (`action-space --from-raceline`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ActionFitSettings {
    /// Discrete actions (2–30).
    pub actions: usize,
    /// Continuous ranges instead of discrete actions.
    pub continuous: bool,
    /// The fastest command the line may use (m/s).
    pub top_speed_mps: f64,
}

impl Default for ActionFitSettings {
    fn default() -> Self {
        Self {
            actions: 15,
            continuous: false,
            top_speed_mps: crate::deepracer::MAX_SPEED_MPS,
        }
    }
}

impl ActionFitSettings {
    /// The fit these settings ask for.
    pub fn fit(&self) -> crate::drivers::racing_line::ActionFit {
        crate::drivers::racing_line::ActionFit::new(self.continuous, self.actions)
    }
}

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
    /// The racing-line driver's look-ahead and the share of the grip it corners at.
    pub racing_line_lookahead_m: f64,
    pub racing_line_grip_share: f64,
    /// Pure pursuit steers into the free lane round boxes and bots; off, it drives the centre
    /// line through them (and crashes).
    pub plan_round_objects: bool,
}

impl DriverSettings {
    /// The driver these settings describe, when it is one the settings alone make (pure
    /// pursuit stands in for a replay without a log and a policy driver without a policy).
    pub fn spec(&self) -> DriverSpec {
        match self.kind {
            DriverKind::Greedy => DriverSpec::Greedy {
                horizon_steps: self.greedy_horizon_steps,
            },
            DriverKind::RacingLine => DriverSpec::RacingLine {
                lookahead_m: self.racing_line_lookahead_m,
                grip_share: self.racing_line_grip_share,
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
                avoid_objects: self.plan_round_objects,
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
            racing_line_lookahead_m: crate::drivers::racing_line::DEFAULT_LOOKAHEAD_M,
            racing_line_grip_share: crate::raceline::DEFAULT_GRIP_SHARE,
            plan_round_objects: true,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DriverKind {
    #[default]
    PurePursuit,
    Greedy,
    /// Pure pursuit on the racing line at its speed profile (the reference lap).
    RacingLine,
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

/// A user's track as 0.1.0 saved it (our JSON track, and the drawing it came from).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegacyUserTrack {
    /// The file it came from.
    pub file: String,
    pub json: String,
    /// The drawing it was made from, when it was drawn in the editor (links then carry the
    /// control points instead of the polylines).
    #[serde(default)]
    pub drawn: Option<DrawnTrack>,
}

/// Which trajectory A is scored on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompareMode {
    /// B's trajectory, scored by A as well: only the reward differs.
    #[default]
    SameTrajectory,
    /// Each design's own driver run (a greedy or trained driver drives differently for a
    /// different reward; pure pursuit and replays do not).
    OwnTrajectories,
}

/// Zoom and pan of the track view, persisted with the rest of the state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrackViewState {
    /// Magnification relative to "fit the whole track": 1 = fit.
    pub zoom: f64,
    /// How far the view centre is moved from the track's centre, in metres.
    pub pan_m: DVec2,
    pub show_waypoints: bool,
    /// What colours the centre line.
    pub centre_colour: CentreColour,
    /// Mark the pure-pursuit look-ahead point of the car shown.
    pub show_lookahead: bool,
    /// Draw the racing line, coloured by its speed.
    pub show_racing_line: bool,
    /// A loaded run's heatmap layer over the road, or none.
    pub heatmap: Option<crate::analysis::run::HeatLayer>,
    /// A click on the road places a box there, a right-click on one removes it, and a drag
    /// moves it (object avoidance with fixed positions).
    pub placing_boxes: bool,
    /// Where a drag that carries a box started (world m), while it lasts.
    #[serde(skip)]
    pub box_drag_m: Option<DVec2>,
    /// The reward landscape's layer over the road, and its speed and heading.
    pub landscape: LandscapeView,
}

/// The reward landscape's layer: what one step pays over the track.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LandscapeView {
    pub shown: bool,
    /// The probes' speed (m/s); `None`: the action space's top speed.
    pub speed_mps: Option<f64>,
    /// The car's heading against the centre line (degrees, + = left).
    pub heading_offset_deg: f64,
}

impl Default for LandscapeView {
    fn default() -> Self {
        Self {
            shown: false,
            speed_mps: None,
            heading_offset_deg: 0.0,
        }
    }
}

impl LandscapeView {
    /// The landscape's settings in `space` (the speed clamped to its range).
    pub fn settings(
        &self,
        space: &crate::deepracer::action_space::ActionSpace,
    ) -> crate::analysis::landscape::LandscapeSettings {
        let (low, high) = (space.min_speed_mps(), space.max_speed_mps());
        crate::analysis::landscape::LandscapeSettings {
            speed_mps: self.speed_mps.unwrap_or(high).clamp(low, high),
            heading_offset_deg: self.heading_offset_deg.clamp(-90.0, 90.0),
            ..Default::default()
        }
    }
}

impl Default for TrackViewState {
    fn default() -> Self {
        Self {
            zoom: 1.0,
            pan_m: DVec2::ZERO,
            show_waypoints: true,
            centre_colour: CentreColour::Plain,
            show_lookahead: true,
            show_racing_line: false,
            heatmap: None,
            placing_boxes: false,
            box_drag_m: None,
            landscape: LandscapeView::default(),
        }
    }
}

/// An overlay along the centre line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentreColour {
    #[default]
    Plain,
    /// |κ| of the design's curvature estimator, white (straight) to red (the sharpest turn).
    Curvature,
    /// Straight (|κ| below the design's segment threshold) in blue, curve in orange.
    Segments,
}

impl TrackViewState {
    pub const MIN_ZOOM: f64 = 0.2;
    pub const MAX_ZOOM: f64 = 40.0;

    pub fn fit(&mut self) {
        self.zoom = 1.0;
        self.pan_m = DVec2::ZERO;
    }
}

/// What a plot beside the reward plot shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TraceKind {
    #[default]
    Curvature,
    Speed,
    Steering,
    Progress,
    DistanceFromCentre,
    /// The discounted return G_t along the episode.
    Return,
    /// The next object ahead: its gap along the centre line and its offset from it.
    NextObject,
}

/// The area a new drawing starts on (min x, min y, max x, max y): 14 × 10 m, about the size
/// of a DeepRacer track's mat.
pub const DEFAULT_FRAME_M: [f64; 4] = [-1.0, -1.0, 13.0, 9.0];
