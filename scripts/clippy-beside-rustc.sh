#!/usr/bin/env bash
# The workspace's compiler wrapper for the wasm builds (`build_web` in scripts/setup.sh and the
# wasm tests): cargo runs `clippy-beside-rustc.sh RUSTC ARGS...` for this crate's targets only.
# The real compile is plain rustc, untouched; beside it clippy's driver checks the same target
# (metadata only, in a folder of its own) so that the wasm code is linted without compiling
# every dependency a second time in check mode, as `cargo clippy --target wasm32-unknown-unknown`
# did (docs/measurements.md, "Test run times", 2026-12-22). Clippy's messages reach cargo after
# the compile's, as the compile's own: cargo shows them, counts them in "generated N warnings"
# and replays them while the unit stays fresh. Lints warn here; scripts/test.sh fails on them.
set -uo pipefail

rustc="$1"
shift
crate_name=""
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
    if [[ "${args[i]}" == "--crate-name" ]]; then
        crate_name="${args[i + 1]:-}"
    fi
done
# Cargo's queries (`-vV`, `--print` with crate name `___`) and anything clippy cannot help.
clippy=$(command -v clippy-driver || true)
if [[ -z "$crate_name" || "$crate_name" == "___" || -z "$clippy" ]]; then
    exec "$rustc" "$@"
fi

# The check's arguments: metadata only, into a temporary folder, without the artifact
# notifications (cargo would take them for the real compile's) or a second future-incompat
# report.
check_dir=$(mktemp -d)
trap 'rm -rf "$check_dir"' EXIT
check_args=()
for ((i = 0; i < ${#args[@]}; i++)); do
    arg="${args[i]}"
    case "$arg" in
    --emit=*) check_args+=("--emit=metadata") ;;
    --out-dir) check_args+=("$arg" "$check_dir"); ((i++)) ;;
    --json=*) check_args+=("--json=diagnostic-rendered-ansi") ;;
    # An incremental folder is the real compile's alone (the web profile has none).
    -C) if [[ "${args[i + 1]:-}" == incremental=* ]]; then ((i++)); else check_args+=("$arg"); fi ;;
    -Cincremental=*) ;;
    *) check_args+=("$arg") ;;
    esac
done

"$clippy" "$rustc" "${check_args[@]}" 2>"$check_dir/messages" &
check_pid=$!
"$rustc" "$@"
compiled=$?
wait "$check_pid"
checked=$?
cat "$check_dir/messages" >&2
if ((compiled != 0)); then
    exit "$compiled"
fi
exit "$checked"
