# Transfer functions of the tf_node closed-loop rostest: a copy of transfer_functions/demo_linear.py that
# tf_node_closed_loop_checks.py breaks and restores while the node runs. Do not edit by hand during a test.
import torch
from geometry_msgs.msg import Vector3, Vector3Stamped

from tf_node.transfer import action, supervisor, world_state


@world_state("demo/state", Vector3Stamped)
def state_to_input(msg):
    """World state message -> model input (shape model.input_shapes[0] = [3])."""
    v = msg.vector
    return torch.tensor([v.x, v.y, v.z])


@supervisor("demo/target", Vector3Stamped)
def target_from_supervisor(msg):
    """Supervising signal -> learning target (shape model.output_shape = [3])."""
    v = msg.vector
    return torch.tensor([v.x, v.y, v.z])


@action("demo/action", Vector3Stamped)
def output_to_action(output, state_msg, params):
    """Model output (1-D tensor) -> action message, stamped like the state it answers.

    `params` is the `transfer.params` mapping of the node's config.
    """
    x, y, z = (float(value) * params.get("action_scale", 1.0) for value in output)
    reply = Vector3Stamped(vector=Vector3(x, y, z))
    reply.header = state_msg.header
    return reply
