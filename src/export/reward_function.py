# {header}
#
# Terms on: {terms}. Rules on: {rules}.
# R = BASE_REWARD + the sum of the enabled terms (weight x value), then the
# zig-zag rule, then the off-track rule; NaN or infinity becomes 0 and R is
# clamped to [-{limit}, {limit}]. State between calls (one worker process) is
# kept in _STATE. A new episode starts on the first call, when steps <= 2,
# when steps did not grow, or when progress jumped by more than {jump} points;
# nothing is then measured against the previous call.
import math

# Curvature: Menger curvature of the circle through waypoints next - w,
# next, next + w (next = closest_waypoints[1]).
CURVATURE_WINDOW = 2

# Progress: R = dProgress / (dL + eps), dL = distance the front point moved.
PROGRESS_ON = True
PROGRESS_WEIGHT = 1.0
PROGRESS_IN_METRES = True
EPSILON_MODE = "fixed"  # zero, fixed, adaptive, decaying, curvature
EPSILON_FIXED_M = 0.01
EPSILON_ALPHA = 0.5  # adaptive: eps = alpha * mean(dL of last W)
EPSILON_WINDOW = 10
EPSILON0_M = 0.05  # decaying: eps0 * exp(-beta * t); curvature: eps0 * (1 + g * k)
EPSILON_BETA = 0.0001
EPSILON_GAIN_M = 1.0

# Velocity: R = exp(-alpha * |v_target - v|) or max(0, 1 - alpha * (v_target - v)^2).
VELOCITY_ON = True
VELOCITY_WEIGHT = 1.0
VELOCITY_QUADRATIC = False
VELOCITY_ALPHA = 3.0
VELOCITY_TARGET_MPS = 1.0

# Steering: R = -k * |d_steering_deg| * (1 - w_curve) * v_scale.
STEERING_ON = True
STEERING_WEIGHT = 1.0
STEERING_K_PER_DEG = 0.01
CURVE_WEIGHTING = "linear"  # none, linear: min(gamma * k, 1), ratio: k / (k + gamma)
GAMMA_MODE = "fixed"  # fixed, adaptive_track, adaptive_window: gamma = alpha * mean(k)
GAMMA_VALUE = 1.0
GAMMA_ALPHA = 2.0
GAMMA_HALF_WINDOW = 5
SPEED_SCALE_PROPORTIONAL = False  # v_scale = speed / v_ref, else 1
REFERENCE_SPEED_MPS = 1.0
STEERING_RELAX_NEAR_OBJECTS = False  # w_curve = max(w_curve, near) below

# Segment factors on the three weights above: off, threshold (k >= K_C is a
# curve), blend (by w_curve).
SEGMENT_MODE = "off"
SEGMENT_THRESHOLD_PER_M = 0.5
STRAIGHT_FACTORS = (1.0, 1.0, 1.5)  # progress, steering, velocity
CURVE_FACTORS = (1.0, 1.5, 1.0)

# AWS samples.
CENTERLINE_ON = False
CENTERLINE_WEIGHT = 1.0
BORDERS_ON = False
BORDERS_WEIGHT = 1.0
BORDERS_MARGIN_M = 0.05
HEADING_ON = False
HEADING_WEIGHT = 1.0
HEADING_COSINE = False
HEADING_THRESHOLD_DEG = 10.0
HEADING_OUTSIDE_VALUE = 0.5
STEP_COST_ON = False
STEP_COST = 0.01

