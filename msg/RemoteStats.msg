# tf_node.remote's stats (~remote_stats): an actor host's parameter lag and what it sent, or the learner
# host's experience ingest by sending host.
Header header
string host
string role                   # actor | learner
string run_id                 # the learner run (actor hosts: of the snapshot they act on)
# actor hosts
uint64 parameter_version      # the snapshot the actors act on
uint64 learner_version        # the learner host's newest version, as last heard (~parameter_version)
uint64 version_lag            # learner_version - parameter_version (0 when the snapshot is newer)
float32 lag_ms_median         # a learner's publish -> this host's first use of that version, recent versions
float32 lag_ms_last
uint64 rows_sent
uint64 batches_sent
uint64 parameters_received
uint64 parameters_refused
string last_refusal
uint64 learner_updates        # RL: the learner host's updates, as last reported (tf_node/LearnerProgress)
uint64 learner_inserted       # RL: the transitions its replay memory took, as last reported
float32 update_lag            # RL: the updates its ratio allowed by then minus those done (the actors wait on it)
uint64 rate_waits             # RL: actor steps that waited for the learners ...
uint64 rate_timeouts          # ... and those that gave up after learners.max_wait_s
string link                   # the learner host as heard here: up | stale (nothing heard for link_stale_s) |
                              # down (for link_down_s) | waiting (nothing heard yet); version_lag is as last heard
float32 link_stale_s
float32 link_down_s
float32 learner_heard_age_s   # seconds since anything came from the learner host (a broadcast, its
                              # ~parameter_version at its stats_rate_hz, RL: its pace); -1: nothing yet
float32 parameters_age_s      # seconds since the newest parameter version arrived; -1: none yet
uint64 rows_held              # rows waiting to leave: no learner host listens, the link takes no more, or
                              # their batch is not full yet (fewer than remote.batch_rows, batch_period_s)
# learner host (rows_dropped and dropped: actor hosts too)
string[] senders              # actor hosts heard from
uint64[] rows_received        # rows accepted from each sender
uint64[] sender_versions      # the parameter version each sender last acted on
uint64 rows_dropped           # learner host: rows of the batches it dropped; actor host: rows its hold could not keep
string[] dropped              # learner host: "host reason: batches"; actor host: "reason: rows" (no_learner_host,
                              # link_full: see docs/distributed.md)
float32 ingest_rows_per_s
uint64 broadcasts
