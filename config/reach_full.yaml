# The reaching study at the thesis's size (make reach, ~50 min on 2 cores, 31 of them over ROS): 2,300 trajectories per
# data-set mode (~14,000 samples for same-start), 70/30 split by trajectory, Adam 1e-3, batch 10, MSE; the full
# 64 x 64 camera image and its depth as net input; closed loop labelled with the bounded step toward the IK
# goal and refined by four DAgger rounds; 100 held-out spheres per closed-loop condition. docs/reach.md has
# the numbers.
node_config: reach_node.yaml
data_dir: ../data/reach
out_dir: ../results/reach
trajectories: 2300
per_shard: 100
modes: [same-start, uniform]
seed: 0
recorder: ros                # over ROS against the paused bullet node (ros_recorder.py, ~4 min for both modes);
                             # `direct` drives the same simulation ROS-free, ~3 times faster, same samples
image_size: 64               # the camera's full resolution (the sphere is ~3 px wide; 48 px blurs it to ~2)
inputs: rgbd                 # colour + depth of the one camera; rgb is the thesis's colour-only input, which left
                             # 4.8 cm open-loop error, mostly along the line of sight (docs/reach.md)
test_fraction: 0.3
open_loop:
  mode: same-start          # the thesis: every trajectory from one pose; its held-out 30 % is the test set
  extra_train_modes: [uniform]   # + the uniform recording's spheres (their own seed) for training: with depth
                            # the net overfits 1,610 training spheres (train MSE 0.0002, test 0.00075)
  epochs: 12                # Adam 1e-3 (the thesis), then
  finetune: {epochs: 3, learning_rate: 1.0e-4}   # a second stage at 1e-4, warm-started (a step lr schedule)
  residual: false
  sim_spheres: 50
  heatmap: {nx: 10, ny: 20, zs: [0.25, 0.45, 0.65]}
closed_loop:
  epochs: 10
  finetune: {epochs: 2, learning_rate: 1.0e-4}   # same-start net (the uniform net gets DAgger instead)
  output: goal_step         # the net estimates the goal joints (trained on them) and a fixed output layer steps
                            # <= max_step toward it: the next waypoint. `step`: the net predicts the bounded step
                            # itself (residual): 91 % ROS-free, 84-89 % over ROS (docs/reach.md)
  max_step: 0.2             # rad per control period on the fastest joint (label: planner.bounded_step)
  episodes: 100
  moving_episodes: 100
  ros_episodes: 100         # the same 100 spheres over ROS (bullet node + tf_node + tf2, real time; ros_eval.py)
  ros_moving_episodes: 100  # the same 100 moving spheres over ROS (the evaluator moves the sphere at 20 Hz)
  ros_same_start_episodes: 100   # the same-start net on the same 100 spheres over ROS (~20 min: most time out)
  timeout_s: 15.0
  step_seconds: 0.25
  dagger:                   # uniform net only; the same-start net stays the thesis's behaviour cloning
    mode: uniform
    rounds: 4
    episodes: 200           # fresh spheres (seed + 300 + round), random start poses
    timeout_s: 5.0          # every episode runs to it (stop_on_success: false): where the net settles is labelled
    stop_on_success: false
    epochs: 3               # warm-started retraining on recorded train split + all DAgger samples so far,
    learning_rates: [1.0e-3, 3.0e-4, 1.0e-4, 3.0e-5]   # one per round (a step lr schedule across the rounds)
    evaluate_rounds: true   # also evaluate the nets before each round on the same 100 held-out spheres
