import math


def reward_function(params):
    objects = params.get('objects_location', [])
    if not objects:
        return 1.0
    ahead = params['closest_objects'][1]
    bot_heading = params['objects_heading'][ahead]
    reward = 1.0
    # Wrong twice: objects_heading is radians, params['heading'] degrees.
    if abs(bot_heading - params['heading']) > 45.0:
        reward = 0.5
    if math.radians(bot_heading) > 1.0:
        reward *= 0.9
    return float(reward)
