"""CPython checks of `reward-studio export`.

Parity: for every preset and for random designs, CPython runs the exported reward_function.py
on every called step of traces from `reward-studio simulate` (several tracks, pure pursuit and
greedy) and `reward-studio score` (the real logs), in order and on a fresh module per trace
(one worker process), and every reward equals the engine's within 1e-9.

Adversarial: each exported file gets thousands of generated params dicts (the validator's odd
inputs and random ones) and never raises, never returns a non-float, NaN or infinity, and
stays within [-1e5, 1e5].

It also runs flake8 with the validator's flags on every exported file.

Usage: python3 tests/python/check_export.py PATH/TO/reward-studio [RANDOM_DESIGNS]
"""
import importlib.util
import json
import math
import multiprocessing
import os
import pathlib
import random
import subprocess
import sys
import tempfile

import numpy

ROOT = pathlib.Path(__file__).resolve().parents[2]
LOGS = ROOT.parent / "shared" / "logs"
PRESETS = ["paper", "paper-unweighted", "paper-objects", "centerline", "borders", "zigzag",
           "aws-object-avoidance", "raceline"]
SCORED_LOGS = [
    ("reinvent_base", "console-evaluation-simtrace-0-iteration.csv"),
    ("reinvent_base", "drfc-training-simtrace-2-iteration.csv"),
    ("reinvent_base", "console-training-simtrace-2-iteration.csv"),
    ("reInvent2019_wide_cw", "drona-continuous-training-simtrace-0-iteration.csv"),
    ("reinvent_base", "console-evaluation-robomaker-SIM_TRACE_LOG-lines.log"),
    ("reInvent2019_wide_cw", "drona-simulation-log-SIM_TRACE_LOG-first300.log"),
]
TOLERANCE = 1e-9
# The AWS sample object-avoidance reward, as DeepRacer-on-AWS offers it: the preset that
# rebuilds it term for term must pay what it pays wherever there are objects (on an empty
# track the sample raises an IndexError, and the preset pays its avoid term's 1).
AWS_SAMPLE = ROOT / "src" / "reward" / "aws_object_avoidance.py"
AWS_SAMPLE_PRESET = "aws-object-avoidance"


def run(binary, *args):
    out = subprocess.run([binary, *args], check=True, capture_output=True, text=True)
    return out.stdout


def read_rows(text):
    """The rows of a JSON-lines trace. Every row's params carry the track's waypoints, most of
    its bytes and the same text on every row of a trace: that list is parsed once and shared
    by the rows whose text of it is the same, as tuples (the simulator's params; the rest of a
    row is parsed as it is). A row where the list cannot be cut out cleanly is parsed whole."""
    rows = []
    key = '"waypoints":'
    known_text, known = None, None
    for line in text.splitlines():
        start = line.find(key + "[[")
        end = line.find("]]", start) + 2 if start >= 0 else 1
        if start < 0 or end < 2:
            rows.append(json.loads(line))
            continue
        listed = line[start + len(key):end]
        row = json.loads(line[:start + len(key)] + "null" + line[end:])
        params = row.get("params")
        if not isinstance(params, dict) or "waypoints" not in params or params["waypoints"] is not None:
            rows.append(json.loads(line))
            continue
        if listed != known_text:
            known_text, known = listed, [tuple(w) for w in json.loads(listed)]
        params["waypoints"] = known
        rows.append(row)
    return rows


