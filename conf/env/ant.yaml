defaults: [schema, _self_]
name: ant
gym_id: Ant-v5
# obs = qpos[2:] (z, quaternion(4), 8 joint angles) + qvel (14) + contact forces (78)
joint_angle_dims: [5, 6, 7, 8, 9, 10, 11, 12]
torso_body: torso
max_episode_steps: 1000
tau_low: 0.2   # not calibrated
tau_high: 0.5
risk:   # Ant-v5 healthy range: z in (0.2, 1.0), qpos[2]; no pitch angle bound
  z_index: 2
  z_range: [0.2, 1.0]
  z_margin: 0.1
  angle_index: -1
