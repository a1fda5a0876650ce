# The reaching study at the thesis's size (make reach): 2,300 trajectories per data-set mode (~14,000 samples
# for same-start), 70/30 split by trajectory, Adam 1e-3, batch 10, MSE; 100 held-out spheres per closed-loop mode.
node_config: reach_node.yaml
data_dir: ../data/reach
out_dir: ../results/reach
trajectories: 2300
per_shard: 100
modes: [same-start, uniform]
seed: 0
image_size: 48
test_fraction: 0.3
open_loop:
  mode: same-start          # the thesis: every trajectory from one pose
  epochs: 10
  residual: false
  sim_spheres: 50
  heatmap: {nx: 10, ny: 20, zs: [0.25, 0.45, 0.65]}
closed_loop:
  epochs: 10
  residual: true            # the net predicts the step to the next waypoint from the current joints
  episodes: 100
  moving_episodes: 100
  timeout_s: 15.0
  step_seconds: 0.25