# The racing line: RACING_LINE holds (x, y, speed command) per point of the
# track's line, in driving order (the loop closes back to the first);
# LINE_LAP_S is its estimated lap from a standing start, seconds.
# Distance d to the line: gaussian exp(-d^2 / (2 w^2)), linear
# max(0, 1 - d / w), band 1 if d <= w. Speed against the line's speed where
# the car is on it, as the velocity term. Heading against the direction to
# the line LINE_LOOKAHEAD_M ahead. Pace: N = steps * 100 / progress against
# N_fast = PACE_FAST_SHARE * LINE_LAP_S * 15 (1) and N_slow (0), times
# (1 + b * LINE_LAP_S * 15) on the call that completes the lap.
LINE_DISTANCE_ON = False
LINE_DISTANCE_WEIGHT = 1.0
LINE_DISTANCE_SHAPE = "gaussian"  # gaussian, linear, band
LINE_DISTANCE_WIDTH_M = 0.15
LINE_DISTANCE_OUTSIDE = 0.0
LINE_SPEED_ON = False
LINE_SPEED_WEIGHT = 1.0
LINE_SPEED_QUADRATIC = False
LINE_SPEED_ALPHA = 2.0
LINE_HEADING_ON = False
LINE_HEADING_WEIGHT = 1.0
LINE_HEADING_COSINE = True
LINE_LOOKAHEAD_M = 0.6
LINE_HEADING_THRESHOLD_DEG = 20.0
LINE_HEADING_OUTSIDE = 0.0
PACE_ON = False
PACE_WEIGHT = 1.0
PACE_FAST_SHARE = 1.0
PACE_SLOW_SHARE = 3.0
PACE_MIN_PROGRESS_PCT = 5.0
PACE_FINISH_BONUS_PER_STEP = 20.0  # x (1 + b * LINE_LAP_S * 15) at progress 100
LINE_LAP_S = 0.0
RACING_LINE = ()

# Object clearance: -(the max of near(g) * max(0, 1 - l / OBJECT_CLEAR_M)) over
# the objects closest_objects names. g = the gap ahead along the centre line,
# (objects_distance - projection_distance) mod track_length, less the length
# past half of it (objects_distance is a position, not a distance from the
# car); near = 1 from -OBJECT_BEHIND_M to 0, 1 - g / OBJECT_AHEAD_M ahead,
# else 0; l = |car - object|, their offsets from the centre line (+ left).
OBJECT_CLEARANCE_ON = False
OBJECT_CLEARANCE_WEIGHT = 1.0
OBJECT_AHEAD_M = 1.5
OBJECT_BEHIND_M = 0.5
OBJECT_CLEAR_M = 0.4

# Avoid (AWS sample), as the sample writes it: 1, or 0.5 / 0.2 / 0.001 while
# the next object (closest_objects[1]) is on the car's side of the centre line
# and objects_distance[next] is below 0.8 / 0.5 / 0.3. objects_distance is the
# object's place along the track, not a gap: only a box within 0.8 m past the
# start line lowers it. 1 where the sample would raise (no objects).
SAMPLE_AVOID_ON = False
SAMPLE_AVOID_WEIGHT = 4.0

# Every call starts from BASE_REWARD before the terms are added.
BASE_REWARD = 0.0

ZIGZAG_ON = False
ZIGZAG_THRESHOLD_DEG = 15.0
ZIGZAG_FACTOR = 0.8
OFFTRACK_ON = True
OFFTRACK_ANY_WHEEL = False
OFFTRACK_REWARD = 0.001

REWARD_LIMIT = 100000.0
PROGRESS_JUMP_PCT = 50.0

_STATE = {"calls": 0, "prev": None, "distances": [], "track": None, "track_mean": 0.0}


def _finite(x):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return 0.0
    if math.isnan(x) or math.isinf(x):
        return 0.0
    return x


def _point(waypoints, i):
    p = waypoints[i]
    return _finite(p[0]), _finite(p[1])


def _loop_len(waypoints):
    n = len(waypoints)
    if n >= 2:
        first = _point(waypoints, 0)
        last = _point(waypoints, n - 1)
        if first[0] == last[0] and first[1] == last[1]:
            return n - 1
    return n


def _menger(a, b, c):
    abx = b[0] - a[0]
    aby = b[1] - a[1]
    bcx = c[0] - b[0]
    bcy = c[1] - b[1]
    acx = c[0] - a[0]
    acy = c[1] - a[1]
    den = math.sqrt(abx * abx + aby * aby) * math.sqrt(bcx * bcx + bcy * bcy)
    den = den * math.sqrt(acx * acx + acy * acy)
    if den == 0.0:
        return 0.0
    return 2.0 * (abx * bcy - aby * bcx) / den


def _curvature(waypoints, i, window):
    n = _loop_len(waypoints)
    if n < 3:
        return 0.0
    w = max(window, 1) % n
    i = i % n
    a = _point(waypoints, (i + n - w) % n)
    b = _point(waypoints, i)
    c = _point(waypoints, (i + w) % n)
    return abs(_menger(a, b, c))


