# tf_node's state, published on ~status and returned by the ~get_status service.
Header header
string phase               # building | offline | running | stopping
bool learning              # learners are updating the parameters
uint64 parameter_version
uint32 actors
uint32 learners
uint64 actor_steps         # summed over actors
uint64 learner_updates     # summed over learners
float32 loss_ema           # mean over learners
uint32 replay_size
uint32 replay_capacity
uint64 replay_inserted
uint64 replay_dropped      # evicted because the memory was full
uint64 samples_rejected    # dropped bad samples (shape, NaN/inf, conversion errors), summed
string[] rejected_reasons  # "reason: count", one entry per reason
string[] transfer_functions  # loaded and running: "file:function"
string[] flawed              # failed: "file:function: message"
uint32[] learner_restarts    # per learner: restarts after it died (SIGKILL, OOM, an exception out of its loop)
uint32[] learners_stopped    # learners that died learners.max_restarts times within restart_window_s: left stopped
uint32 checkpoints_written   # automatic checkpoints (checkpoint_every_s) written by this run
uint32 checkpoints_failed    # automatic checkpoints that failed (retried at the next period)
uint32 checkpoints_loaded    # 1 after a load at start (load_checkpoint), +1 per ~load_checkpoint
string checkpoint_last       # the newest automatic checkpoint written
string checkpoint_loaded     # the checkpoint loaded at start (with load_checkpoint: auto, the one chosen)
uint32[] learner_pids        # process mode: each learner process's pid (0 for a thread), e.g. for the fault suite
string[] checkpoints_skipped # load_checkpoint: auto: each newer checkpoint it skipped (truncated, corrupt), with why
uint64 actor_waits           # RL: times an actor waited on the rate limiter (learners lagging by more than max_update_lag)
uint64 actor_wait_timeouts   # RL: waits given up after learners.max_wait_s
float64 actor_wait_s         # RL: seconds the actors spent waiting there, all together
