"""CPython check of `--python FILE`: every community reward in ../shared/rewards, run by
reward-studio (its python3 worker) on a pure-pursuit lap of re:Invent 2018 and on `score` of
the console evaluation log, pays on every called step exactly (bit for bit) what CPython pays
when the very same file is imported here on its own — one module for the run, fed the params
dicts reward-studio wrote, in order.

It also runs `audit --python FILE --landscape OUT` on each file: the audit's JSON holds every
behaviour with its figures, and each landscape probe pays what CPython pays when a fresh
module of the file is called on the probes' two steps in order, one module for the whole
landscape (within 1e-9; it is bit for bit).

Usage: python3 tests/python/check_python_rewards.py PATH/TO/reward-studio
"""
import contextlib
import importlib.util
import io
import json
import pathlib
import subprocess
import sys
import tempfile
import time
import warnings

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
LOG = SHARED / "logs" / "console-evaluation-simtrace-0-iteration.csv"


def fresh_module(path):
    spec = importlib.util.spec_from_file_location("customer_reward_function", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def traces(binary, reward, workdir):
    out = workdir / "trace.jsonl"
    subprocess.run(
        [binary, "simulate", "--track", "reinvent_base", "--python", str(reward), "--out", str(out)],
        check=True, capture_output=True, text=True,
    )
    yield "pure-pursuit lap", [json.loads(line) for line in out.read_text().splitlines()]
    scored = subprocess.run(
        [binary, "score", "--track", "reinvent_base", "--python", str(reward), "--log", str(LOG)],
        check=True, capture_output=True, text=True,
    )
    yield "score " + LOG.name, [json.loads(line) for line in scored.stdout.splitlines()]


AUDIT_KEYS = {"name", "return", "return_per_s", "return_per_m", "discounted_return", "steps",
              "lapped", "lap_time_s", "status"}


def call_quietly(module, params):
    """float(reward_function(params)) of the params reward-studio wrote (waypoints as tuples,
    as the simulator gives them), what the file prints and warns kept out of the way."""
    params["waypoints"] = [tuple(w) for w in params["waypoints"]]
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(module.reward_function(params))


def check_audit(binary, reward, workdir, failures):
    """The audit and landscape of one file; returns (probes compared, seconds)."""
    out = workdir / "landscape.jsonl"
    started = time.monotonic()
    report = json.loads(subprocess.run(
        [binary, "audit", "--track", "reinvent_base", "--python", str(reward), "--json",
         "--landscape", str(out), "--landscape-speed", "0.8", "--heading-offset", "-15"],
        check=True, capture_output=True, text=True,
    ).stdout)
    secs = time.monotonic() - started
    names = [b["name"] for b in report["behaviours"]]
    if sorted(names) != sorted(report["ranking"]) or len(names) < 10:
        failures.append(f"{reward.name} audit: ranking {report['ranking']} of {names}")
    for b in report["behaviours"]:
        if set(b) != AUDIT_KEYS:
            failures.append(f"{reward.name} audit: {b['name']} has keys {sorted(b)}")
    if "warnings" not in report or "fast_lap_tau" not in report:
        failures.append(f"{reward.name} audit: no warnings or fast_lap_tau")
    module = fresh_module(reward)
    probes = [json.loads(line) for line in out.read_text().splitlines()]
    for k, probe in enumerate(probes):
        call_quietly(module, probe["before"])
        expected = call_quietly(module, probe["params"])
        if abs(expected - probe["reward"]) > 1e-9 or probe["params"]["speed"] != 0.8:
            failures.append(f"{reward.name} landscape probe {k}: CPython {expected!r}, "
                            f"reward-studio {probe['reward']!r}")
    return len(probes), secs


def main():
    binary = sys.argv[1]
    failures = []
    calls = 0
    files = sorted((SHARED / "rewards").glob("*.py"))
    with tempfile.TemporaryDirectory() as tmp:
        for reward in files:
            for label, lines in traces(binary, reward, pathlib.Path(tmp)):
                module = fresh_module(reward)
                called = [line for line in lines if line["breakdown"] is not None]
                if not called:
                    failures.append(f"{reward.name} {label}: no called step")
                for k, line in enumerate(called):
                    expected = call_quietly(module, line["params"])
                    calls += 1
                    if expected != line["reward"]:
                        failures.append(
                            f"{reward.name} {label} call {k}: CPython {expected!r}, "
                            f"reward-studio {line['reward']!r}")
            probes, secs = check_audit(binary, reward, pathlib.Path(tmp), failures)
            print(f"  {reward.name}: audit and a landscape of {probes} probes in {secs:.2f} s "
                  f"(debug build)")
            calls += probes
    for f in failures[:20]:
        print("FAIL", f)
    print(f"check_python_rewards: {len(files)} files, {calls} calls compared, "
          f"{len(failures)} failure(s)")
    sys.exit(1 if failures or len(files) != 6 else 0)


if __name__ == "__main__":
    main()