def _mean_curvature(waypoints, window):
    n = _loop_len(waypoints)
    if n < 3:
        return 0.0
    total = 0.0
    for i in range(n):
        total += _curvature(waypoints, i, window)
    return total / n


def _mean_curvature_around(waypoints, i, half, window):
    n = _loop_len(waypoints)
    if n < 3:
        return 0.0
    h = min(half, n // 2)
    count = 2 * h + 1
    total = 0.0
    for k in range(count):
        total += _curvature(waypoints, (i % n + n - h + k) % n, window)
    return total / count


def _track_mean_curvature(waypoints):
    n = len(waypoints)
    key = (n, _point(waypoints, 0), _point(waypoints, n - 1)) if n > 0 else (0,)
    cached = _STATE["track"]
    if cached is not None and cached == key:
        return _STATE["track_mean"]
    mean = _mean_curvature(waypoints, CURVATURE_WINDOW)
    _STATE["track_mean"] = mean
    _STATE["track"] = key
    return mean


def _epsilon(call, distances, kappa):
    if EPSILON_MODE == "fixed":
        return EPSILON_FIXED_M
    if EPSILON_MODE == "adaptive":
        if len(distances) == 0:
            return 0.0
        return _finite(EPSILON_ALPHA * (sum(distances) / len(distances)))
    if EPSILON_MODE == "decaying":
        return _finite(EPSILON0_M * math.exp(-EPSILON_BETA * call))
    if EPSILON_MODE == "curvature":
        return _finite(EPSILON0_M * (1.0 + EPSILON_GAIN_M * abs(kappa)))
    return 0.0


def _progress_term(d_progress, d_distance, epsilon):
    den = d_distance + epsilon
    if math.isnan(d_progress) or math.isinf(d_progress):
        return 0.0
    if math.isnan(den) or math.isinf(den) or den <= 0.0:
        return 0.0
    return d_progress / den


def _speed_match(alpha, quadratic, target, speed):
    e = target - speed
    if quadratic:
        return _finite(max(1.0 - alpha * e * e, 0.0))
    return _finite(math.exp(-alpha * abs(e)))


def _gamma(waypoints, nxt):
    if GAMMA_MODE == "adaptive_track":
        return _finite(GAMMA_ALPHA * _track_mean_curvature(waypoints))
    if GAMMA_MODE == "adaptive_window":
        mean = _mean_curvature_around(waypoints, nxt, GAMMA_HALF_WINDOW, CURVATURE_WINDOW)
        return _finite(GAMMA_ALPHA * mean)
    return GAMMA_VALUE


def _curve_weight(gamma, kappa):
    kappa = abs(kappa)
    w = 0.0
    if CURVE_WEIGHTING == "linear":
        w = gamma * kappa
        w = 0.0 if math.isnan(w) else min(w, 1.0)
    elif CURVE_WEIGHTING == "ratio":
        w = kappa / (kappa + gamma) if kappa + gamma > 0.0 else 0.0
    return min(max(_finite(w), 0.0), 1.0)


def _steering_term(d_steering, w_curve, speed):
    scale = 1.0
    if SPEED_SCALE_PROPORTIONAL:
        scale = _finite(speed / max(REFERENCE_SPEED_MPS, 2.2250738585072014e-308))
    r = -STEERING_K_PER_DEG * abs(d_steering) * (1.0 - w_curve) * scale
    return min(_finite(r), 0.0) + 0.0


def _centerline_term(width, distance):
    if distance <= 0.1 * width:
        return 1.0
    if distance <= 0.25 * width:
        return 0.5
    if distance <= 0.5 * width:
        return 0.1
    return 1e-3


def _borders_term(width, distance, all_wheels):
    if all_wheels and 0.5 * width - distance >= BORDERS_MARGIN_M:
        return 1.0
    return 1e-3


def _bearing_error(dx, dy, heading):
    if dx == 0.0 and dy == 0.0:
        return 0.0
    d = abs(math.degrees(math.atan2(dy, dx)) - heading) % 360.0
    if d > 180.0:
        d = 360.0 - d
    return _finite(d)


def _heading_error(waypoints, prev, nxt, heading):
    n = len(waypoints)
    if prev < 0 or nxt < 0 or prev >= n or nxt >= n:
        return 0.0
    a = _point(waypoints, prev)
    b = _point(waypoints, nxt)
    return _bearing_error(b[0] - a[0], b[1] - a[1], heading)


def _heading_value(error, cosine, threshold, outside):
    if cosine:
        return max(math.cos(math.radians(error)), 0.0)
    if error <= threshold:
        return 1.0
    return outside


def _line_along(line):
    along = [0.0]
    s = 0.0
    n = len(line)
    for i in range(n):
        a = line[i]
        b = line[(i + 1) % n]
        dx = b[0] - a[0]
        dy = b[1] - a[1]
        s += math.sqrt(dx * dx + dy * dy)
        along.append(s)
    return along


_LINE_ALONG = _line_along(RACING_LINE)


def _line_project(x, y):
    line = RACING_LINE
    n = len(line)
    best = (0, 0.0, math.inf)
    for i in range(n):
        a = line[i]
        b = line[(i + 1) % n]
        dx = b[0] - a[0]
        dy = b[1] - a[1]
        length2 = dx * dx + dy * dy
        t = 0.0
        if length2 > 0.0:
            t = ((x - a[0]) * dx + (y - a[1]) * dy) / length2
            t = min(max(t, 0.0), 1.0)
        ex = x - (a[0] + t * dx)
        ey = y - (a[1] + t * dy)
        d2 = ex * ex + ey * ey
        if d2 < best[2]:
            best = (i, t, d2)
    i, t, d2 = best
    a = line[i]
    b = line[(i + 1) % n]
    along = _LINE_ALONG[i] + t * (_LINE_ALONG[i + 1] - _LINE_ALONG[i])
    return i, math.sqrt(d2), along, a[2] + t * (b[2] - a[2])


def _line_ahead(i, along, ahead):
    line = RACING_LINE
    n = len(line)
    length = _LINE_ALONG[n]
    target = along + max(ahead, 0.0)
    while target >= length:
        target -= length
    if target < _LINE_ALONG[i]:
        i = 0
    while i + 1 < n and _LINE_ALONG[i + 1] <= target:
        i += 1
    a = line[i]
    b = line[(i + 1) % n]
    span = _LINE_ALONG[i + 1] - _LINE_ALONG[i]
    t = 0.0
    if span > 0.0:
        t = (target - _LINE_ALONG[i]) / span
    return a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])


