"""CPython check of `reward-studio score`: the params it rebuilds from a real DRfC log, fed to the
very reward_function.py that produced the log, give the logged reward on every row, and the
reward our engine wrote equals what CPython computes.

Usage: python3 tests/python/check_score.py PATH/TO/reward-studio
"""
import importlib.util
import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
LOGS = ROOT.parent / "shared" / "logs"


def main():
    binary = sys.argv[1]
    spec = importlib.util.spec_from_file_location("drfc_reward", LOGS / "drfc-reward_function.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    log = LOGS / "drfc-training-simtrace-2-iteration.csv"
    out = subprocess.run(
        [binary, "score", "--track", "reinvent_base", "--preset", "centerline", "--log", str(log)],
        check=True,
        capture_output=True,
        text=True,
    )
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    logged = [row.split(",") for row in log.read_text().splitlines()[1:]]
    failures = []
    if len(lines) != len(logged):
        failures.append(f"{len(lines)} scored rows for {len(logged)} logged rows")
    for k, (scored, row) in enumerate(zip(lines, logged)):
        params = scored["params"]
        params["waypoints"] = [tuple(w) for w in params["waypoints"]]
        status = row[15]
        if status == "prepare":
            if scored["reward"] != 0.0:
                failures.append(f"row {k}: prepare row scored {scored['reward']}")
            continue
        python_reward = module.reward_function(params)
        if python_reward != scored["reward"]:
            failures.append(f"row {k}: CPython {python_reward!r}, reward-studio {scored['reward']!r}")
        if python_reward != float(row[8]):
            failures.append(f"row {k}: CPython {python_reward!r}, logged {row[8]}")
        if not isinstance(params["steps"], float) or params["steps"] != float(row[1]):
            failures.append(f"row {k}: steps {params['steps']!r}, logged {row[1]}")
    for f in failures[:20]:
        print("FAIL", f)
    print(f"check_score: {len(lines)} rows of {log.name} re-scored, {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
