# The learner host of the VDP study across hosts (docs/distributed.md): the replay memory and the learner,
# fed by remote actor hosts (config/remote_actor.yaml) over ROS. Every key: src/tf_node/config.py.
# roslaunch tf_node remote_learner_host.launch config:=...   (the test writes a copy with its paths and seed)
seed: 0
model:
  kind: mlp
  input_shapes: [[2]]      # the Husky's (x, y)
  output_shape: [2]        # the oscillator velocity (3.1)
  hidden: [50, 50, 50]     # the thesis's network
  activation: relu
  threads: 1
learners:
  count: 1
  mode: process            # no local actor steps it: the learner runs on its own
  optimizer: adam
  learning_rate: 0.001
  loss: mse
  batch_size: 5
  # One update per sample that arrives, as the one-host study's serial learner makes one per actor step.
  updates_per_sample: 1.0
replay:
  capacity: 500
  min_size: 250
actors:
  namespaces: []           # no world on this host: all actors are remote
transfer:
  files: []
  watch: false
evaluation:
  dataset: ../data/vdp/test.npz   # made on first use by make_data (below)
  every_updates: 100
  batch: 100
  log_csv: ../data/vdp/remote_online_eval.csv
remote:
  role: learner
  host: learner
  publish_every_versions: 10   # K: a broadcast every 10 versions ...
  publish_period_s: 0.1        # ... or 0.1 s after the last one (T)
checkpoint_path: ../data/vdp/remote_online.pt
# data/ is not in git: on a fresh clone the node makes the VDP data sets above (data/vdp/train.npz, test.npz;
# 5,000 + 2,000 samples of seed 0, the same as `python -m tf_node.studies.vdp.dataset --out data/vdp`) first.
make_data: tf_node.studies.vdp.dataset --out ../data/vdp --seed 0
