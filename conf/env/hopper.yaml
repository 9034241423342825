defaults: [schema, _self_]
name: hopper
gym_id: Hopper-v5
# obs = qpos[1:] (rootz, rooty, 3 joint angles) + qvel (6)
joint_angle_dims: [2, 3, 4]
torso_body: torso
max_episode_steps: 1000
tau_low: 0.2   # not calibrated: run `epistrap calibrate env=hopper ...`
tau_high: 0.5
risk:   # Hopper-v5 healthy range: z > 0.7, |angle| < 0.2
  z_range: [0.7, 100.0]
  z_margin: 0.15
  angle_range: [-0.2, 0.2]
  angle_margin: 0.08
