# The learner host of RL across hosts (docs/distributed.md): TD3 on the Husky goal task (config/rl_husky_goal.yaml's
# rule), its replay memory fed by RL actor hosts (config/remote_rl_actor.yaml). Every key: src/tf_node/config.py.
# roslaunch tf_node remote_learner_host.launch config:=$(rospack find tf_node)/config/remote_rl_learner.yaml
seed: 0
algorithm:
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
  count: 1
  mode: process
  learning_rate: 0.001
  batch_size: 128
  # One update per transition that arrives from the actor hosts (SB3's train_freq=1, gradient_steps=1); the
  # actor hosts read this ratio from the learner host's pace (tf_node/LearnerProgress).
  updates_per_sample: 1.0
replay:
  capacity: 100000
  min_size: 1000           # learning starts; the actor hosts act at random until this replay holds this many
actors:
  namespaces: []           # all worlds are on actor hosts
transfer:
  files: []
  watch: false
remote:
  role: learner
  host: learner
  progress_period_s: 0.1   # the pace every 0.1 s: the actor hosts' rate limiter sees the learners this late
checkpoint_path: remote_rl.pt
