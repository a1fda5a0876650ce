# tf_node config of the VDP study's drive stage: the trained network steers the Husky, no learning.
# roslaunch tf_node vdp_drive.launch checkpoint:=data/vdp/online.pt
seed: 0
model:
  kind: mlp
  input_shapes: [[2]]
  output_shape: [2]
  hidden: [50, 50, 50]
  activation: relu
  threads: 1
learners:
  count: 1
  mode: serial
  start_learning: false    # only act with the loaded network
actors:
  namespaces: [husky]
transfer:
  files: [vdp_husky.py]
  watch: true
  params:
    mu: 1.0
    steering:
      linear_gain: 0.2
      linear_min: 0.1
      linear_max: 0.4
      angular_gain: 10.0
      angular_max: 2.0
load_checkpoint: ../data/vdp/online.pt
