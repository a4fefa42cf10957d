# Idempotent set-up steps shared by scripts/serve.sh and scripts/test.sh. Source it; each
# `ensure_*` installs what is missing on a fresh machine and does nothing when it is there.
#
# Pins: wasm-bindgen-cli must equal the `wasm-bindgen` pin in Cargo.toml (the generated JS glue
# and the module must come from one version). wasm-pack 0.15.1 is the newest that builds with
# this machine's toolchain.

set -euo pipefail

WASM_BINDGEN_VERSION="0.2.130"
WASM_PACK_VERSION="0.15.1"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SITE_DIR="$ROOT/target/site"
export PATH="$HOME/.cargo/bin:$PATH"

step() { printf '\n\033[1m== %s\033[0m\n' "$*"; }

ensure_wasm_target() {
    if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
        step "installing the wasm32-unknown-unknown target"
        rustup target add wasm32-unknown-unknown
    fi
}

ensure_wasm_bindgen() {
    if ! wasm-bindgen --version 2>/dev/null | grep -q " $WASM_BINDGEN_VERSION\$"; then
        step "installing wasm-bindgen-cli $WASM_BINDGEN_VERSION (about 6 minutes)"
        # Without --locked: its lock file names a crate version the registry no longer has.
        cargo install wasm-bindgen-cli --version "$WASM_BINDGEN_VERSION" --force
    fi
}

ensure_wasm_pack() {
    if ! wasm-pack --version 2>/dev/null | grep -q " $WASM_PACK_VERSION\$"; then
        step "installing wasm-pack $WASM_PACK_VERSION (about 5 minutes)"
        cargo install wasm-pack --version "$WASM_PACK_VERSION" --force
    fi
}

ensure_rust_components() {
    if ! cargo fmt --version >/dev/null 2>&1; then rustup component add rustfmt; fi
    if ! cargo clippy --version >/dev/null 2>&1; then rustup component add clippy; fi
}

ensure_chromium() {
    if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
        step "installing Debian chromium and chromium-driver"
        apt-get update -q
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver
    fi
}

ensure_node_packages() {
    if [ ! -d "$ROOT/web/node_modules/playwright-core" ] || [ ! -d "$ROOT/web/node_modules/pngjs" ] \
        || [ ! -f "$ROOT/web/node_modules/pyodide/pyodide.asm.wasm" ]; then
        step "installing the npm packages: Pyodide for the site, Playwright for the end-to-end test"
        (cd "$ROOT/web" && npm ci --no-audit --no-fund)
    fi
}

ensure_python_packages() {
    if ! python3 -c 'import numpy, flake8, autoflake, autopep8' 2>/dev/null; then
        step "installing the Python packages the checks use (tests/python/requirements.txt)"
        python3 -m pip install --quiet --disable-pip-version-check -r "$ROOT/tests/python/requirements.txt"
    fi
}

# Pure-Python wheels the site's Pyodide unpacks for the validator's check and the fixer.
PYTHON_WHEELS="flake8==7.3.0 pyflakes==3.4.0 pycodestyle==2.14.0 mccabe==0.7.0 autoflake==2.4.0 autopep8==2.3.2"
WHEELS_DIR="$ROOT/target/wheels"

ensure_python_wheels() {
    if [ "$(ls "$WHEELS_DIR"/*.whl 2>/dev/null | wc -l)" -ne 6 ]; then
        step "downloading the validator's and the fixer's wheels for the site (PyPI)"
        rm -rf "$WHEELS_DIR"
        # shellcheck disable=SC2086
        python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
            --dest "$WHEELS_DIR" $PYTHON_WHEELS
    fi
}

# Release wasm build plus JS bindings, into target/site with index.html.
build_web() {
    ensure_wasm_target
    ensure_wasm_bindgen
    step "building the web app (release wasm)"
    (cd "$ROOT" && cargo build --release --locked --target wasm32-unknown-unknown --lib)
    rm -rf "$SITE_DIR"
    mkdir -p "$SITE_DIR"
    wasm-bindgen --target web --no-typescript --out-dir "$SITE_DIR" \
        "$ROOT/target/wasm32-unknown-unknown/release/reward_studio.wasm"
    cp "$ROOT/index.html" "$SITE_DIR/"
    # Python rewards: the worker and Pyodide (npm `pyodide`, pinned in web/package.json), from
    # the site's own origin; the page loads them only when a Python reward is first used.
    ensure_node_packages
    cp "$ROOT/web/python_worker.mjs" "$SITE_DIR/"
    mkdir -p "$SITE_DIR/pyodide"
    local f
    for f in pyodide.mjs pyodide.asm.mjs pyodide.asm.wasm python_stdlib.zip pyodide-lock.json; do
        cp "$ROOT/web/node_modules/pyodide/$f" "$SITE_DIR/pyodide/"
    done
    # The validator's flake8 and the fixer, as pure-Python wheels from PyPI (the versions the
    # DeepRacer-on-AWS validator runs), unpacked into Pyodide when first asked for.
    ensure_python_wheels
    mkdir -p "$SITE_DIR/pyodide/wheels"
    cp "$WHEELS_DIR"/*.whl "$SITE_DIR/pyodide/wheels/"
    (cd "$SITE_DIR/pyodide/wheels" && ls *.whl | python3 -c 'import json, sys; print(json.dumps(sys.stdin.read().split()))' > index.json)
    local wasm="$SITE_DIR/reward_studio_bg.wasm"
    local raw gz
    raw=$(stat -c %s "$wasm")
    gz=$(gzip -9 -c "$wasm" | wc -c)
    awk -v f="$wasm" -v r="$raw" -v g="$gz" \
        'BEGIN { printf "web build: %s (%.2f MB raw, %.2f MB gzip -9)\n", f, r / 1e6, g / 1e6 }' 
}
