# An actor host of the VDP study across hosts (docs/distributed.md): the Husky world's actor, acting on the
# parameters the learner host broadcasts and sending its experience there. Every key: src/tf_node/config.py.
# roslaunch tf_node remote_actor_host.launch host:=host1   (remote.host is set from the launch arg)
seed: 0                    # the same model initialisation as the learner host: version 0 is the same network
model:
  kind: mlp
  input_shapes: [[2]]
  output_shape: [2]
  hidden: [50, 50, 50]
  activation: relu
  threads: 1
learners:
  count: 0                 # the learners are on the learner host
  mode: thread
actors:
  namespaces: [husky]      # odom and cmd_vel resolve in the launch file's host namespace: /host1/husky/odom
transfer:
  files: [vdp_husky.py]
  watch: true
  params:
    mu: 1.0
    steering: {linear_gain: 0.2, linear_min: 0.1, linear_max: 0.4, angular_gain: 10.0, angular_max: 2.0}
remote:
  role: actor
  batch_rows: 50           # experience leaves in batches of 50 rows ...
  batch_period_s: 0.1      # ... or every 0.1 s
checkpoint_path: remote_actor.pt
