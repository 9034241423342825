defaults: [schema, _self_]
name: walker2d
gym_id: Walker2d-v5
# obs = qpos[1:] (rootz, rooty, 6 joint angles) + qvel (9): joint angles are obs[2:8]
joint_angle_dims: [2, 3, 4, 5, 6, 7]
torso_body: torso
max_episode_steps: 1000
tau_low: 0.2   # paper App. B
tau_high: 0.5
