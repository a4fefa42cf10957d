"""Write tests/data/h2b-robomaker.log: a head-to-bot training log in the console's format.

No public head-to-bot log ships with this repository, so this one is made from a simulated
run: `reward-studio simulate --race-type head-to-bot` with three bots changing lanes on
re:Invent 2018, driven through them (crashes included). Its steps become SIM_TRACE_LOG lines
(the 17 columns of DEEPRACER.md §10.1, the action as a continuous space writes it), after a
ROS parameter list such as a console robomaker log prints, with the simulator's head-to-bot
keys (OBJECTS.md §2.1) and one value truncated the way roslaunch truncates long ones.

Usage: make_h2b_log.py path/to/reward-studio
"""

import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

HEADER = """SUMMARY
========

PARAMETERS
 * /ALTERNATE_DRIVING_DIRECTION: false
 * /AWS_REGION: us-east-1
 * /BOT_CAR_SPEED: 0.4
 * /CHANGE_START_POSITION: true
 * /IS_LANE_CHANGE: True
 * /JOB_TYPE: TRAINING
 * /LANE_CHANGE_DISTANCE: 1.0
 * /LOWER_LANE_CHANGE_TIME: 3.0
 * /METRICS_S3_BUCKET: aws-deepracer-dat...
 * /MIN_DISTANCE_BETWEEN_BOT_CARS: 2.0
 * /NUMBER_OF_BOT_CARS: 3
 * /NUMBER_OF_EPISODES: 0
 * /PENALTY_SECONDS: 2.0
 * /RACE_TYPE: HEAD_TO_BOT
 * /RANDOMIZE_BOT_CAR_LOCATIONS: False
 * /UPPER_LANE_CHANGE_TIME: 5.0
 * /WORLD_NAME: reinvent_base

"""


def main():
    binary = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "trace.jsonl"
        subprocess.run([binary, "simulate", "--track", "reinvent_base", "--preset", "centerline",
                        "--race-type", "head-to-bot", "--bots", "3", "--bot-speed", "0.4",
                        "--lane-change", "--seed", "5", "--no-object-planning", "--episodes", "12",
                        "--round-robin", "--speed", "1.2", "--out", str(out)],
                       check=True, capture_output=True)
        rows = [json.loads(line) for line in out.read_text().splitlines()]
    waypoints = np.load(ROOT / "tracks" / "reinvent_base.npy")[:, 0:2]
    lines = []
    for row in rows:
        p = row["params"]
        # The CSV's closest_waypoint: the nearer of the two that bracket the car (DEEPRACER.md §4.2).
        prev, nxt = p["closest_waypoints"]
        near = [math.dist((p["x"], p["y"]), waypoints[i]) for i in (prev, nxt)]
        closest = nxt if near[1] < near[0] else prev
        reward = row["reward"] if row["reward"] is not None else 0.0
        done = row["status"] not in ("prepare", "in_progress")
        fields = [
            str(row["episode"]), str(int(p["steps"])), f"{p['x']:.4f}", f"{p['y']:.4f}",
            f"{p['heading']:.4f}", f"{p['steering_angle']:.2f}", f"{p['speed']:.2f}",
            f"[{p['steering_angle']} {p['speed']}]",
            f"{reward:.4f}", str(done), str(p["all_wheels_on_track"]), f"{p['progress']:.4f}",
            str(closest), f"{p['track_length']:.2f}",
            f"{row['car']['time_secs']:.3f}", row["status"], "0.00",
        ]
        lines.append("SIM_TRACE_LOG:" + ",".join(fields))
    target = ROOT / "tests" / "data" / "h2b-robomaker.log"
    target.write_text(HEADER + "\n".join(lines) + "\n")
    statuses = [row["status"] for row in rows]
    print(f"{target}: {len(lines)} steps, {statuses.count('crashed')} crashed episode(s)")


if __name__ == "__main__":
    main()
