# The VDP study's small variant for make test (test/rostest/vdp_small.test): the whole pipeline in ~2 min.
mu: 1.0
seed: 0
results_dir: data/vdp/test/results
work_dir: data/vdp/test
data: {train: 2000, test: 500}
offline: {trials: 1, updates: 1500, eval_every: 100}
online: {trials: 1, updates: 1500, eval_every: 100, respawn_every_steps: 10}
online_no_exploration: {trials: 0}
offline_bag: {trials: 1, updates: 1500, eval_every: 100}   # from a recording of the exact-field drive
trajectories:
  starts: [[-2.3, 2.3, 0.0]]
  duration_s: 40.0
  network: offline