def _line_distance_term(d):
    w = max(LINE_DISTANCE_WIDTH_M, 2.2250738585072014e-308)
    if LINE_DISTANCE_SHAPE == "linear":
        return max(1.0 - d / w, 0.0)
    if LINE_DISTANCE_SHAPE == "band":
        return 1.0 if d <= w else LINE_DISTANCE_OUTSIDE
    return math.exp(-(d * d) / (2.0 * w * w))


def _pace_term(steps, progress):
    if not (progress >= PACE_MIN_PROGRESS_PCT and progress > 0.0):
        return 0.0
    projected = _finite(steps * 100.0 / progress)
    lap = LINE_LAP_S * 15.0
    fast = PACE_FAST_SHARE * lap
    slow = PACE_SLOW_SHARE * lap
    if slow > fast:
        value = min(max((slow - projected) / (slow - fast), 0.0), 1.0)
    elif projected <= fast:
        value = 1.0
    else:
        value = 0.0
    if progress >= 100.0:
        value *= 1.0 + PACE_FINISH_BONUS_PER_STEP * lap
    return _finite(value)


def _line_terms(x, y, speed, heading, steps, progress):
    if len(RACING_LINE) < 3:
        return 0.0, 0.0, 0.0, 0.0
    i, d, along, v_line = _line_project(x, y)
    r_distance = _line_distance_term(d)
    r_speed = _speed_match(LINE_SPEED_ALPHA, LINE_SPEED_QUADRATIC, v_line, speed)
    tx, ty = _line_ahead(i, along, LINE_LOOKAHEAD_M)
    error = _bearing_error(tx - x, ty - y, heading)
    r_heading = _heading_value(
        error, LINE_HEADING_COSINE, LINE_HEADING_THRESHOLD_DEG, LINE_HEADING_OUTSIDE
    )
    return r_distance, r_speed, r_heading, _pace_term(steps, progress)


