# tf_node config of the Panda reaching study (issue #26): pybullet_data's Panda in the generic bullet world
# reaches random goals, learning from reward with
# TD3, m = 2 actor-world pairs feeding one replay memory. Every key: src/tf_node/config.py.
# roslaunch tf_node rl.launch task:=panda_reach  (make rl writes one copy per seed with its paths)
seed: 0
algorithm:
  name: td3                 # td3 | ddpg | sac
  action_low: [-0.1, -0.1, -0.1]   # joint steps per period (rad): tf_node.tasks.panda_reach bounds
  action_high: [0.1, 0.1, 0.1]
  gamma: 0.99
  tau: 0.005
  critic_hidden: [64, 64]
  policy_delay: 2
  target_noise: 0.2
  target_noise_clip: 0.5
model:
  kind: mlp                 # the policy
  input_shapes: [[12]]      # acted joints, grasp point, goal, goal - grasp point
  output_shape: [3]         # the action: joint 1, 2, 4 steps
  hidden: [64, 64]
  activation: relu
learners:
  count: 1
  mode: process             # its own process; updates_per_sample paces it to one update per transition
  updates_per_sample: 1.0   # SB3's train_freq=1, gradient_steps=1
  optimizer: adam
  learning_rate: 0.001
  batch_size: 128
  max_update_lag: 10        # what the measured study sets (tf_node.studies.rl.ours)
replay:
  capacity: 100000
  min_size: 1000            # learning starts (SB3's learning_starts); random actions until then
actors:
  namespaces: [world0, world1]   # one bullet world each (launch/rl.launch)
  exploration: [0.1, 0.2]        # each actor its own Gaussian noise scale (Ape-X)
episodes:
  max_steps: 50             # 5 s of sim time at the world's 0.1 s control period: the time limit
  eval_every_steps: 2000
  eval_episodes: 20
  log_csv: rl_panda_episodes.csv
  eval_csv: rl_panda_eval.csv
  tensorboard_dir: ""
transfer:
  files: [rl_panda_reach.py]
  watch: true
  params:
    panda_reach: {}         # tf_node.tasks.panda_reach.PandaReachParams overrides
stats_rate_hz: 2.0
checkpoint_path: rl_panda.pt
