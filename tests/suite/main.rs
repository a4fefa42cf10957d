//! Every native integration test, as modules of one test binary: the crate is linked once for
//! all of them rather than once per file. (The browser tests are `tests/web.rs`, built for
//! wasm32 alone.)
#![cfg(not(target_arch = "wasm32"))]

#[path = "../common/boxes_training.rs"]
mod boxes_training;
#[path = "../common/cross_target.rs"]
mod cross_target;
#[path = "../common/raceline_check.rs"]
mod raceline_check;
#[path = "../common/untrusted_inputs.rs"]
mod untrusted_inputs;

mod audit;
mod bots;
mod bundle;
mod calibration;
mod cli;
mod fuzz;
mod logs;
mod object_keys;
mod objects;
mod properties;
mod python;
mod race_keys;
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