def _near(gap):
    if -OBJECT_BEHIND_M <= gap <= 0.0:
        return 1.0
    if 0.0 < gap < OBJECT_AHEAD_M:
        return 1.0 - gap / OBJECT_AHEAD_M
    return 0.0


def _object_measures(params):
    """(near, risk) of the objects bracketing the car; (0, 0) without them."""
    length = _finite(params.get("track_length", 0.0))
    projection = params.get("projection_distance", None)
    if projection is None or not length > 0.0:
        return 0.0, 0.0
    projection = _finite(projection)
    car = _finite(params.get("distance_from_center", 0.0))
    if not bool(params.get("is_left_of_center", False)):
        car = -car
    try:
        along = params.get("objects_distance", [])
        offsets = params.get("objects_distance_from_center", [])
        lefts = params.get("objects_left_of_center", [])
        closest = params.get("closest_objects", [0, 0])
        behind = int(closest[0])
        ahead = int(closest[1])
        count = min(len(along), len(offsets), len(lefts))
    except (TypeError, ValueError, IndexError, KeyError):
        return 0.0, 0.0
    candidates = [ahead] if behind == ahead else [ahead, behind]
    near = 0.0
    risk = 0.0
    first = True
    for i in candidates:
        if i < 0 or i >= count:
            continue
        gap = (_finite(along[i]) - projection) % length
        if gap > 0.5 * length:
            gap -= length
        offset = _finite(offsets[i])
        if not bool(lefts[i]):
            offset = -offset
        lateral = abs(car - offset)
        near_i = _near(gap)
        risk_i = near_i * max(1.0 - lateral / OBJECT_CLEAR_M, 0.0)
        if first or risk_i > risk:
            risk = risk_i
        near = max(near, near_i)
        first = False
    return near, risk


# {if sample_avoid}
def _sample_avoid_term(params):
    try:
        nxt = int(params.get("closest_objects", [0, 0])[1])
        along = params.get("objects_distance", [])
        lefts = params.get("objects_left_of_center", [])
        if nxt < 0 or nxt >= len(along) or nxt >= len(lefts):
            return 1.0
        distance = float(along[nxt])
        same = bool(lefts[nxt]) == bool(params.get("is_left_of_center", False))
    except (TypeError, ValueError, IndexError, KeyError):
        return 1.0
    if not same:
        return 1.0
    if 0.5 <= distance < 0.8:
        return 0.5
    if 0.3 <= distance < 0.5:
        return 0.2
    if distance < 0.3:
        return 0.001
    return 1.0


# {end sample_avoid}
def _factor(share, i):
    if SEGMENT_MODE == "off":
        return 1.0
    return (1.0 - share) * STRAIGHT_FACTORS[i] + share * CURVE_FACTORS[i]


def _add(total, on, weight, value):
    if not on:
        return total
    return total + _finite(weight * _finite(value))


