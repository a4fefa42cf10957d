"""CPython check of `--python FILE`: every community reward in ../shared/rewards, run by
reward-studio (its python3 worker) on a pure-pursuit lap of re:Invent 2018 and on `score` of
the console evaluation log, pays on every called step exactly (bit for bit) what CPython pays
when the very same file is imported here on its own — one module for the run, fed the params
dicts reward-studio wrote, in order.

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
                    params = line["params"]
                    params["waypoints"] = [tuple(w) for w in params["waypoints"]]
                    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        expected = float(module.reward_function(params))
                    calls += 1
                    if expected != line["reward"]:
                        failures.append(
                            f"{reward.name} {label} call {k}: CPython {expected!r}, "
                            f"reward-studio {line['reward']!r}")
    for f in failures[:20]:
        print("FAIL", f)
    print(f"check_python_rewards: {len(files)} files, {calls} calls compared, "
          f"{len(failures)} failure(s)")
    sys.exit(1 if failures or len(files) != 6 else 0)


if __name__ == "__main__":
    main()
