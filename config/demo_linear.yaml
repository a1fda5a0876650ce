# tf_node config of the demo closed loop (launch/demo_linear.launch). Every key: src/tf_node/config.py.
seed: 0
model:
  kind: mlp
  input_shapes: [[3]]      # demo/state: x, y, z
  output_shape: [3]        # demo/action: x, y, z
  hidden: [50, 50, 50]
  activation: relu
learners:
  count: 1
  mode: process            # the learner in its own process: the actor keeps its latency
  batch_size: 16
  learning_rate: 0.001
  max_updates_per_s: 500   # leave the demo's two cores some air
replay:
  capacity: 2000
  min_size: 100
actors:
  namespaces: [""]
transfer:
  files: [demo_linear.py]
  watch: true
  params:
    action_scale: 1.0
checkpoint_path: /tmp/tf_node_demo_checkpoint.pt
