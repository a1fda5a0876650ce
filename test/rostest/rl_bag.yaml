# tf_node config of rl_bag.test: the RL case study's Husky TFs on one real-time world (10 Hz), recorded
# (record:=true) and read back into transitions. Learning is not the point here: one thread learner.
seed: 0
algorithm:
  name: td3
  action_low: [-1.0, -1.5]
  action_high: [1.0, 1.5]
  critic_hidden: [32, 32]
model:
  input_shapes: [[5]]
  output_shape: [2]
  hidden: [32, 32]
learners:
  count: 1
  mode: thread
  batch_size: 64
replay:
  capacity: 20000
  min_size: 100
actors:
  namespaces: [world0]
  exploration: [0.2]
episodes:
  max_steps: 25
  eval_every_steps: 120     # evaluation episodes among the training ones: the recorded starts tell which
  eval_episodes: 1
  max_env_steps: 300        # 30 s at 10 Hz; the node then exits with its checkpoint
transfer:
  files: [rl_husky_goal.py]
  watch: false
  params:
    start_z: 0.02
    husky_goal: {}
stats_rate_hz: 5
checkpoint_path: /tmp/tf_node_rl_bag_test/rl_bag.pt