def _reward(params):
    call = _STATE["calls"]
    _STATE["calls"] = call + 1
    x = _finite(params.get("x", 0.0))
    y = _finite(params.get("y", 0.0))
    steps = _finite(params.get("steps", 0.0))
    progress = _finite(params.get("progress", 0.0))
    speed = _finite(params.get("speed", 0.0))
    steering = _finite(params.get("steering_angle", 0.0))
    heading = _finite(params.get("heading", 0.0))
    width = _finite(params.get("track_width", 0.0))
    distance = _finite(params.get("distance_from_center", 0.0))
    length = _finite(params.get("track_length", 0.0))
    all_wheels = bool(params.get("all_wheels_on_track", True))
    offtrack = bool(params.get("is_offtrack", False))
    waypoints = params.get("waypoints", [])
    closest = params.get("closest_waypoints", [0, 1])
    prev_wp = int(closest[0])
    next_wp = int(closest[1])

    previous = _STATE["prev"]
    if previous is not None:
        if steps <= 2.0 or steps <= previous[0]:
            previous = None
        elif abs(progress - previous[1]) > PROGRESS_JUMP_PCT:
            previous = None
    new_episode = previous is None
    _STATE["prev"] = (steps, progress, x, y, steering)
    d_distance = 0.0
    d_progress = 0.0
    d_steering = 0.0
    if not new_episode:
        dx = x - previous[2]
        dy = y - previous[3]
        d_distance = _finite(math.sqrt(dx * dx + dy * dy))
        d_progress = _finite(progress - previous[1])
        d_steering = _finite(abs(steering - previous[4]))
    distances = _STATE["distances"]
    if not new_episode:
        distances = distances + [d_distance]
    distances = distances[-max(EPSILON_WINDOW, 1):]
    _STATE["distances"] = distances

    kappa = _curvature(waypoints, next_wp, CURVATURE_WINDOW)
    if not PROGRESS_IN_METRES:
        d_progress_units = d_progress
    else:
        d_progress_units = _finite(d_progress / 100.0 * length)
    epsilon = _epsilon(call, distances, kappa)
    r_progress = 0.0
    if not new_episode:
        r_progress = _progress_term(d_progress_units, d_distance, epsilon)
    r_velocity = _speed_match(VELOCITY_ALPHA, VELOCITY_QUADRATIC, VELOCITY_TARGET_MPS, speed)
    gamma = _gamma(waypoints, next_wp)
    w_curve = _curve_weight(gamma, kappa)
    near, risk = _object_measures(params)
    w_steer = w_curve
    if STEERING_RELAX_NEAR_OBJECTS:
        w_steer = max(w_curve, near)
    r_steering = _steering_term(d_steering, w_steer, speed)

    share = 0.0
    if SEGMENT_MODE == "threshold":
        share = 1.0 if kappa >= SEGMENT_THRESHOLD_PER_M else 0.0
    elif SEGMENT_MODE == "blend":
        share = w_curve
    error = _heading_error(waypoints, prev_wp, next_wp, heading)
    r_heading = _heading_value(
        error, HEADING_COSINE, HEADING_THRESHOLD_DEG, HEADING_OUTSIDE_VALUE
    )
    r_line = _line_terms(x, y, speed, heading, steps, progress)

    total = _finite(BASE_REWARD)
    total = _add(total, PROGRESS_ON, PROGRESS_WEIGHT * _factor(share, 0), r_progress)
    total = _add(total, VELOCITY_ON, VELOCITY_WEIGHT * _factor(share, 2), r_velocity)
    total = _add(total, STEERING_ON, STEERING_WEIGHT * _factor(share, 1), r_steering)
    total = _add(total, CENTERLINE_ON, CENTERLINE_WEIGHT, _centerline_term(width, distance))
    total = _add(total, BORDERS_ON, BORDERS_WEIGHT, _borders_term(width, distance, all_wheels))
    total = _add(total, HEADING_ON, HEADING_WEIGHT, r_heading)
    total = _add(total, STEP_COST_ON, 1.0, -STEP_COST)
    total = _add(total, LINE_DISTANCE_ON, LINE_DISTANCE_WEIGHT, r_line[0])
    total = _add(total, LINE_SPEED_ON, LINE_SPEED_WEIGHT, r_line[1])
    total = _add(total, LINE_HEADING_ON, LINE_HEADING_WEIGHT, r_line[2])
    total = _add(total, PACE_ON, PACE_WEIGHT, r_line[3])
    total = _add(total, OBJECT_CLEARANCE_ON, OBJECT_CLEARANCE_WEIGHT, -risk)
    # {if sample_avoid}
    total = _add(
        total, SAMPLE_AVOID_ON, SAMPLE_AVOID_WEIGHT, _sample_avoid_term(params)
    )
    # {end sample_avoid}
    total = _finite(total)
    if ZIGZAG_ON and abs(steering) > ZIGZAG_THRESHOLD_DEG:
        total -= (1.0 - ZIGZAG_FACTOR) * abs(total)
    hit = (not all_wheels) if OFFTRACK_ANY_WHEEL else offtrack
    if OFFTRACK_ON and hit:
        total = OFFTRACK_REWARD
    total = _finite(total)
    return min(max(total, -REWARD_LIMIT), REWARD_LIMIT)


def reward_function(params):
    try:
        reward = _reward(params)
    except Exception:
        reward = 0.0
    return float(reward)
