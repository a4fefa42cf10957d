"""Independent check of `reward-studio analyze`: the per-iteration table, the evaluation's lap
times and the re-scored rewards of both whole runs in ../shared/logs/runs, recomputed here from
the archives with Python's tarfile, csv and json modules (and the rows `reward-studio score`
re-scores, which check_score.py proves against CPython).

Definitions (src/analysis/run.rs): an episode is a run of rows with one episode number; its
progress is the largest logged progress; a complete lap ends on `lap_complete`; its lap time is
the last tstamp less the first; its logged reward is the sum of the reward column; its
re-scored reward the sum of the reward's answers on the rows that are not prepare or pause.

Usage: python3 tests/python/check_run.py PATH/TO/reward-studio
"""
import csv
import io
import json
import math
import pathlib
import re
import subprocess
import sys
import tarfile
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
RUNS = ROOT.parent / "shared" / "logs" / "runs"


def episodes_of(rows):
    """Consecutive rows with the same episode number."""
    out = []
    for row in rows:
        if out and out[-1][0]["episode"] == row["episode"]:
            out[-1].append(row)
        else:
            out.append([row])
    return out


def summary(episode):
    complete = episode[-1]["episode_status"] == "lap_complete"
    return {
        "progress": max(float(r["progress"]) for r in episode),
        "complete": complete,
        "lap": float(episode[-1]["tstamp"]) - float(episode[0]["tstamp"]) if complete else None,
        "reward": sum(float(r["reward"]) for r in episode),
        "steps": len(episode),
    }


def close(a, b):
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


def expected_iterations(members):
    table = []
    for name in sorted(members, key=lambda n: int(re.search(r"(\d+)-iteration", n).group(1))):
        iteration = int(re.search(r"(\d+)-iteration\.csv$", name).group(1))
        rows = list(csv.DictReader(io.StringIO(members[name])))
        eps = [summary(e) for e in episodes_of(rows)]
        laps = [e["lap"] for e in eps if e["complete"]]
        table.append({
            "iteration": iteration,
            "episodes": len(eps),
            "laps_complete": len(laps),
            "completion_rate": len(laps) / len(eps),
            "mean_progress": sum(e["progress"] for e in eps) / len(eps),
            "mean_reward_logged": sum(e["reward"] for e in eps) / len(eps),
            "best_lap_s": min(laps) if laps else None,
            "mean_lap_s": sum(laps) / len(laps) if laps else None,
            "steps": sum(e["steps"] for e in eps),
        })
    return table


def rescored(binary, track, name, text, workdir):
    """Mean over the file's episodes of the re-scored reward, from `reward-studio score`."""
    path = pathlib.Path(workdir) / pathlib.Path(name).name
    path.write_text(text)
    out = subprocess.run(
        [binary, "score", "--track", track, "--preset", "centerline", "--log", str(path)],
        check=True, capture_output=True, text=True,
    )
    scored = [json.loads(line) for line in out.stdout.splitlines()]
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(scored) == len(rows), f"{name}: {len(scored)} scored rows, {len(rows)} logged"
    totals = {}
    order = []
    for row, step in zip(rows, scored):
        if row["episode"] not in totals:
            totals[row["episode"]] = 0.0
            order.append(row["episode"])
        if row["episode_status"] not in ("prepare", "pause"):
            totals[row["episode"]] += step["reward"]
    return sum(totals[e] for e in order) / len(order)


def check(binary, archive, failures):
    with tarfile.open(archive) as tar:
        members = {m.name: tar.extractfile(m).read().decode() for m in tar.getmembers() if m.isfile()}
    simtraces = {n: t for n, t in members.items() if n.endswith("-iteration.csv")}
    training = {n: t for n, t in simtraces.items() if "training-simtrace" in n}
    evaluation = [t for n, t in simtraces.items() if "evaluation-simtrace" in n]
    eval_metrics = [
        json.loads(t)["metrics"] for n, t in members.items()
        if n.endswith(".json") and "/metrics/evaluation/" in n
    ]
    out = subprocess.run(
        [binary, "analyze", str(archive), "--json", "--preset", "centerline",
         "--csv", str(pathlib.Path(tempfile.gettempdir()) / "check_run.csv")],
        check=True, capture_output=True, text=True,
    )
    got = json.loads(out.stdout)
    name = archive.name
    want = expected_iterations(training)
    if len(got["iterations"]) != len(want):
        failures.append(f"{name}: {len(got['iterations'])} iterations, expected {len(want)}")
    with tempfile.TemporaryDirectory() as workdir:
        for g, w in zip(got["iterations"], want):
            member = next(n for n in training if n.endswith(f"/{w['iteration']}-iteration.csv"))
            w["mean_reward_rescored"] = rescored(binary, got["track"], member, training[member], workdir)
            for key, value in w.items():
                if not close(g[key], value):
                    where = f"{name} iteration {w['iteration']} {key}"
                    failures.append(f"{where}: {g[key]!r}, expected {value!r}")
    if got["episodes"] != sum(w["episodes"] for w in want):
        failures.append(f"{name}: episodes {got['episodes']}")
    with open(pathlib.Path(tempfile.gettempdir()) / "check_run.csv") as f:
        table = list(csv.DictReader(f))
    for g, row in zip(got["iterations"], table):
        for key, value in row.items():
            parsed = float(value) if value else None
            if not close(parsed, g[key]):
                failures.append(f"{name} --csv {key}: {value!r}, JSON {g[key]!r}")
    trials = [
        summary(e) for text in evaluation for e in episodes_of(list(csv.DictReader(io.StringIO(text))))
    ]
    metrics = [m for file in eval_metrics for m in file]
    if len(got["evaluation"]) != max(len(trials), len(metrics)):
        failures.append(f"{name}: {len(got['evaluation'])} evaluation rows")
    for k, g in enumerate(got["evaluation"]):
        if not close(g["lap_s"], trials[k]["lap"]):
            failures.append(f"{name} trial {k + 1} lap_s {g['lap_s']!r}, expected {trials[k]['lap']!r}")
        if not close(g["lap_s_metrics"], metrics[k]["elapsed_time_in_milliseconds"] / 1000):
            failures.append(f"{name} trial {k + 1} lap_s_metrics {g['lap_s_metrics']!r}")
    return got


def main():
    binary = sys.argv[1]
    failures = []
    console = check(binary, RUNS / "console-training-2022_august_open.tar.gz", failures)
    if "43.312 m" not in (console["track_note"] or "") or console["track"] != "2022_august_open_ccw":
        failures.append(f"console run: track {console['track']!r}, note {console['track_note']!r}")
    droa = check(binary, RUNS / "droa-2026-03-Spain_track.tar.gz", failures)
    if len(droa["evaluation"]) != 3 or droa["track"] != "Spain_track":
        failures.append(f"DeepRacer-on-AWS run: track {droa['track']!r}, {len(droa['evaluation'])} trials")
    for key in ("track", "race_type", "workers", "action_space", "hyperparameters", "episodes",
                "laps_complete", "iterations", "evaluation"):
        for got in (console, droa):
            if key not in got:
                failures.append(f"--json has no {key!r}")
    for f in failures[:20]:
        print("FAIL", f)
    print(f"check_run: 2 runs, {len(console['iterations']) + len(droa['iterations'])} iterations and "
          f"{len(droa['evaluation'])} trials recomputed, {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
