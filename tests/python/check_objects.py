"""The object keys of `reward-studio simulate`, recomputed with shapely (OBJECTS.md).

For object-avoidance episodes (fixed boxes on re:Invent 2018 in both directions, a random
layout on a clockwise track, evenly spaced boxes whose gap shrinks episode by episode), every
step's object keys are computed again from the track's .npy and the boxes' poses in the row,
as the simulator's TrackData computes them with shapely: objects_distance and
objects_distance_from_center by projection onto the centre line, objects_left_of_center by
strict containment in the ring between the centre line and the inner border, closest_objects
by bisecting the sorted distances, object_in_camera through the camera's frustum with the
simulator's index shift, and the crash by the rectangles' strict containment of a car corner.
The fixed and even layouts are also placed again from their entries: centre line interpolated,
snapped to the lane, heading along the bracketing lane vertices.

Usage: check_objects.py path/to/reward-studio
"""

import bisect
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from shapely.geometry import LineString, Point, Polygon

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE = 1e-9


def load(track_id, reverse):
    rows = np.load(ROOT / "tracks" / f"{track_id}.npy")
    if reverse:
        rows = rows[::-1]
    return rows[:, 0:2], rows[:, 2:4], rows[:, 4:6]


def signed_area(points):
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def ndists(line, points):
    length = line.length
    values = [line.project(Point(p)) / length for p in points[:-1]]
    return values + [1.0]


def place(centre_line, lane_line, lane_points, lane_fractions, distance):
    """OBJECTS.md §4.2 steps 2-4."""
    if distance < 0:
        distance = centre_line.length + distance
    c = centre_line.interpolate(distance)
    s = lane_line.project(c)
    at = lane_line.interpolate(s)
    n = len(lane_fractions)
    nxt = bisect.bisect_right(lane_fractions, s / lane_line.length)
    prev = n - 1 if nxt == 0 else nxt - 1
    nxt = 0 if nxt == n else nxt
    a, b = lane_points[prev], lane_points[nxt]
    return at.x, at.y, math.atan2(b[1] - a[1], b[0] - a[0])


def rectangle(x, y, yaw, length, width):
    c, s = math.cos(yaw), math.sin(yaw)
    corners = []
    for along, across in ((length / 2, width / 2), (length / 2, -width / 2),
                          (-length / 2, -width / 2), (-length / 2, width / 2)):
        corners.append((x + along * c - across * s, y + along * s + across * c))
    return corners


def car_corners(px, py, heading_deg):
    yaw = math.radians(heading_deg)
    bx, by = px - 0.14 * math.cos(yaw), py - 0.14 * math.sin(yaw)
    return rectangle(bx, by, yaw, 0.32352, 0.1961), (bx, by, yaw)


def sees(base, point):
    """The camera's frustum (OBJECTS.md §8.1), one camera, model_metadata version >= 3."""
    bx, by, yaw = base
    cy, sy = math.cos(yaw), math.sin(yaw)
    ox, oz = 0.14529379, 0.13032555
    camera = (bx + cy * ox, by + sy * ox, oz)
    dx, dy, dz = point[0] - camera[0], point[1] - camera[1], point[2] - camera[2]
    # The camera's axes: forward pitched 15 degrees down, left, and up.
    pitch = 0.2618
    forward = (math.cos(pitch) * cy, math.cos(pitch) * sy, -math.sin(pitch))
    left = (-sy, cy, 0.0)
    up = (math.sin(pitch) * cy, math.sin(pitch) * sy, math.cos(pitch))

    def dot(u):
        return u[0] * dx + u[1] * dy + u[2] * dz

    f, side, height = dot(forward), dot(left), dot(up)
    half_h = 1.13 / 2
    half_v = math.atan(480 / 640 * math.tan(half_h))
    return (0.2 < f < 300 and abs(side) < f * math.tan(half_h)
            and abs(height) < f * math.tan(half_v))


