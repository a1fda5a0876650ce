# tf_node of web_page.test: the VDP online stage (config/vdp_online.yaml) at the demo's size, learning from
# the start, without the study's test set (the page is under test, not the learning), on a scratch copy of
# transfer_functions/vdp_husky.py that web_page_fixture.py makes (the browser test edits it).
seed: 0
model: {kind: mlp, input_shapes: [[2]], output_shape: [2], hidden: [50, 50, 50], activation: relu, threads: 1}
learners: {count: 1, mode: serial, updates_per_step: 1, optimizer: adam, learning_rate: 0.001, loss: mse,
           batch_size: 5, start_learning: true}
replay: {capacity: 500, min_size: 100}
actors: {namespaces: [husky]}
transfer:
  files: [/tmp/tf_node_web_test/vdp_husky.py]
  watch: true
  watch_period_s: 0.5
  params: {mu: 1.0}
checkpoint_path: /tmp/tf_node_web_test/checkpoint.pt
