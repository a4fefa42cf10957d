"""Independent check of the track catalogue with NumPy: run `reward-studio tracks --json` and
compare every track's length, waypoint count, direction and width range with what NumPy
computes from the same .npy file in tracks/.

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
    for f in failures:
        print("FAIL", f)
    print(f"check_tracks: {len(files)} tracks compared with NumPy, {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
