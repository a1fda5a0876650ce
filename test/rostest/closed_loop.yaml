# tf_node config of the closed-loop rostests: the demo loop, small and fast.
seed: 1
model:
  input_shapes: [[3]]
  output_shape: [3]
  hidden: [32, 32]
learners:
  count: 1
  mode: process
  batch_size: 16
  max_updates_per_s: 400
replay:
  capacity: 2000
  min_size: 300
transfer:
  files: [demo_linear.py, closed_loop_echo.py]   # this folder first, then transfer_functions/
  watch: true
  watch_period_s: 0.2
stats_rate_hz: 10
checkpoint_path: /tmp/tf_node_rostest_checkpoint.pt
