#!/usr/bin/env bash
# Run every test, installing what is missing on a fresh machine first:
#   fmt, clippy -D warnings (native with the test build, wasm beside the web build's compile),
#   native unit/integration/doc tests (incl. egui_kittest UI tests) and each bench once, Python
#   checks, the web build with its page-weight budget, wasm tests in headless Chromium
#   (wasm-bindgen-test-runner), and an end-to-end run of the web build, served precompressed from
#   its static folder, in headless Chromium (Playwright).
# Nothing is skipped: a missing tool is installed, and any failure stops the run with non-zero exit.
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$ROOT"
started=$(date +%s)
timings=()
timed() {
    local name="$1"
    shift
    step "$name"
    local t0
    t0=$(date +%s)
    "$@"
    timings+=("$(printf '%-34s %4ds' "$name" "$(($(date +%s) - t0))")")
}

step "set-up (installs only what is missing)"
ensure_rust_components
ensure_wasm_target
ensure_wasm_bindgen
ensure_chromium
ensure_node_packages
ensure_python_packages

timed "cargo fmt --check" cargo fmt --all -- --check
# Clippy natively lints the crate while it is built for the tests: `cargo clippy` runs clippy's
# driver as the workspace's compiler wrapper in check mode, which compiles every dependency a
# second time (metadata only, ~470 units); here the same driver is the wrapper of the test build
# (`CLIPPY_ARGS` is how `cargo clippy` hands it `-D warnings`), so the dependencies are compiled
# once and our crate's targets are linted and built in one pass. All targets, as `cargo clippy
# --all-targets` lints them: the benches are built in test mode too. The tests run as fast,
# within the noise (docs/measurements.md, "Test run times", 2026-12-21).
clippy_driver=$(command -v clippy-driver) || { echo "clippy-driver not found" >&2; exit 1; }
with_clippy() {
    RUSTC_WORKSPACE_WRAPPER="$clippy_driver" \
        CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__" "$@"
}
timed "clippy (native) + test build" with_clippy cargo test --locked --all-targets --no-run
native_tests() {
    with_clippy cargo test --locked
    # Every benchmark once: without `--bench` on its command line criterion runs each a single
    # time (~7 s in all), so a bench that panics fails here, not when someone measures.
    with_clippy cargo test --locked --bench '*'
}
timed "native tests" native_tests
python_checks() {
    python3 -m flake8 --max-line-length 110 tests/python web/serve.py
    # The export's template as a file, with the validator's flags (its filled copies are
    # linted the same way by check_export.py).
    python3 -m flake8 --select=E,F --ignore=E5,E226,E261 src/export/reward_function.py
    python3 tests/python/check_tracks.py target/debug/reward-studio
    python3 tests/python/check_score.py target/debug/reward-studio
    # analyze: both whole runs' tables and lap times, recomputed from the archives.
    python3 tests/python/check_run.py target/debug/reward-studio
    # analyze under a 512 MiB address-space limit: archives that would unpack to 4 GiB and
    # more are refused with the unpack limit named.
    python3 tests/python/check_limits.py target/debug/reward-studio
    # simulate --race-type object-avoidance: every step's object keys recomputed with shapely.
    python3 tests/python/check_objects.py target/debug/reward-studio
    # --python FILE: the community rewards run by our worker pay what CPython pays, bit for bit.
    python3 tests/python/check_python_rewards.py target/debug/reward-studio
    python3 -m flake8 --max-line-length 110 src/python/worker.py src/python/object_keys.py
    python3 -m flake8 --select=E,F --ignore=E5,E226,E261 src/reward/aws_object_avoidance.py tests/data/object_keys
    # Exported reward_function.py: parity with the engine to 1e-9 on simulated and real traces,
    # adversarial inputs, flake8 with the validator's flags.
    python3 tests/python/check_export.py target/debug/reward-studio
    # web/serve.py: precompressed .br/.gz siblings sent with Content-Encoding when accepted.
    python3 tests/python/check_serve.py
}
timed "Python checks" python_checks
# The wasm code is linted as it is compiled (scripts/clippy-beside-rustc.sh, in build_web and
# the wasm tests): clippy's and rustc's warnings there fail the step, as `-D warnings` would.
# Cargo names a unit's warnings in a summary line, also when it replays them for a fresh one.
without_warnings() {
    local log warned=0
    log=$(mktemp)
    "$@" 2>&1 | tee "$log"
    # grep reads sed's output through a file descriptor, not a pipe: under pipefail, sed
    # killed by grep -q's early exit would fail the pipeline and hide a match.
    grep -q '^warning: `reward-studio` (.*) generated' <(sed 's/\x1b\[[0-9;]*m//g' "$log") && warned=1
    rm -f "$log"
    if ((warned)); then
        echo "warnings in the wasm build of reward-studio (above)" >&2
        return 1
    fi
}
timed "web build (and clippy, wasm32)" without_warnings build_web
# The first visit's brotli bytes (page, JS glue, module): 0.4.0 reached 1,487,983 (the
# built-in tracks fetched on first use, no RON, WebGL 2 through egui_glow rather than wgpu's
# WebGL path), the object-avoidance work of 0.6.0 (boxes, bots, the checker, the
# object terms and the race's target keys) 1,570,117, and the hand-off to real training (the
# bundle and its window, the audit before it) 1,622,036; plus 2 % (docs/measurements.md).
timed "page weight" page_weight 1654477
# In the web profile and through the same wrapper (it is in cargo's fingerprint), so the wasm
# tests reuse what the web build just compiled: only tests/web.rs is compiled and linked. cargo
# runs the test with wasm-bindgen-test-runner, which finds chromedriver in CHROMEDRIVER and
# reads ./webdriver.json for the Chromium binary and flags; the runner's limit for the whole
# run, WASM_BINDGEN_TEST_TIMEOUT, is in .cargo/config.toml, which `wasm-pack test` reads too
# (docs/testing.md).
wasm_tests() {
    CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
        CHROMEDRIVER=/usr/bin/chromedriver \
        wasm_cargo test --profile web --locked --target wasm32-unknown-unknown --test web \
        -- --nocapture
}
timed "wasm tests (headless Chromium)" without_warnings wasm_tests
timed "end-to-end (headless Chromium)" node web/e2e.mjs

step "all tests passed in $(($(date +%s) - started)) s"
printf '%s\n' "${timings[@]}"
