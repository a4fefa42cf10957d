def reward_function(params):
    reward = 1.0
    offsets = params['objects_distance_from_center']
    car_along = params['projection_distance']
    started = params.get('sim_time')
    if offsets and started > 1.0 and car_along > 0.0:
        reward = 0.5
    return float(reward)
