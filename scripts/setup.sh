# Idempotent set-up steps shared by scripts/serve.sh and scripts/test.sh. Source it; each
# `ensure_*` installs what is missing on a fresh machine and does nothing when it is there.
#
# Pins: wasm-bindgen-cli must equal the `wasm-bindgen` pin in Cargo.toml (the generated JS glue
# and the module must come from one version); its wasm-bindgen-test-runner runs the wasm tests.

set -euo pipefail

WASM_BINDGEN_VERSION="0.2.130"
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
    if ! python3 -c 'import numpy, flake8, autoflake, autopep8, shapely, scipy' 2>/dev/null; then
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

# Cargo for wasm32 with clippy's driver linting our crate beside rustc's compile (the wrapper is
# in cargo's fingerprint: the web build and the wasm tests must both use it to share the lib).
wasm_cargo() {
    RUSTC_WORKSPACE_WRAPPER="$ROOT/scripts/clippy-beside-rustc.sh" cargo "$@"
}

# The web build: the wasm module (the `web` profile of Cargo.toml: dependencies optimised for
# size), its JS bindings without the debugging names (1.4 MB raw, 0.3 MB brotli; a panic
# still prints its message and place), the page, the Python worker, Pyodide and the wheels,
# and a brotli and a gzip copy of every text and wasm file — a self-contained static folder,
# `target/site`, with relative URLs only (docs/publishing.md).
# What the site takes of npm's `pyodide` package.
PYODIDE_FILES=(pyodide.mjs pyodide.asm.mjs pyodide.asm.wasm python_stdlib.zip pyodide-lock.json)

build_web() {
    ensure_wasm_target
    ensure_wasm_bindgen
    ensure_node_packages
    step "building the web app (wasm, the web profile)"
    # Pyodide's files do not depend on the module: their brotli and gzip siblings go into the
    # compression cache while cargo compiles (brotli 11 of pyodide.asm.wasm is ~40 s of one
    # core, which the compile leaves idle at times), and the precompress step below finds them
    # there. Quietly: should it fail, that step compresses them itself.
    local f pyodide=()
    for f in "${PYODIDE_FILES[@]}"; do pyodide+=("$ROOT/web/node_modules/pyodide/$f"); done
    node "$ROOT/web/compress.mjs" --warm "$ROOT/target/compressed" "${pyodide[@]}" \
        > /dev/null 2>&1 &
    local warming=$!
    # Clippy checks our crate beside the compile (scripts/clippy-beside-rustc.sh): its
    # warnings show here, and scripts/test.sh fails on them.
    (cd "$ROOT" && wasm_cargo build --profile web --locked --target wasm32-unknown-unknown --lib) \
        || { wait "$warming"; return 1; }
    wait "$warming" || true
    rm -rf "$SITE_DIR"
    mkdir -p "$SITE_DIR"
    wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section \
        --out-dir "$SITE_DIR" "$ROOT/target/wasm32-unknown-unknown/web/reward_studio.wasm"
    cp "$ROOT/index.html" "$ROOT/web/boot.mjs" "$SITE_DIR/"
    # The built-in tracks but the default one (which the module embeds), fetched when first used.
    mkdir -p "$SITE_DIR/tracks"
    cp "$ROOT"/tracks/*.npy "$SITE_DIR/tracks/"
    # GitHub Pages: serve the folder as it is (no Jekyll).
    touch "$SITE_DIR/.nojekyll"
    # Python rewards: Pyodide (npm `pyodide`, pinned in web/package.json; the worker's own script
    # is in the module, src/python/pyodide.rs), from
    # the site's own origin; the page loads them only when a Python reward is first used.
    mkdir -p "$SITE_DIR/pyodide"
    cp "${pyodide[@]}" "$SITE_DIR/pyodide/"
    # The validator's flake8 and the fixer, as pure-Python wheels from PyPI (the versions the
    # DeepRacer-on-AWS validator runs), unpacked into Pyodide when first asked for.
    ensure_python_wheels
    mkdir -p "$SITE_DIR/pyodide/wheels"
    cp "$WHEELS_DIR"/*.whl "$SITE_DIR/pyodide/wheels/"
    (cd "$SITE_DIR/pyodide/wheels" && ls *.whl | python3 -c 'import json, sys; print(json.dumps(sys.stdin.read().split()))' > index.json)
    step "precompressing the site (brotli 11 and gzip -9, each file once: target/compressed)"
    node "$ROOT/web/compress.mjs" "$SITE_DIR" --cache "$ROOT/target/compressed" \
        --json "$ROOT/target/site-sizes.json"
    page_weight
}

# What a first visit downloads before the first frame — the page, its boot script, the JS glue
# and the module — raw, gzip -9 and brotli 11 (from the siblings compress.mjs wrote).
# `page_weight BUDGET` (the test command, after build_web printed the sizes) prints the first
# visit's total only and fails when it passes BUDGET bytes of brotli.
page_weight() {
    python3 - "$ROOT/target/site-sizes.json" "${1:-}" <<'PY'
import json, sys
sizes = {s["file"]: s for s in json.load(open(sys.argv[1]))}
first = ["index.html", "boot.mjs", "reward_studio.js", "reward_studio_bg.wasm"]
mb = lambda n: f"{n / 1e6:.2f} MB"
budget = int(sys.argv[2]) if sys.argv[2] else None
for f in first if budget is None else []:
    s = sizes[f]
    print(f"page weight: {f}: {mb(s['raw'])} raw, {mb(s['gzip'])} gzip -9, {mb(s['brotli'])} brotli 11")
total = {k: sum(sizes[f][k] for f in first) for k in ("raw", "gzip", "brotli")}
print(f"page weight: first visit {mb(total['raw'])} raw, {mb(total['gzip'])} gzip, {mb(total['brotli'])} brotli")
pyodide = [s for f, s in sizes.items() if f.startswith("pyodide/")]
if budget is None:
    print(f"page weight: Pyodide, fetched with the first Python reward: "
          f"{mb(sum(s['brotli'] for s in pyodide))} brotli of the compressed files")
else:
    if total["brotli"] > budget:
        sys.exit(f"page weight: {total['brotli']} bytes of brotli pass the budget of {budget}")
    print(f"page weight: within the budget of {mb(budget)} brotli")
PY
}
