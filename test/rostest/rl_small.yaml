# tf_node config of rl_small.test: TD3 learning the UR10 reach task over ROS, small and repeatable (one
# actor, serial learner: the lockstep world and the seed fix the run).
seed: 0
algorithm:
  name: td3
  action_low: [-0.1, -0.1, -0.1]
  action_high: [0.1, 0.1, 0.1]
  critic_hidden: [64, 64]
model:
  input_shapes: [[12]]
  output_shape: [3]
  hidden: [64, 64]
learners:
  mode: serial
  updates_per_step: 1
  learning_rate: 0.001
  batch_size: 64
replay:
  capacity: 20000
  min_size: 500
actors:
  namespaces: [world0]
  exploration: [0.1]
episodes:
  max_steps: 50
  eval_every_steps: 1000
  eval_episodes: 10
transfer:
  files: [rl_ur10_reach.py]
  watch: false
stats_rate_hz: 5
checkpoint_path: /tmp/tf_node_rostest_rl.pt
