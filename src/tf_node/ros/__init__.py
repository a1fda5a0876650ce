"""The only rospy code of tf_node: the adapter that owns subscribers and publishers, and the node."""
