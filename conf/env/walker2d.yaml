defaults: [schema, _self_]
name: walker2d
gym_id: Walker2d-v5
# obs = qpos[1:] (rootz, rooty, 6 joint angles) + qvel (9): joint angles are obs[2:8]
joint_angle_dims: [2, 3, 4, 5, 6, 7]
torso_body: torso
max_episode_steps: 1000
tau_low: 0.2   # paper App. B
tau_high: 0.5
risk:   # Walker2d-v5 healthy range: z in (0.8, 2.0), |angle| < 1 (qpos[1], qpos[2])
  z_index: 1
  z_range: [0.8, 2.0]
  z_margin: 0.2
  angle_index: 2
  angle_range: [-1.0, 1.0]
  angle_margin: 0.3
  fall_cost: 100.0
