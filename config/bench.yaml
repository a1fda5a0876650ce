# tf_node config of the actor-loop benchmark (python -m tf_node.bench.run; docs/bench.md).
# The benchmark overrides model.hidden, learners.count/mode, actors.namespaces and timing_log per run.
seed: 0
model:
  kind: mlp
  input_shapes: [[3]]      # bench/state: 3 floats (std_msgs/Float32MultiArray)
  output_shape: [3]        # bench/action: 3 floats
  hidden: [50, 50, 50]
  activation: relu
  threads: 1
learners:
  count: 1
  mode: process            # own interpreter: the actor never waits for the learner's hold on the GIL
  batch_size: 5            # the thesis's VDP learner: Adam 1e-3, MSE, batch 5
  learning_rate: 0.001
  max_updates_per_s: 0     # as fast as it can: the benchmark measures how much the actor leaves it
  cpus: [1]                # a core of its own (this machine has two)
  publish_every: 10       # a new snapshot every 10 updates (~10 ms): each publication and each actor refresh copies the model
replay:
  capacity: 500
  min_size: 250
actors:
  namespaces: [""]
  cpus: [0]                # the actor and the world nodes share the other core: they take turns anyway
  realtime_priority: 10    # SCHED_FIFO where the machine grants it: nothing else takes the core mid-step (issue 6)
  timing_detail: false     # on in the benchmark's timing_detail variants only: it costs ~9 us a round trip
  update_period_steps: 1
transfer:
  files: [bench_loop.py]
  watch: false
ros:
  queue_size: 1
  tcp_nodelay: true
stats_rate_hz: 1.0
