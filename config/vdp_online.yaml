# tf_node config of the VDP study's online stage (thesis 3.1): the Husky drives, the actor acts and stores
# experience, the learner trains from the replay memory. Every key: src/tf_node/config.py.
# roslaunch tf_node vdp_online.launch   (the study writes one copy per trial with its seed and paths)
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
  start_learning: true
replay:
  capacity: 500            # thesis: 500
  min_size: 250            # thesis: learning starts at 250
actors:
  namespaces: [husky]      # the world's namespace: odom and cmd_vel resolve to /husky/odom, /husky/cmd_vel
transfer:
  files: [vdp_husky.py]    # transfer_functions/vdp_husky.py
  watch: true
  params:
    mu: 1.0                # oscillator damping of the supervisor (3.1)
    steering:              # equations 3.4 and 3.5 (tf_node.studies.vdp.steering.SteeringConstants)
      linear_gain: 0.2
      linear_min: 0.1
      linear_max: 0.4
      angular_gain: 10.0
      angular_max: 2.0
evaluation:
  dataset: ../data/vdp/test.npz   # made on first use by make_data (below)
  every_updates: 100
  batch: 100               # thesis: 100 random test samples per evaluation
  log_csv: ../data/vdp/online_eval.csv
checkpoint_path: ../data/vdp/online.pt
# data/ is not in git: on a fresh clone the node makes the VDP data sets above (data/vdp/train.npz, test.npz;
# 5,000 + 2,000 samples of seed 0, the same as `python -m tf_node.studies.vdp.dataset --out data/vdp`) first.
make_data: tf_node.studies.vdp.dataset --out ../data/vdp --seed 0
