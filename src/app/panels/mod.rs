//! The panels, one file each: they draw from the state and push [`Command`](crate::app::Command)s.

pub mod code_offer;
pub mod code_panel;
pub mod compare;
pub mod designer;
pub mod driver_panel;
pub mod export_panel;
pub mod paper_view;
pub mod playback;
pub mod plot_panel;
pub mod run_view;
pub mod side_panel;
pub mod top_bar;
pub mod training;
