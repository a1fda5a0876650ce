# A second transfer-function file for tf_node_closed_loop.test, loaded beside transfer_functions/demo_linear.py:
# it republishes each action on demo/action_echo. tf_node_closed_loop_checks.py breaks this file while the
# node runs (and restores it), checking that the last good version keeps publishing.
from geometry_msgs.msg import Vector3, Vector3Stamped

from tf_node.transfer import action


@action("demo/action_echo", Vector3Stamped)
def echo_action(output, state_msg):
    reply = Vector3Stamped(vector=Vector3(*(float(value) for value in output)))
    reply.header = state_msg.header
    return reply
