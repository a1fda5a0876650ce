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
