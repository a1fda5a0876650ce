# One learner's progress, published at a fixed rate by tf_node.
Header header
uint32 learner
uint64 updates             # optimizer steps done by this learner
float32 loss               # loss of the last mini-batch
float32 loss_ema           # exponential moving average of the loss (alpha 0.05)
float32 updates_per_s      # over the last reporting window
uint64 parameter_version   # version of the shared parameters after this learner's last update
uint64 skipped_updates     # mini-batches skipped: a non-finite loss, or an update that raised (counted, not fatal)
# Where this learner's time went, seconds summed since its first start (tf_node.core.learner's timing columns):
float64 sample_s           # sampling mini-batches from the replay memory
float64 update_s           # algorithm.update (the optimizer steps)
float64 publish_s          # publishing a parameter version to the actors
float64 paced_s            # idle: the rate limit allowed no update (learners.updates_per_sample, max_updates_per_s)
float64 idle_s             # idle otherwise: held, not learning, the replay below min_size
float64 loop_s             # the learner loop's whole time (the rest: commands, stats, the loop's checks)
