# ---------------------------------------------------------------------------------------------------------
# Transfer functions of the actor-loop benchmark (python -m tf_node.bench.run, docs/bench.md).
#
# The benchmark's world-state node publishes a 3-float std_msgs/Float32MultiArray on `bench/state` (the
# message of the bare rospy floor) and waits for the action on `bench/action`. `layout.data_offset` carries
# the step number, copied into the action so the world node knows which state an action answers.
# The supervisor reads the same state message (target = a fixed linear controller of the state), so every
# step stores a complete sample without any pairing work and the learner always has data.
# ---------------------------------------------------------------------------------------------------------
import torch
from std_msgs.msg import Float32MultiArray

from tf_node.transfer import action, supervisor, world_state

# The hidden controller the network learns (the demo's): target = CONTROLLER @ state.
CONTROLLER = torch.tensor([[0.5, -1.0, 0.0], [0.0, 1.0, 0.3], [1.0, 0.0, -0.5]])


@world_state("bench/state", Float32MultiArray)
def bench_state(msg):
    """3 floats -> model input [3]."""
    return torch.tensor(msg.data, dtype=torch.float32)


@supervisor("bench/state", Float32MultiArray)
def bench_target(msg):
    """Same message: the learning target computed from the state itself."""
    return CONTROLLER @ torch.tensor(msg.data, dtype=torch.float32)


@action("bench/action", Float32MultiArray)
def bench_action(output, state_msg):
    """Model output [3] -> action, tagged with the state's step number."""
    reply = Float32MultiArray(data=output.tolist())
    reply.layout.data_offset = state_msg.layout.data_offset
    return reply
