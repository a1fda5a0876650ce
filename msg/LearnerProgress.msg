# The learner host's pace (tf_node.remote), for RL actor hosts: their rate limiter and their random-action
# warm-up read it. Sent every remote.progress_period_s whether or not the version moved (the parameter
# broadcast goes out only when it does, and not at all before learning starts). A few hundred bytes.
Header header
string run_id
uint64 parameter_version
uint64 updates              # learner updates so far (all learners of this host)
uint64 inserted             # transitions its replay memory took since the start (every actor host and local actor)
uint64 min_size             # replay.min_size: learning, and the update-per-transition count, start there
float32 updates_per_sample  # learners.updates_per_sample (0: the learners are not paced, no actor waits)
bool learning               # false while ~stop_learning holds the learners: no actor waits for them
string[] senders            # actor hosts heard from ...
uint64[] rows_received      # ... and the rows accepted from each (an actor host tells its rows in flight)
