//! Inputs from strangers (issue 38): files and links built from what the loaders accept, each
//! of which once panicked, ran away with memory or froze the app. Every test here failed before
//! its fix; each now asserts the error a user reads, naming the file and the value. The inputs
//! that panicked are in `tests/common/untrusted_inputs.rs`, checked in the browser too.
#![cfg(not(target_arch = "wasm32"))]

use reward_studio::deepracer::run::{MAX_WORKER_PREFIXES, split_by_worker};
use reward_studio::deepracer::simtrace::SkippedLine;

use crate::untrusted_inputs;

#[test]
fn a_huge_episode_number_is_refused_not_a_capacity_overflow() {
    untrusted_inputs::a_huge_episode_number_is_refused_not_a_capacity_overflow();
}

#[test]
fn a_track_of_three_rows_once_its_duplicate_is_dropped_is_an_error() {
    untrusted_inputs::a_track_of_three_rows_once_its_duplicate_is_dropped_is_an_error();
}

#[test]
fn a_track_of_200000_rows_is_refused_with_the_limit_and_10000_load() {
    untrusted_inputs::a_track_of_200000_rows_is_refused_with_the_limit_and_10000_load();
}

#[test]
fn a_row_far_off_the_track_is_outside_the_heatmap_not_an_overflow() {
    untrusted_inputs::a_row_far_off_the_track_is_outside_the_heatmap_not_an_overflow();
}

#[test]
fn a_npy_header_that_declares_four_gib_is_truncated() {
    untrusted_inputs::a_npy_header_that_declares_four_gib_is_truncated();
}

fn trace_line(prefix: &str, step: usize) -> String {
    format!(
        "{prefix} | SIM_TRACE_LOG:0,{step},3.0,0.7,0.0,0.0,1.0,0,1.0,False,True,{step}.0,1,17.7,\
         {step}.0,in_progress,0.0\n"
    )
}

/// A log whose every line carries its own prefix: each prefix was a worker found by a linear
/// search (O(lines²)). Now a map finds them, and past 64 prefixes the lines are counted and
/// reported, not made into workers.
#[test]
fn a_log_of_a_different_prefix_on_every_line_is_split_into_at_most_64_workers() {
    let text: String = (0..20_000)
        .map(|k| trace_line(&format!("node-{}", base26(k)), 1))
        .collect();
    let workers = split_by_worker(&text).unwrap();
    assert_eq!(workers.len(), MAX_WORKER_PREFIXES);
    let skipped: Vec<&SkippedLine> = workers.iter().flat_map(|w| &w.log.skipped).collect();
    assert_eq!(skipped.len(), 1);
    assert_eq!(
        skipped[0].to_string(),
        "line 65: this line and 19935 more carry a line prefix after the first 64 (one worker \
         each): skipped"
    );
}

/// Prefixes as letters: `worker_key` leaves out tokens that are mostly digits.
fn base26(mut k: usize) -> String {
    let mut out = String::new();
    loop {
        out.push((b'a' + (k % 26) as u8) as char);
        k /= 26;
        if k == 0 {
            return out;
        }
    }
}

/// A worker whose every line is malformed vanished without a word when another parsed.
#[test]
fn a_worker_whose_every_line_is_malformed_is_reported() {
    let good = trace_line("robomaker-a", 1);
    let bad = "robomaker-b | SIM_TRACE_LOG:0,1,3.0,oops,0.0,0.0,1.0,0,1.0,False,True,1.0,1,\
               17.7,1.0,in_progress,0.0\n";
    let workers = split_by_worker(&[good.as_str(), bad].concat()).unwrap();
    assert_eq!(workers.len(), 1);
    assert_eq!(
        workers[0]
            .log
            .skipped
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>(),
        [
            "line 2: Y is \"oops\", expected a finite number (of the worker \"robomaker-b |\", \
          none of whose step lines reads)"
        ]
    );
}
