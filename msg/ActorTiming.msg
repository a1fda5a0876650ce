# Timing of one actor's control loop over the last reporting window (thesis figure 7's stages).
# receive: message arrival to tensor; compute: model forward; publish: tensor to message and publish;
# save: store into the replay memory; others: time between the end of one step and the start of the next.
Header header
uint32 actor
uint64 steps               # total steps of this actor since start
uint32 window_steps        # steps in this window
float32 rate_hz            # steps per second over the window
float32 loop_ms_median     # receive + compute + publish + save
float32 loop_ms_p99
float32 loop_ms_max
float32 receive_ms_median
float32 compute_ms_median
float32 publish_ms_median
float32 save_ms_median
float32 others_ms_median
