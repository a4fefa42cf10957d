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

For head-to-bot episodes (three bots, with and without lane changes) the keys are recomputed
the same way from each row's bot poses, with the bot-mode headings (through the quaternion)
and speeds, the bot car's rectangle, and the rear-end rule: a bot the car runs into from behind
ends the episode, one that runs into the car from behind does not. Without lane changes every
bot is also placed again on its lane as the simulator's TrackSpline puts it, with scipy's
splprep through the lane's vertices over their centre-line distances, one step late.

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
from scipy.interpolate import splev, splprep
from shapely.geometry import LineString, Point, Polygon

ROOT = Path(__file__).resolve().parents[2]
TOLERANCE = 1e-9
STEP_SECS = 1 / 15
# The logical rectangles (OBJECTS.md §3): length along, width across.
DIMENSIONS = {"box": (0.5, 0.4), "bot_car": (0.32352, 0.1961)}
HEIGHT = {"box": 0.1, "bot_car": 0.0}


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


def lane_spline(centre_line, lane_points):
    """SIM TrackSpline: splprep through the lane over each vertex's centre-line distance."""
    length = centre_line.length
    lane = LineString(lane_points)
    dists = [centre_line.project(Point(c)) for c in lane_points]
    for i in range(len(dists)):
        if dists[i] < 0.5 * length:
            break
        dists[i] -= length
    for i in range(len(dists) - 1, 0, -1):
        if dists[i] > 0.5 * length:
            break
        dists[i] += length
    u, ui = np.unique(dists, return_index=True)
    x = np.array(lane_points).T[:, ui]
    if u[0] > 0.0:
        u[0] = 0.0
        x[:, :1] = np.array(lane.interpolate(lane.project(Point(centre_line.coords[0]))).xy)
    if u[-1] < length:
        u[-1] = length
        x[:, -1:] = np.array(lane.interpolate(lane.project(Point(centre_line.coords[-1]))).xy)
    x[:, -1] = x[:, 0]
    tck, _ = splprep(x, u=u, k=3, s=0, per=1)
    return tck


def on_spline(tck, dist, length):
    """SIM eval_spline: wrapped once into the knots' range, clamped, point and direction."""
    lo, hi = tck[0][3], tck[0][-4]
    if dist < lo:
        dist += length
    if dist > hi:
        dist -= length
    dist = max(lo, min(dist, hi))
    x, y = splev(dist, tck)
    dx, dy = splev(dist, tck, der=1)
    return float(x), float(y), math.atan2(float(dy), float(dx))


def through_quaternion(yaw):
    """The yaw TrackData reports: euler_to_quaternion(0, 0, yaw), then back to a yaw."""
    cy, sy = math.cos(yaw * 0.5), math.sin(yaw * 0.5)
    qx, qy, qz, qw = 0.0 * cy - sy * 0.0, sy * 0.0 + cy * 0.0, sy, cy
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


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


