//! The Reward Studio user interface (egui). Depends on the pure core; nothing in the core
//! depends on this module.
//!
//! Shape (after egui_demo_app and rerun's viewer): one persisted [`State`] (`state.rs`);
//! panels (`panels/`, `canvas/`) draw from it and push [`Command`]s (`command.rs`), which
//! `apply.rs` carries out after the frame; each handler says what it changed, and `live/mod.rs`
//! alone knows what is derived from what and recomputes it. Files, logs and links are in `io/`.
//! [`RewardStudioApp`] is `studio.rs`; the work a frame moves on (downloads, logs, Python,
//! training, a run's analysis) is `work.rs`, called from eframe's `App::logic`. This file only
//! names the rooms: nothing inside `app/` imports from it.

mod apply;
pub mod canvas;
pub mod code_offer;
mod command;
pub mod fonts;
mod history;
pub mod io;
mod layout;
pub mod live;
mod message;
pub mod panels;
mod state;
mod studio;
mod work;

pub use command::Command;
pub use io::log_job::LoadedLog;
pub use layout::{EDITOR_LINE_REFRESH_SECS, EDITOR_LINE_SETTLE_SECS, editor_line_wait_secs};
pub use live::LoadedTrack;
pub use message::Message;
pub use state::{
    APP_NAME, ActionFitSettings, CompareMode, DEFAULT_PRESET, DesignOrigin, DriverKind,
    DriverSettings, LandscapeView, LegacyUserTrack, STORAGE_KEY, SpeedPlanKind, State,
    UNREADABLE_SAVE_FILE, UNREADABLE_STORAGE_KEY,
};
pub use studio::RewardStudioApp;
