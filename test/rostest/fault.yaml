# tf_node of the fault suite (test/rostest/fault_*.test): the VDP online loop on /husky (vdp_husky.py), a
# learner process, automatic checkpoints every second and load_checkpoint: auto, so that a respawned node
# goes on from where it was. The tests set checkpoint_path to a fresh folder per run.
seed: 0
model:
  input_shapes: [[2]]
  output_shape: [2]
  hidden: [50, 50, 50]
learners:
  count: 1
  mode: process
  batch_size: 5
  max_updates_per_s: 500   # leave the 2-core machine some room for the worlds and the checker
replay:
  capacity: 2000
  min_size: 50
actors:
  namespaces: [husky]
transfer:
  files: [vdp_husky.py]
  watch: false
  params:
    mu: 1.0
    steering: {linear_gain: 0.2, linear_min: 0.1, linear_max: 0.4, angular_gain: 10.0, angular_max: 2.0}
checkpoint_every_s: 1.0
checkpoint_keep: 3
load_checkpoint: auto
stats_rate_hz: 5.0
