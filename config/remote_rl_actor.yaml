# An RL actor host (docs/distributed.md): the Husky goal task's TFs on this host's world, acting on the policy
# the learner host broadcasts (config/remote_rl_learner.yaml) with this host's exploration, its transitions
# sent there. Every key: src/tf_node/config.py.
# roslaunch tf_node remote_actor_host.launch host:=host1 relay:=false \
#     config:=$(rospack find tf_node)/config/remote_rl_actor.yaml world_config:=$(rospack find tf_node)/config/worlds/husky_rl.yaml
seed: 0                    # the learner host's: version 0 is the same network
algorithm:                 # the learner host's rule and bounds (the action selector acts here)
  name: td3
  action_low: [-1.0, -1.5]
  action_high: [1.0, 1.5]
  critic_hidden: [64, 64]
model:
  kind: mlp
  input_shapes: [[5]]
  output_shape: [2]
  hidden: [64, 64]
  activation: relu
learners:
  count: 0                 # the learners are on the learner host
  mode: thread
  # Hold an actor step back while the learner host reports more than this many updates behind its ratio
  # (it is seen remote.progress_period_s + remote.batch_period_s late: allow those steps on top).
  max_update_lag: 50
  max_wait_s: 1.0
actors:
  namespaces: [husky]      # /host1/husky/odom, cmd_vel, set_model_state
  exploration: [0.1]
episodes:
  max_steps: 150
  random_steps: -1         # random actions until the learner host's replay holds its replay.min_size
  eval_every_steps: 2000   # this host's env steps; actor 0 of this host evaluates, on ~evaluation
  eval_episodes: 5
transfer:
  files: [rl_husky_goal.py]
  watch: true
  params:
    start_z: 0.02
    husky_goal: {}
remote:
  role: actor
checkpoint_path: remote_rl_actor.pt