def fresh_module(path):
    spec = importlib.util.spec_from_file_location("customer_reward_function", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def line_file(binary, track, lines):
    """A racing line of `track` from `reward-studio raceline`, found once in the folder `lines`
    that every design's worker shares: the line terms of most traces measure against it. Written
    under a temporary name and renamed, so that a worker never reads another's half-written
    file (two workers may both find a line; they find the same one)."""
    path = lines / f"line-{pathlib.Path(track).stem}.json"
    if not path.exists():
        partial = lines / f"{path.stem}.{os.getpid()}.json"  # the CLI writes by extension
        run(binary, "raceline", "--track", track, "--out", str(partial))
        os.replace(partial, path)
    return path


def traces(binary, design_args, workdir, lines, full):
    """(label, track arguments, rows) of the traces for a design: all of them for a preset, two
    simulations (one with boxes) and two real logs for a random design (the binary's JSON dominates the run
    time). The track arguments are what `export` needs for the trace's racing line: a preset
    finds the track's line, a random design reads a line file (`--raceline`)."""
    runs = [
        ("simulate reinvent_base", ["--track", "reinvent_base"], []),
        ("simulate Spain_track reversed",
         ["--track", "Spain_track", "--reverse"], ["--start", "0.3"]),
        ("simulate 2022_april_open_cw x2 round robin",
         ["--track", "2022_april_open_cw"],
         ["--episodes", "2", "--round-robin", "--steering-noise", "4", "--seed", "3"]),
    ]
    # A drawn track (the editor's spline, from `reward-studio draw`): the waypoint-based terms
    # (curvature, segments) read its params["waypoints"] like a built-in track's.
    drawn = workdir / "drawn.npy"
    subprocess.run([binary, "draw", "--point", "0,0", "--point", "8,0", "--point", "10,4,1.1",
                    "--point", "7,6", "--point", "4,4.5", "--point", "1,6", "--out", str(drawn)],
                   check=True, capture_output=True, text=True)
    runs.append(("simulate a drawn track", ["--track", str(drawn)], []))
    # Boxes and bot cars: the object keys the object clearance reads, and a crash.
    objects = [
        ("simulate reinvent_base three boxes x2",
         ["--track", "reinvent_base"],
         ["--race-type", "object-avoidance", "--obstacle-positions", "0.15,1;0.3,-1;0.45,1",
          "--episodes", "2", "--round-robin"]),
        ("simulate reInvent2019_wide_cw three bots changing lanes",
         ["--track", "reInvent2019_wide_cw"],
         ["--race-type", "head-to-bot", "--bots", "3", "--lane-change", "--bot-speed", "0.5",
          "--max-steps", "400"]),
        ("simulate reinvent_base reversed six boxes, no planning",
         ["--track", "reinvent_base", "--reverse"],
         ["--race-type", "object-avoidance", "--obstacles", "6", "--no-object-planning",
          "--episodes", "2", "--round-robin", "--start", "0.9"]),
    ]
    if full:
        runs.append(("simulate greedy", ["--track", "reinvent_base"],
                     ["--driver", "greedy", "--max-steps", "120"]))
        if "raceline" in design_args:
            runs.append(("simulate the racing-line driver", ["--track", "reinvent_base"],
                         ["--driver", "racing-line"]))
        runs += objects
    else:
        runs = runs[2:3] + objects[:1]

    # The racing line: found by each command for the first two simulations (the engine's
    # line and the export's, found apart, must agree); read from a line file elsewhere (a
    # debug build takes a second or two per line).
    computed = {"simulate reinvent_base", "simulate Spain_track reversed"}

    def line_args(track, label):
        if full and label in computed:
            return []
        return ["--raceline", str(line_file(binary, track, lines))]

    for label, track_args, args in runs:
        track_args = track_args + line_args(track_args[1], label)
        out = workdir / "trace.jsonl"
        subprocess.run([binary, "simulate", *design_args, *track_args, *args, "--out", str(out)],
                       check=True, capture_output=True, text=True)
        yield label, track_args, read_rows(out.read_text())
    for track, log in SCORED_LOGS if full else SCORED_LOGS[1::2]:
        track_args = ["--track", track] + line_args(track, "score")
        text = run(binary, "score", *track_args, *design_args, "--log", str(LOGS / log))
        yield "score " + log, track_args, read_rows(text)


LINE_TERMS = ["line_distance", "line_speed", "line_heading", "pace"]


def export(binary, label, design, track_args, workdir, exports, failures):
    """The exported file for a design on a track: one file for a design without racing-line
    terms, one per track for a design with them (the line is the track's). The first is linted
    with flake8 as the validator runs it (the others differ in the line's numbers only)."""
    uses_line = any(design["json"][term]["enabled"] for term in LINE_TERMS)
    key = tuple(track_args) if uses_line else ()
    if key not in exports:
        py = workdir / f"reward_function_{len(exports)}.py"
        run(binary, "export", *design["args"], *(track_args if uses_line else []),
            "--out", str(py))
        if not exports:
            lint = subprocess.run([sys.executable, "-m", "flake8", "--select=E,F",
                                   "--ignore=E5,E226,E261", str(py)],
                                  capture_output=True, text=True)
            if lint.returncode != 0:
                failures.append(f"{label}: flake8: {lint.stdout.strip()}")
        exports[key] = py
    return exports[key]


def parity(binary, label, design_args, workdir, lines, full, stats):
    failures = []
    exports = {}
    design = {"args": design_args, "json": json.loads(run(binary, "design", *design_args))}
    for trace_label, track_args, rows in traces(binary, design_args, workdir, lines, full):
        py = export(binary, label, design, track_args, workdir, exports, failures)
        module = fresh_module(py)
        sample = fresh_module(AWS_SAMPLE) if label == AWS_SAMPLE_PRESET else None
        for k, row in enumerate(rows):
            if row["breakdown"] is None:
                continue  # PREPARE/pause rows: the simulator does not call the reward
            params = row["params"]
            got = module.reward_function(params)
            want = row["reward"]
            stats["calls"] += 1
            diff = abs(got - want)
            stats["max_diff"] = max(stats["max_diff"], diff)
            if not isinstance(got, float) or diff > TOLERANCE * max(1.0, abs(want)):
                failures.append(
                    f"{label}, {trace_label}, row {k}: CPython {got!r}, engine {want!r}")
                break
            if sample is not None and params.get("objects_distance"):
                theirs = sample.reward_function(params)
                stats["sample_calls"] += 1
                if abs(theirs - want) > TOLERANCE * max(1.0, abs(want)):
                    failures.append(f"{label}, {trace_label}, row {k}: the AWS sample "
                                    f"{theirs!r}, engine {want!r}")
                    break
    return list(exports.values()), failures


def adversarial_inputs(rng, waypoints_sets):
    """Generated params dicts: the validator's odd cases and random ones."""
    for _ in range(2000):
        kind = rng.randrange(4)
        wps = waypoints_sets[rng.randrange(len(waypoints_sets))]
        n = len(wps)
        if kind == 0:
            waypoints = numpy.array(wps, dtype=float)
        elif kind == 1:
            waypoints = [tuple(w) for w in wps]
        elif kind == 2:
            waypoints = [list(w) for w in wps]
        else:
            waypoints = numpy.array(wps[: max(3, n // 2)], dtype=float)
        n = len(waypoints)
        i = rng.choice([0, n - 2, rng.randrange(max(n - 1, 1))])
        p = {
            "x": rng.choice([0, 1, rng.uniform(-10, 10)]),
            "y": rng.choice([0, rng.uniform(-10, 10)]),
            "heading": rng.choice([0, 359.9, -180, 180, rng.uniform(-360, 360)]),
            "speed": rng.choice([0, 0.1, 5.0, 5, rng.uniform(0, 5)]),
            "steering_angle": rng.choice([0, 6, 15, -30, 30.0, rng.uniform(-45, 45)]),
            "steps": rng.choice([1, 2, 10000, 100, rng.randrange(1, 3000),
                                 float(rng.randrange(1, 50))]),
            "progress": rng.choice([0, 100, 50, 100.0, rng.uniform(-50, 100)]),
            "track_width": rng.choice([0.0, 0.76, rng.uniform(0.1, 2)]),
            "track_length": rng.choice([0, 17.7, rng.uniform(1, 100)]),
            "distance_from_center": rng.choice([0, rng.uniform(0, 2)]),
            "all_wheels_on_track": rng.random() < 0.8,
            "is_offtrack": rng.random() < 0.2,
            "is_reversed": rng.random() < 0.5,
            "is_left_of_center": rng.random() < 0.5,
            "waypoints": waypoints,
            "closest_waypoints": rng.choice(
                [[0, 1], [n - 2, n - 1], [i, (i + 1) % n], [n - 1, 0]]),
        }
        for key in list(p):
            if key not in ("waypoints", "closest_waypoints") and rng.random() < 0.03:
                del p[key]  # a missing optional key
        yield p


def hostile_inputs():
    """Inputs no simulator sends: the function must still return a float."""
    yield {}
    yield {"waypoints": [], "closest_waypoints": [0, 1]}
    yield {"waypoints": [(0.0, 0.0)], "closest_waypoints": [5, 9], "progress": float("nan")}
    yield {"x": float("inf"), "y": float("-inf"), "speed": float("nan"), "steps": None}
    yield {"closest_waypoints": None, "waypoints": None}
    yield {"progress": "fifty", "heading": [1], "track_width": {}}


def adversarial(py, label):
    failures = []
    rng = random.Random(label)
    tracks = json.loads((ROOT / "target" / "check_export_tracks.json").read_text())
    module = fresh_module(py)
    for params in adversarial_inputs(rng, tracks):
        try:
            r = module._reward(params)  # the inner function: no exception may be swallowed
        except Exception as e:
            failures.append(f"{label}: _reward raised {type(e).__name__}: {e} on {summary(params)}")
            break
        r = module.reward_function(params)
        if not isinstance(r, float) or math.isnan(r) or math.isinf(r) or abs(r) > 1e5:
            failures.append(f"{label}: returned {r!r} on {summary(params)}")
            break
    for params in hostile_inputs():
        r = module.reward_function(params)
        if not isinstance(r, float) or math.isnan(r) or math.isinf(r) or abs(r) > 1e5:
            failures.append(f"{label}: hostile input gave {r!r}")
    return failures


def summary(params):
    return {k: v for k, v in params.items() if k != "waypoints"}


def check_design(job):
    """One design's parity and adversarial checks, in its own folder (a worker process runs
    several designs in turn): the statistics and the failures."""
    binary, label, args, full, lines = job
    stats = {"calls": 0, "max_diff": 0.0, "sample_calls": 0}
    with tempfile.TemporaryDirectory() as tmp:
        files, failures = parity(binary, label, args, pathlib.Path(tmp), lines, full, stats)
        failures += adversarial(files[0], label)
    return stats, failures


def main():
    binary = sys.argv[1]
    random_designs = int(sys.argv[2]) if len(sys.argv) > 2 else 12
    # Waypoint sets for the adversarial inputs: centre lines and inner borders of real tracks.
    listing = [json.loads(line)["id"] for line in run(binary, "tracks", "--json").splitlines()]
    sets = []
    for track_id in listing[::15]:
        sets.append(numpy.load(ROOT / "tracks" / (track_id + ".npy"))[:, 0:2].tolist())
        sets.append(numpy.load(ROOT / "tracks" / (track_id + ".npy"))[:, 2:4].tolist())
    (ROOT / "target").mkdir(exist_ok=True)
    (ROOT / "target" / "check_export_tracks.json").write_text(json.dumps(sets))
    failures = []
    stats = {"calls": 0, "max_diff": 0.0, "sample_calls": 0}
    designs = [(name, ["--preset", name], True) for name in PRESETS]
    with tempfile.TemporaryDirectory() as tmp:
        workdir = pathlib.Path(tmp)
        lines = workdir / "lines"
        lines.mkdir()
        for seed in range(random_designs):
            path = workdir / f"design-{seed}.json"
            path.write_text(run(binary, "design", "--random-design", str(seed)))
            designs.append((f"random design {seed}", ["--design", str(path)], False))
        # The designs are independent: one worker process per core (each design's checks are
        # deterministic, and the results are gathered in the designs' order).
        jobs = [(binary, label, args, full, lines) for label, args, full in designs]
        with multiprocessing.Pool(os.cpu_count() or 1) as pool:
            for design_stats, problems in pool.imap(check_design, jobs):
                stats["calls"] += design_stats["calls"]
                stats["max_diff"] = max(stats["max_diff"], design_stats["max_diff"])
                stats["sample_calls"] += design_stats["sample_calls"]
                failures += problems
    if stats["sample_calls"] == 0:
        failures.append(f"{AWS_SAMPLE_PRESET}: no step with objects to compare with the sample")
    for f in failures[:20]:
        print("FAIL", f)
    print(f"check_export: {len(designs)} designs, {stats['calls']} reward calls compared "
          f"(largest difference {stats['max_diff']:.3g}; the AWS sample against its preset on "
          f"{stats['sample_calls']} steps with objects), {len(designs) * 2006} adversarial "
          f"calls, {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
