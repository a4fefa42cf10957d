//! Every native integration test, as modules of one test binary: the crate is linked once for
//! all of them rather than once per file. (The browser tests are `tests/web.rs`, built for
//! wasm32 alone.)
#![cfg(not(target_arch = "wasm32"))]

#[path = "../common/cross_target.rs"]
mod cross_target;
#[path = "../common/raceline_check.rs"]
mod raceline_check;

mod calibration;
mod cli;
mod logs;
mod properties;
mod python;
mod raceline;
mod reward;
mod reward_properties;
mod runs;
mod simulator;
mod source;
mod tracks;
mod train;
mod ui;
mod untrusted;
mod vendored;
