import math


def gap_ahead(params, index):
    """Metres along the centre line from the car's front point to object `index`."""
    length = params['track_length']
    along = params['objects_distance'][index]
    return (along - params.get('projection_distance', 0.0)) % length


def reward_function(params):
    on_track = params['all_wheels_on_track']
    reward = 1.0 if on_track else 1e-3
    objects = params.get('objects_location', [])
    if len(objects) == 0:
        return float(reward)
    _, ahead = params['closest_objects']
    gap = gap_ahead(params, ahead)
    same_lane = params['objects_left_of_center'][ahead] == params['is_left_of_center']
    x, y = params['x'], params['y']
    straight = math.dist((x, y), objects[ahead])
    avoid = 1.0
    if same_lane and gap < 1.0:
        avoid = 0.2 + 0.8 * gap
    heading = math.degrees(params['objects_heading'][ahead])
    if abs(heading - params['heading']) > 90.0 and straight < 0.3:
        avoid *= 0.5
    return float(reward + 2.0 * avoid)
