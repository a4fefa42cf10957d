def reward_function(params):
    objects = params.get('objects_location', [])
    prev, ahead = params['closest_objects']
    if len(objects) == 0 or not isinstance(ahead, int):
        return 1.0
    if type(prev) is int and prev != ahead:
        return 0.5
    return 1.0
