"""Independent check of the track catalogue with NumPy: run `reward-studio tracks --json` and
compare every track's length, waypoint count, direction and width range with what NumPy
computes from the same .npy file in tracks/. Then draw a track with `reward-studio draw` and
read its .npy as the DeepRacer tools do: shape (N, 6), the first row repeated at the end, the
asked width and waypoint spacing, counter-clockwise as clicked.

Usage: python3 tests/python/check_tracks.py PATH/TO/reward-studio
"""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    binary = sys.argv[1]
    out = subprocess.run([binary, "tracks", "--json"], check=True, capture_output=True, text=True)
    listed = [json.loads(line) for line in out.stdout.splitlines()]
    files = sorted((ROOT / "tracks").glob("*.npy"))
    failures = []
    if len(listed) != len(files):
        failures.append(f"CLI lists {len(listed)} tracks, tracks/ has {len(files)} files")
    by_id = {t["id"]: t for t in listed}
    for path in files:
        a = np.load(path, allow_pickle=False)
        t = by_id.get(path.stem)
        if t is None:
            failures.append(f"{path.name}: not listed")
            continue
        centre = a[:, 0:2]
        seg = np.diff(centre, axis=0)
        # Sum in file order, as the simulator does, so the comparison can be exact.
        length = 0.0
        for dx, dy in seg:
            length += math.sqrt(dx * dx + dy * dy)
        width = np.hypot(a[:, 2] - a[:, 4], a[:, 3] - a[:, 5])
        x, y = centre[:, 0], centre[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        direction = "counter-clockwise" if area > 0 else "clockwise"
        checks = [
            ("length_m", t["length_m"], length, 0.0),
            ("waypoints", t["waypoints"], len(a), 0),
            ("width_min_m", t["width_min_m"], float(width.min()), 1e-12),
            ("width_max_m", t["width_max_m"], float(width.max()), 1e-12),
        ]
        for name, got, want, tol in checks:
            if abs(got - want) > tol:
                failures.append(f"{path.name}: {name} is {got!r}, NumPy says {want!r}")
        if t["direction"] != direction:
            failures.append(f"{path.name}: direction {t['direction']}, NumPy's shoelace says {direction}")
    failures += check_drawn(binary)
    for f in failures:
        print("FAIL", f)
    print(f"check_tracks: {len(files)} tracks and a drawn one compared with NumPy, "
          f"{len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


def check_drawn(binary):
    out = ROOT / "target" / "check_tracks_drawn.npy"
    out.parent.mkdir(exist_ok=True)
    points = ["0,0", "8,0", "10,4", "7,6", "4,4.5", "1,6"]
    subprocess.run([binary, "draw", *sum((["--point", p] for p in points), []),
                    "--width", "0.9", "--spacing", "0.2", "--out", str(out)],
                   check=True, capture_output=True, text=True)
    a = np.load(out, allow_pickle=False)
    failures = []
    if a.ndim != 2 or a.shape[1] != 6 or a.dtype != np.float64:
        failures.append(f"drawn .npy: shape {a.shape} {a.dtype}, expected (N, 6) float64")
        return failures
    if not np.array_equal(a[0], a[-1]):
        failures.append("drawn .npy: the last row does not repeat the first")
    if not np.array_equal(a[0, 0:2], [0.0, 0.0]):
        failures.append(f"drawn .npy: starts at {a[0, 0:2]}, not at the first point")
    width = np.hypot(a[:, 2] - a[:, 4], a[:, 3] - a[:, 5])
    if np.max(np.abs(width - 0.9)) > 1e-9:
        failures.append(f"drawn .npy: widths {width.min()}..{width.max()}, asked 0.9")
    gaps = np.hypot(*np.diff(a[:, 0:2], axis=0).T)
    if np.max(np.abs(gaps - 0.2)) > 0.2 * 0.03:
        failures.append(f"drawn .npy: waypoint gaps {gaps.min()}..{gaps.max()}, asked 0.2")
    x, y = a[:, 0], a[:, 1]
    if 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) <= 0:
        failures.append("drawn .npy: clockwise, clicked counter-clockwise")
    # The inner border is inside: its ring encloses less area than the outer one.

    def area(cx, cy):
        return abs(0.5 * float(np.sum(cx * np.roll(cy, -1) - np.roll(cx, -1) * cy)))
    if area(a[:, 2], a[:, 3]) >= area(a[:, 4], a[:, 5]):
        failures.append("drawn .npy: the inner border is not inside the outer one")
    return failures


if __name__ == "__main__":
    main()
