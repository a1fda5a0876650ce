# The full VDP study (make vdp): thesis section 3.1 with 6 trials per stage. Schema:
# tf_node.studies.vdp.study.StudyConfig (keys left out keep its defaults). The tf_node configs of the
# stages are config/vdp_offline.yaml, vdp_online.yaml and vdp_drive.yaml.
mu: 1.0                      # oscillator damping (3.1)
seed: 0                      # data seed; trial i runs with seed + i
results_dir: results/vdp     # figures + summary.json (committed)
work_dir: data/vdp/full      # data sets, per-trial configs, CSVs, checkpoints, ROS logs (git-ignored)
mode: lockstep               # lockstep (repeatable for a seed) | realtime
fast: true                   # no wall-clock pacing
world_config: config/worlds/empty.yaml
data: {train: 5000, test: 2000}              # thesis: 5,000 training, 2,000 test samples
offline: {trials: 6, updates: 5000, eval_every: 100}
online: {trials: 6, updates: 5000, eval_every: 100, respawn_every_steps: 10}   # with exploration
offline_bag: {trials: 6, updates: 5000, eval_every: 100}   # from a bag of the exact-field drive (issue 15)
record: {samples: 0, respawn_every_steps: 10}   # 0: as many odometry messages as data.train
online_no_exploration: {trials: 6, updates: 5000, eval_every: 100, respawn_every_steps: 0}   # the thesis's run
trajectories:
  starts: [[-2.3, 2.3, 0.0], [2.3, -2.3, 3.14159], [0.2, 0.1, 0.0], [-2.4, -0.8, 0.0]]   # x, y, yaw
  duration_s: 60.0           # simulated seconds from each start
  network: online            # trial 0 of this stage drives (thesis figure 16: the online network)
  reach_distance_m: 0.25
