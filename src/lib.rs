//! Reward Studio: design a DeepRacer reward function by hand and see it work.
//!
//! The crate is a pure core (track geometry, DeepRacer semantics) that knows nothing of egui or
//! the browser, with the [`app`] (egui) on top, a thin native entry point in `main.rs` and a
//! thin web entry point in [`web`].

pub mod action_space;
pub mod calibration;
pub mod car;
pub mod catalog;
pub mod drawn_track;
pub mod driver;
pub mod experiment;
pub mod export;
pub mod figures;
pub mod geometry;
pub mod lesson;
pub mod math;
pub mod nn;
pub mod npy;
pub mod params;
pub mod policy;
pub mod polygon;
pub mod polyline;
pub mod replay;
pub mod reward;
pub mod rng;
pub mod samples;
pub mod share;
pub mod simtrace;
pub mod simulator;
pub mod spline;
pub mod track;
pub mod track_file;
pub mod train;

pub mod app;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
pub mod figure_png;

#[cfg(target_arch = "wasm32")]
pub mod web;

pub use app::RewardStudioApp;
