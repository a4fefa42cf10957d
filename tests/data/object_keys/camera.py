def reward_function(params):
    reward = 1.0
    if params.get('object_in_camera', False):
        reward = 0.5
    return float(reward)
