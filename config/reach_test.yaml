# Tiny reaching study for make test / development (minutes on one CPU core): python -m
# tf_node.studies.reach.run_all --config config/reach_test.yaml. Numbers at this size are not the targets.
node_config: reach_node.yaml
data_dir: ../data/reach_test
out_dir: ../results/reach_test
trajectories: 30
per_shard: 10
recorder: direct             # ROS-free, fast; reach_recorder_ros.test checks the recorder over ROS gives the same
image_size: 64
open_loop: {mode: same-start, epochs: 1, sim_spheres: 3, heatmap: {nx: 3, ny: 3, zs: [0.25, 0.45, 0.65]}}
closed_loop: {epochs: 1, episodes: 3, moving_episodes: 2, timeout_s: 3.0,
              dagger: {rounds: 1, episodes: 2, timeout_s: 1.0, epochs: 1}}
