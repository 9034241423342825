# @package _global_
# The paper's sweep (Sec. 1.2): 120 configurations of Walker2d-v5 with the shipped agent,
#   observation half in {mask1, mask2, mask3, mask4, mask6}  (1, 2, 3, 4, 6 masked joint angles)
#   x dynamics half in {delay1, delay2, delay3, mass1_5, mass2_0, gear0_6}  (half are delays)
#   x seed in {0, 1, 2, 3};
# each job (one configuration) evaluates C1-C4 with paired episode seeds.
#   epistrap multirun                                  # this grid, batched launcher, all cores
#   epistrap multirun episodes=5 hydra.launcher.n_jobs=2
#   epistrap multirun +observation=mask1,mask2 +dynamics=delay1 seed=0,1   # replaces those axes
#   epistrap multirun hydra/launcher=submitit_slurm hydra.launcher.partition=cpu hydra.launcher.timeout_min=60
# Resume: rerun with the same hydra.sweep.dir=DIR (complete jobs are skipped).
# batched launcher (epistrap multirun --help): one worker per core (hydra.launcher.n_jobs=N to
# change), chunks of hydra.launcher.batch_jobs=30 jobs stepped in lockstep
defaults:
  - override /hydra/launcher: batched

progress: false
episodes: 8          # paired episodes per condition (x4 conditions = 32 envs per job)
trace_episodes: 1

hydra:
  sweep:
    dir: multirun/evaluate/paper/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      # +stressor first: the observation/dynamics groups patch its halves
      +stressor: combined
      +observation: mask1,mask2,mask3,mask4,mask6
      +dynamics: delay1,delay2,delay3,mass1_5,mass2_0,gear0_6
      seed: 0,1,2,3
