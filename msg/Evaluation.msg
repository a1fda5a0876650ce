# One evaluation (episodes.eval_episodes episodes without exploration on the held-out set), on ~evaluation.
Header header
uint64 env_steps         # training steps of all actors when it started
uint64 learner_updates   # the learners' updates when it started (the evaluated policy's; before issue #28: at its end)
uint32 episodes
float32 success_rate
float32 mean_return
float32 std_return
float32 mean_steps
