"""Actor-world pairs on other hosts than the learners', over ROS topics (docs/distributed.md).

The learner host keeps the replay memory and the learners; an actor host runs its worlds and actors on a
local parameter snapshot. Experience goes to the learner host in batches (tf_node/Experience), parameter
versions come back on a latched topic (tf_node/Parameters). Everything here but :mod:`tf_node.remote.ros` is
ROS-free: ``codec`` (rows and tensors to message fields and back, with the checks), ``actor_host`` (the
outbox the actors store into, the snapshot inbox, the lag clock), ``learner_host`` (ingest, broadcast).
A one-host run (``remote.role: local``) uses none of it.
"""
