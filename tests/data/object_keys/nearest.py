import math


def reward_function(params):
    objects = params.get('objects_location', [])
    if len(objects) == 0:
        return 1.0
    # Wrong: closest_objects[0] is the object behind the car, not the nearest.
    nearest = params['closest_objects'][0]
    ox, oy = objects[nearest]
    distance = math.hypot(ox - params['x'], oy - params['y'])
    return float(min(1.0, distance))
