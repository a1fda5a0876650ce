# tf_node config of the VDP study's offline stage: train on the stored data set before any actor runs.
# roslaunch tf_node vdp_offline.launch; when ~get_status answers, the stage is done (save with ~save_checkpoint).
seed: 0
model:
  kind: mlp
  input_shapes: [[2]]
  output_shape: [2]
  hidden: [50, 50, 50]
  activation: relu
  threads: 1
learners:
  count: 1                 # offline: one learner, one seeded loop
  mode: serial
  optimizer: adam
  learning_rate: 0.001
  loss: mse
  batch_size: 5
actors:
  namespaces: [husky]
transfer:
  files: [vdp_husky.py]
  watch: false
  params:
    mu: 1.0
offline:
  enabled: true
  dataset: ../data/vdp/train.npz        # 5,000 uniform samples
  test_dataset: ../data/vdp/test.npz    # 2,000 more
  test_batch: 100
  batch_size: 5
  max_epochs: 0
  max_updates: 5000
  eval_every: 100
  log_csv: ../data/vdp/offline.csv
checkpoint_path: ../data/vdp/offline.pt
# data/ is not in git: on a fresh clone the node makes the VDP data sets above (data/vdp/train.npz, test.npz;
# 5,000 + 2,000 samples of seed 0, the same as `python -m tf_node.studies.vdp.dataset --out data/vdp`) first.
make_data: tf_node.studies.vdp.dataset --out ../data/vdp --seed 0
