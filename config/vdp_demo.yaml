# The short VDP study of make demo: one offline and one online trial, one network-driven trajectory, plots.
mu: 1.0
seed: 0
results_dir: data/vdp/demo/results   # git-ignored; make vdp writes the committed results/vdp
work_dir: data/vdp/demo
mode: lockstep
fast: true
world_config: config/worlds/empty.yaml
data: {train: 5000, test: 2000}
offline: {trials: 1, updates: 3000, eval_every: 100}
online: {trials: 1, updates: 3000, eval_every: 100, respawn_every_steps: 10}
online_no_exploration: {trials: 0}
offline_bag: {trials: 0}
trajectories:
  starts: [[-2.3, 2.3, 0.0]]
  duration_s: 45.0
  network: online
