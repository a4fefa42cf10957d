def reward_function(params):
    distances = params.get('objects_distance', [])
    if not distances:
        return 1.0
    ahead = params['closest_objects'][1]
    car_along = params['progress'] / 100.0 * params['track_length']
    gap = distances[ahead] - car_along
    reward = 1.0
    if 0.0 < gap < 1.0:
        reward = 0.2
    return float(reward)
