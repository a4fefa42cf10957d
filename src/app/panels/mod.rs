//! The panels, one file each: they draw from the state and push [`Command`](crate::app::command::Command)s.

pub mod audit_view;
pub mod bundle_view;
pub mod code_offer;
pub mod code_panel;
pub mod compare;
pub mod designer;
pub mod driver_panel;
pub mod episode;
pub mod export_panel;
pub mod paper_view;
pub mod playback;
pub mod plot_panel;
pub mod race_panel;
pub mod run_view;
pub mod side_panel;
pub mod top_bar;
pub mod training;

use crate::app::history::UndoState;
use crate::app::io::log_job::LoadedLog;
use crate::app::live::Live;
use crate::app::state::State;
use crate::drivers::racing_line::LineActions;

/// What the left panel's sections draw from: the state, what is derived from it, the inputs
/// held in memory, and whether the design has a change to undo.
pub struct PanelContext<'a> {
    pub state: &'a State,
    pub live: &'a Live,
    /// A log loaded for replay (or a whole run).
    pub log: Option<&'a LoadedLog>,
    /// The file name of the loaded policy.
    pub loaded_policy: Option<&'a str>,
    /// Of the design.
    pub undo: UndoState,
}

impl PanelContext<'_> {
    /// The fit to the racing line that made the action space in use, if one did.
    pub fn fitted(&self) -> Option<&LineActions> {
        self.live
            .fitted_actions
            .as_ref()
            .filter(|fit| fit.space == self.state.action_space)
    }
}
