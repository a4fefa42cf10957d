//! Reward Studio: design a DeepRacer reward function by hand and see it work.
//!
//! # The layer map
//!
//! Each folder of `src/` is a layer. A layer uses only the layers below it, never one beside
//! or above it; `tests/suite/source.rs` (`every_import_runs_down_the_layer_map`) reads every `crate::` path in `src/` and fails on an edge
//! that runs up this map. From the bottom:
//!
//! | layer | what it holds |
//! |---|---|
//! | [`util`] | one implementation of `sin`, `exp`… on every target, a seeded RNG, `.npy` files |
//! | [`geom`] | plane geometry: segments, polylines, polygons, the closed spline |
//! | [`track`] | a validated track, the built-in catalogue, track files, drawn tracks |
//! | [`deepracer`] | DeepRacer's side: the `params` dict, action spaces, simtrace logs, step time and command limits |
//! | [`raceline`] | the racing line: minimum-curvature and minimum-time lines, their speed profile and lap time |
//! | [`reward`] | the paper's formulas, curvature, AWS samples, the design document and its engine |
//! | [`sim`] | the calibrated car, episodes as DeepRacer runs them, the `Driver` trait, log replay, calibration |
//! | [`policy`] | a learned policy: its observation, its network, the policy as a driver |
//! | [`drivers`] | pure pursuit, greedy, recorded actions; `DriverSpec`, the one way from settings to a driver |
//! | [`train`] | CEM and PPO trainers, the network, the design experiment |
//! | [`analysis`], [`export`] | the lesson and the paper's figures; `reward_function.py`, the validator's rules, share links |
//! | [`python`] | a user's own `reward_function.py` run by a real CPython: a `python3` worker process natively, Pyodide in a Web Worker in the browser |
//! | [`app`], `cli` | the egui app; the command-line interface (native only) |
//! | `web` | the wasm entry point: starts the app on the page's canvas and hands the page a handle |
//!
//! Everything below [`python`] is the pure core: it knows nothing of egui, processes, the
//! browser or the file system's paths beyond what a caller hands it. [`python`] is where a
//! process or a Web Worker runs the user's Python, behind the core's reward traits. The entry points stay thin: `main.rs`
//! (desktop app and CLI) and `web` (the wasm start function and the page's handle).

pub mod util;

pub mod geom;

pub mod track;

pub mod deepracer;

pub mod raceline;

pub mod reward;

pub mod sim;

pub mod policy;

pub mod drivers;

pub mod train;

pub mod analysis;
pub mod export;

pub mod python;

pub mod app;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(target_arch = "wasm32")]
pub mod web;

pub use app::RewardStudioApp;