def check_run(binary, name, track_id, reverse, flags, fixed=None, even=None):
    centre, inner, outer = load(track_id, reverse)
    centre_line = LineString(centre)
    length = centre_line.length
    is_ccw = signed_area(centre) > 0
    inner_side = Polygon(centre, [inner])
    lanes = {
        "inner": (centre + inner) / 2,
        "outer": (centre + outer) / 2,
    }
    lane_lines = {k: LineString(v) for k, v in lanes.items()}
    lane_fractions = {k: ndists(lane_lines[k], v) for k, v in lanes.items()}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "trace.jsonl"
        args = [binary, "simulate", "--track", track_id, "--preset", "paper",
                "--race-type", "object-avoidance", "--episodes", "20", "--round-robin",
                "--out", str(out)] + flags + (["--reverse"] if reverse else [])
        subprocess.run(args, check=True, capture_output=True)
        rows = [json.loads(line) for line in out.read_text().splitlines()]
    failures = []
    checked = 0
    wrapped = set()
    crashes = 0
    by_episode = {}
    for row in rows:
        by_episode.setdefault(row["episode"], []).append(row)
    for episode, steps in by_episode.items():
        objects = steps[0]["objects"]
        # The placement, from the layout's entries.
        expected = None
        if fixed is not None:
            expected = [(f * length, lane) for f, lane in fixed]
        elif even is not None:
            n, percent = even
            gap = percent
            for _ in range(episode + 1):
                gap = gap / 100 * length
            distances = np.linspace(gap, length - 1.0, n)
            expected = [(d, "inner" if i % 2 == 0 else "outer") for i, d in enumerate(distances)]
        if expected is not None:
            for i, (d, lane) in enumerate(expected):
                x, y, yaw = place(centre_line, lane_lines[lane], lanes[lane], lane_fractions[lane], d)
                o = objects[i]
                if max(abs(o["x"] - x), abs(o["y"] - y), abs(o["heading"] - yaw)) > TOLERANCE:
                    failures.append(f"{name} episode {episode} box {i}: {o} placed at {(x, y, yaw)}")
        else:
            along = [centre_line.project(Point(o["x"], o["y"])) for o in objects]
            if along != sorted(along):
                failures.append(f"{name} episode {episode}: random boxes out of order {along}")
        distances = [centre_line.project(Point(o["x"], o["y"])) for o in objects]
        order = sorted(range(len(objects)), key=lambda i: distances[i])
        sorted_distances = [distances[i] for i in order]
        rects = [Polygon(rectangle(o["x"], o["y"], o["heading"], 0.5, 0.4)) for o in objects]
        for k, row in enumerate(steps):
            p = row["params"]
            checked += 1
            want = {
                "objects_location": [[o["x"], o["y"]] for o in objects],
                "objects_distance": distances,
                "objects_distance_from_center": [
                    centre_line.distance(Point(o["x"], o["y"])) for o in objects],
                "objects_left_of_center": [
                    inner_side.contains(Point(o["x"], o["y"])) == is_ccw for o in objects],
                "objects_heading": [0.0] * len(objects),
                "objects_speed": [0.0] * len(objects),
            }
            for key, value in want.items():
                got = p[key]
                if isinstance(value[0], bool):
                    same = got == value
                elif isinstance(value[0], list):
                    same = all(abs(a - b) <= TOLERANCE for u, v in zip(got, value) for a, b in zip(u, v))
                else:
                    same = all(abs(a - b) <= TOLERANCE for a, b in zip(got, value))
                if not same or len(got) != len(value):
                    failures.append(f"{name} ep {episode} step {p['steps']}: {key} {got} != {value}")
            position = centre_line.project(Point(p["x"], p["y"]))
            j = bisect.bisect_right(sorted_distances, position)
            n = len(objects)
            closest = [order[(j - 1) % n], order[j % n]]
            if j in (0, n):
                wrapped.add(name)
            if p["closest_objects"] != closest:
                failures.append(f"{name} ep {episode} step {p['steps']}: closest "
                                f"{p['closest_objects']} != {closest}")
            corners, base = car_corners(p["x"], p["y"], p["heading"])
            hit = any(r.contains(Point(c)) for r in rects for c in corners)
            last = k == len(steps) - 1
            if row["status"] == "crashed":
                crashes += 1
            if p["is_crashed"] != (row["status"] == "crashed"):
                failures.append(f"{name} ep {episode} step {p['steps']}: is_crashed "
                                f"{p['is_crashed']} on {row['status']}")
            if hit and row["status"] == "in_progress":
                failures.append(f"{name} ep {episode} step {p['steps']}: a contact the episode "
                                "did not end on")
            if row["status"] == "crashed" and not (hit and last):
                failures.append(f"{name} ep {episode} step {p['steps']}: crashed without contact")
            # object_in_camera: the object before `next` in the list (the racecar is slot 0).
            nxt = closest[1]
            if nxt == 0:
                in_camera = False
            else:
                o = objects[nxt - 1]
                points = rectangle(o["x"], o["y"], o["heading"], 0.5, 0.4) + [(o["x"], o["y"])]
                in_camera = any(sees(base, (q[0], q[1], 0.1)) for q in points)
            if p["object_in_camera"] != in_camera:
                failures.append(f"{name} ep {episode} step {p['steps']}: object_in_camera "
                                f"{p['object_in_camera']} != {in_camera}")
    return checked, crashes, name in wrapped, failures


def main():
    binary = sys.argv[1]
    runs = [
        ("fixed ccw", "reinvent_base", False, ["--obstacle-positions", "0.15,1;0.3,-1;0.45,1"],
         [(0.15, "inner"), (0.3, "outer"), (0.45, "inner")], None),
        ("fixed reversed, driven through", "reinvent_base", True,
         ["--obstacle-positions", "0.15,1;0.3,-1;0.45,1", "--no-object-planning"],
         [(0.15, "inner"), (0.3, "outer"), (0.45, "inner")], None),
        ("random cw", "reInvent2019_wide_cw", False,
         ["--obstacles", "4", "--randomize-obstacles", "--seed", "3"], None, None),
        ("even, shrinking", "reinvent_base", False, ["--obstacles", "6", "--no-object-planning"],
         None, (6, 2.0)),
    ]
    failures = []
    total = 0
    total_crashes = 0
    for name, track_id, reverse, flags, fixed, even in runs:
        checked, crashes, wrapped, found = check_run(binary, name, track_id, reverse, flags, fixed, even)
        total += checked
        failures += found
        print(f"check_objects: {name}: {checked} steps, {crashes} crashes, wraps at the line: {wrapped}")
        total_crashes += crashes
        if checked == 0 or not wrapped:
            failures.append(f"{name}: the run covers too little ({checked} steps)")
    if total_crashes == 0:
        failures.append("no run ended on a crash")
    for failure in failures[:20]:
        print("FAIL", failure)
    print(f"check_objects: {total} steps recomputed with shapely, {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
