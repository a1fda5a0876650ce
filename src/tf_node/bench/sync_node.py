"""tf_node with its TF action publishers synchronous (rospy ``queue_size=None``): a benchmark variant only.

The node's adapter advertises TF topics with ``queue_size=ros.queue_size`` (1), so ``publish()`` hands the
serialized message to a rospy writer thread, which then has to win the interpreter lock from the actor
thread before the action leaves. Published synchronously, the actor's thread writes the socket itself.
This wrapper measures that design (the ``sync_publish`` entry of the benchmark) without changing the node.
"""
import rospy

from tf_node.ros import adapter


def _advertise(self, topic, msg_type):
    return rospy.Publisher(topic, msg_type, queue_size=None, tcp_nodelay=self.tcp_nodelay)


adapter.RosAdapter.advertise = _advertise

if __name__ == "__main__":  # spawned learner processes import this module too: no node of their own
    from tf_node.ros.node import main

    main()
