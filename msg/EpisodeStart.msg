# An RL actor's episode starting, on ~episode_starts (algorithm.name td3, ddpg or sac). A recording of it
# (record:=true) lets a bag data set start the recorded episodes where the node did: tf_node.data.bags runs
# the @episode_reset TF again at this point, with the same evaluation flag and held-out index.
Header header            # stamp: states stamped up to it came before the reset took effect (the state the reset
                         # ran at; from a real-time world, the world's time when the reset returned)
uint32 actor
uint32 number            # episodes this actor has started (the first is 1)
bool evaluation          # an evaluation episode (its transitions are not stored)
int32 eval_index         # which held-out episode of an evaluation; -1 in a training episode
uint32 attempts          # reset TF calls it took, the successful one included (each may draw from episode.rng)
