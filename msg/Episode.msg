# One finished RL episode of one actor, published on ~episodes (algorithm.name td3, ddpg or sac).
Header header
uint32 actor
bool evaluation          # an evaluation episode: no exploration, its transitions were not stored
uint32 steps
float32 episode_return   # sum of the rewards
bool success             # what the @episode_end TF said
bool terminal            # ended in a terminal state (false: the time limit cut it)
uint64 env_steps         # training steps of all actors so far
