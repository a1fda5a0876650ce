# One learner's progress, published at a fixed rate by tf_node.
Header header
uint32 learner
uint64 updates             # optimizer steps done by this learner
float32 loss               # loss of the last mini-batch
float32 loss_ema           # exponential moving average of the loss (alpha 0.05)
float32 updates_per_s      # over the last reporting window
uint64 parameter_version   # version of the shared parameters after this learner's last update
uint64 skipped_updates     # mini-batches skipped: a non-finite loss, or an update that raised (counted, not fatal)
