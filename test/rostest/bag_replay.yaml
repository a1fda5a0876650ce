# tf_node for bag_replay.test: the VDP TFs, learning online from a recording played as its world.
seed: 0
model:
  kind: mlp
  input_shapes: [[2]]
  output_shape: [2]
  hidden: [32, 32]
learners:
  count: 1
  mode: serial             # one update per played state: the counts the test checks are exact
  updates_per_step: 1
  batch_size: 5
  exit_after_updates: 400  # the second play ends the run: checkpoint written, node gone
replay:
  capacity: 500
  min_size: 20
actors:
  namespaces: [husky]
transfer:
  files: [vdp_husky.py]
  watch: false
  params: {mu: 1.0}
ros:
  # Every played state stepped: with the default 1 (the newest state only, as a live world wants) a stall of the
  # node longer than the play period (20 ms) drops a state; it did in 2 of the 42 runs in this machine's logs.
  queue_size: 100
checkpoint_path: /tmp/tf_node_bag_replay_test/replay.pt
stats_rate_hz: 10.0