def check_run(binary, name, track_id, reverse, flags, fixed=None, even=None, bots=None):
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
    race_type = "head-to-bot" if bots is not None else "object-avoidance"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "trace.jsonl"
        args = [binary, "simulate", "--track", track_id, "--preset", "paper",
                "--race-type", race_type, "--episodes", "20", "--round-robin",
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
    splines = None
    if bots is not None and not bots.get("lane_change"):
        splines = {k: lane_spline(centre_line, v) for k, v in lanes.items()}
    for episode, steps in by_episode.items():
        first = steps[0]["objects"]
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
                o = first[i]
                if max(abs(o["x"] - x), abs(o["y"] - y), abs(o["heading"] - yaw)) > TOLERANCE:
                    failures.append(f"{name} episode {episode} box {i}: {o} placed at {(x, y, yaw)}")
        elif bots is None:
            along = [centre_line.project(Point(o["x"], o["y"])) for o in first]
            if along != sorted(along):
                failures.append(f"{name} episode {episode}: random boxes out of order {along}")
        bot_mode = any(o["kind"] == "bot_car" for o in first)
        start_fraction = (episode * 0.05) % 1.0
        moving = True
        for k, row in enumerate(steps):
            p = row["params"]
            objects = row["objects"]
            checked += 1
            if splines is not None and moving:
                # The bots, one step late: step 1 and 2 see them at the reset, step k at
                # (k - 2) steps of driving; alternate lanes from the inner one.
                if k >= 2 and objects == steps[k - 1]["objects"]:
                    moving = False  # frozen after a rear-end contact: the times shift
                t = max(k - 1, 0) * STEP_SECS
                starts = np.linspace(bots["gap"], length - 1.0, bots["count"])
                for i, o in enumerate(objects):
                    lane = "inner" if i % 2 == 0 else "outer"
                    d = (starts[i] + bots["speed"] * t) % length
                    x, y, yaw = on_spline(splines[lane], d, length)
                    if moving and max(abs(o["x"] - x), abs(o["y"] - y)) > 1e-7 \
                            or moving and abs(math.remainder(o["heading"] - yaw, math.tau)) > 1e-7:
                        failures.append(f"{name} ep {episode} step {p['steps']} bot {i}: "
                                        f"{o} not at {(x, y, yaw)} on the {lane} lane")
            distances = [centre_line.project(Point(o["x"], o["y"])) for o in objects]
            order = sorted(range(len(objects)), key=lambda i: distances[i])
            sorted_distances = [distances[i] for i in order]
            rects = [Polygon(rectangle(o["x"], o["y"], o["heading"], *DIMENSIONS[o["kind"]]))
                     for o in objects]
            want = {
                "objects_location": [[o["x"], o["y"]] for o in objects],
                "objects_distance": distances,
                "objects_distance_from_center": [
                    centre_line.distance(Point(o["x"], o["y"])) for o in objects],
                "objects_left_of_center": [
                    inner_side.contains(Point(o["x"], o["y"])) == is_ccw for o in objects],
                "objects_heading": [through_quaternion(o["heading"]) if bot_mode else 0.0
                                    for o in objects],
                "objects_speed": [bots["speed"] if bot_mode else 0.0] * len(objects),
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
            hit = next((i for i, r in enumerate(rects) if any(r.contains(Point(c)) for c in corners)),
                       None)
            last = k == len(steps) - 1
            if row["status"] == "crashed":
                crashes += 1
            if p["is_crashed"] != (row["status"] == "crashed"):
                failures.append(f"{name} ep {episode} step {p['steps']}: is_crashed "
                                f"{p['is_crashed']} on {row['status']}")
            # A bot counts as a crash only with the car behind it: the car's progress from
            # waypoint 0 against the bot's, where the bot is after this step's move (the next
            # row's pose; the last row has none, and its own pose is 1/15 s behind).
            crash = hit is not None and k >= 1
            if crash and objects[hit]["kind"] == "bot_car":
                bot = (steps[k + 1]["objects"] if not last else objects)[hit]
                car = (p["progress"] + 100 * start_fraction) % 100
                bot_progress = centre_line.project(Point(bot["x"], bot["y"])) / length * 100
                crash = car < bot_progress
                if last and abs(car - bot_progress) < 100 * bots["speed"] * STEP_SECS / length:
                    crash = row["status"] == "crashed"  # too close to tell from the rows
            if crash and row["status"] == "in_progress":
                failures.append(f"{name} ep {episode} step {p['steps']}: a contact the episode "
                                "did not end on")
            if row["status"] == "crashed" and not (crash and last):
                failures.append(f"{name} ep {episode} step {p['steps']}: crashed without contact")
            # object_in_camera: the object before `next` in the list (the racecar is slot 0).
            nxt = closest[1]
            if nxt == 0:
                in_camera = False
            else:
                o = objects[nxt - 1]
                points = rectangle(o["x"], o["y"], o["heading"], *DIMENSIONS[o["kind"]]) \
                    + [(o["x"], o["y"])]
                in_camera = any(sees(base, (q[0], q[1], HEIGHT[o["kind"]])) for q in points)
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
    bot_runs = [
        ("three bots on their lanes", "reinvent_base", False,
         ["--bots", "3", "--bot-speed", "0.4"], {"count": 3, "speed": 0.4, "gap": 2.0}),
        ("three bots changing lanes, driven through", "reInvent2019_wide_cw", False,
         ["--bots", "3", "--bot-speed", "0.5", "--lane-change", "--seed", "7", "--no-object-planning"],
         {"count": 3, "speed": 0.5, "gap": 2.0, "lane_change": True}),
    ]
    runs = [r + (None,) for r in runs] + [(n, t, rev, f, None, None, b) for n, t, rev, f, b in bot_runs]
    failures = []
    total = 0
    total_crashes = 0
    for name, track_id, reverse, flags, fixed, even, bots in runs:
        checked, crashes, wrapped, found = check_run(binary, name, track_id, reverse, flags, fixed, even,
                                                     bots)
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
