defaults: [schema, _self_]
name: halfcheetah
gym_id: HalfCheetah-v5
# obs = qpos[1:] (rootz, rooty, 6 joint angles) + qvel (9)
joint_angle_dims: [2, 3, 4, 5, 6, 7]
torso_body: torso
max_episode_steps: 1000
tau_low: 0.2   # not calibrated
tau_high: 0.5
risk:   # HalfCheetah-v5 never terminates: cost on the pitch approaching a flip only
  z_index: -1
  angle_range: [-1.0, 1.0]
  angle_margin: 0.3
  fall_cost: 0.0
