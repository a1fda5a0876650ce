# tf_node config of the VDP study's record stage (issue 15): the Husky driven by the exact field (the
# steering TF's steer_with: field), with the online stage's respawns, recorded into a bag (record:=true) to
# train offline from. Every key: src/tf_node/config.py.
# roslaunch tf_node vdp_online.launch config:=$(rospack find tf_node)/config/vdp_record.yaml record:=true
seed: 0
model:
  kind: mlp
  input_shapes: [[2]]      # the Husky's (x, y)
  output_shape: [2]        # the oscillator velocity (x', y') of equation 3.1
  hidden: [50, 50, 50]     # three hidden ReLU layers of 50, linear output (thesis figure 10)
  activation: relu
  threads: 1
learners:
  count: 1
  mode: serial             # stepped by the actor after each step: with the lockstep world, a seed repeats a run
  updates_per_step: 1
  optimizer: adam
  learning_rate: 0.001     # thesis: Adam, 1e-3
  loss: mse
  batch_size: 5            # thesis: 5
  start_learning: false    # recording only: the network is not trained here
replay:
  capacity: 500            # thesis: 500
  min_size: 250            # thesis: learning starts at 250
actors:
  namespaces: [husky]      # the world's namespace: odom and cmd_vel resolve to /husky/odom, /husky/cmd_vel
transfer:
  files: [vdp_husky.py]    # transfer_functions/vdp_husky.py
  watch: false
  params:
    mu: 1.0                # oscillator damping of the supervisor (3.1)
    steer_with: field      # the exact field steers, not the (untrained) network
    steering:              # equations 3.4 and 3.5 (tf_node.studies.vdp.steering.SteeringConstants)
      linear_gain: 0.2
      linear_min: 0.1
      linear_max: 0.4
      angular_gain: 10.0
      angular_max: 2.0
checkpoint_path: ../data/vdp/record.pt
