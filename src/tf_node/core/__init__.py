"""The ROS-free multi actor-learner system: parameters, replay memory, actor, learner, offline trainer.

Nothing here imports rospy. The actor is fed messages by whoever owns the subscribers (the ROS adapter,
or a fake in tests) and the learners run serially, in threads or in processes (:mod:`tf_node.core.runner`).
"""
