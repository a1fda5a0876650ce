"""rviz views of the studies: visualization_msgs markers built from plain numbers (:mod:`.markers`, no rospy)
and the node that publishes them (:mod:`.node`, ``rviz:=true`` in the studies' launch files)."""
