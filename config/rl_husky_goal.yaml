# tf_node config of case study 3 (RL): the Husky drives to goals up to 3 m away, learning from reward with
# TD3, m = 2 actor-world pairs feeding one replay memory. Every key: src/tf_node/config.py.
# roslaunch tf_node rl.launch task:=husky_goal   (make rl writes one copy per seed with its paths)
seed: 0
algorithm:
  name: td3                 # td3 | ddpg | sac (SAC reads no policy_delay, target_noise*: a warning names them)
  action_low: [-1.0, -1.5]  # Twist linear.x (m/s), angular.z (rad/s): tf_node.tasks.husky_goal bounds
  action_high: [1.0, 1.5]
  gamma: 0.99
  tau: 0.005
  critic_hidden: [64, 64]
  policy_delay: 2
  target_noise: 0.2
  target_noise_clip: 0.5
model:
  kind: mlp                 # the policy
  input_shapes: [[5]]       # the goal in the base frame, its distance, the base twist
  output_shape: [2]         # the action
  hidden: [64, 64]
  activation: relu
learners:
  count: 1
  mode: process             # its own process; updates_per_sample paces it to one update per transition
  updates_per_sample: 1.0   # SB3's train_freq=1, gradient_steps=1
  max_update_lag: 10        # and the actors wait (at most max_wait_s) while the learners lag more than 10
                            # updates behind it: the ratio holds from both sides, as in make rl's runs
  optimizer: adam
  learning_rate: 0.001
  batch_size: 128
replay:
  capacity: 100000
  min_size: 1000            # learning starts (SB3's learning_starts); random actions until then
actors:
  namespaces: [world0, world1]   # one bullet world each (launch/rl.launch)
  exploration: [0.1, 0.2]        # each actor its own Gaussian noise scale (Ape-X)
                                 # (SAC: a multiplier of the policy's own std; 1.0 = SAC's sampling)
episodes:
  max_steps: 150            # 15 s of sim time at the world's 0.1 s control period: the time limit
  eval_every_steps: 2000
  eval_episodes: 20
  log_csv: ../data/rl/husky_goal/episodes.csv   # relative paths: to this file's folder (data/ is git-ignored)
  eval_csv: ../data/rl/husky_goal/eval.csv
  tensorboard_dir: ""
transfer:
  files: [rl_husky_goal.py]
  watch: true
  params:
    start_z: 0.02
    husky_goal: {}          # tf_node.tasks.husky_goal.HuskyGoalParams overrides
stats_rate_hz: 2.0
checkpoint_path: ../data/rl/husky_goal/rl_husky.pt
