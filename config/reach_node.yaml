# tf_node config of the UR10 reaching study (docs/reach.md). The study (run_all) overrides the data set,
# checkpoint, epochs, and transfer.params.loop per run; roslaunch tf_node reach_closed_loop.launch uses it as is.
seed: 0
model:
  kind: reach_cnn
  input_shapes: [[4, 64, 64], [6]]   # preprocessed colour + depth image (params.image_size), joint states
  output_shape: [6]                  # goal joints (open loop) or next waypoint (closed loop): a fixed output
                                     # layer steps <= goal_step rad toward the net's goal estimate (reach_cnn.py)
  kwargs: {channels: [16, 32, 32], kernel: 5, stride: 2, hidden: [128, 64], residual: false, goal_step: 0.2}
  threads: 1
learners:
  count: 1
  mode: serial
  optimizer: adam
  learning_rate: 0.001                # the thesis: Adam 1e-3, batch 10, MSE
  loss: mse
  batch_size: 10
  start_learning: false               # the reaching nets are trained offline; online the node only acts
actors:
  namespaces: [""]
transfer:
  files: [ur10_reach.py]
  watch: false
  params: {image_size: 64, depth: true, loop: closed, step_seconds: 0.25, goal_seconds: 3.0}
offline:
  enabled: true
  dataset: ../data/reach/uniform/step_train.npz
  test_dataset: ../data/reach/uniform/step_test.npz
  test_batch: 300
  batch_size: 10
  max_epochs: 10
  eval_every: 200
  log_csv: ../data/reach/uniform/closed_uniform_offline.csv
checkpoint_path: ../data/reach/uniform/closed_final.pt
