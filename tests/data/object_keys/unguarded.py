import math


def reward_function(params):
    x, y = params['x'], params['y']
    ahead = params['closest_objects'][1]
    ox, oy = params['objects_location'][ahead]
    reward = 1.0
    if math.hypot(ox - x, oy - y) < 0.5:
        reward = 0.1
    return float(reward)
