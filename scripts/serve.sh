#!/usr/bin/env bash
# Build the web app and serve it on 127.0.0.1 (installs the wasm target and the pinned
# wasm-bindgen CLI when missing). Usage: scripts/serve.sh [PORT]   (default 8080)
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
PORT="${1:-8080}"
build_web
step "serving"
exec python3 "$ROOT/web/serve.py" --dir "$SITE_DIR" --port "$PORT"
