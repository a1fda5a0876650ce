# Like gazebo_msgs/LinkState: link_name is "model::link"; reference_frame "" or "world".
string link_name
geometry_msgs/Pose pose
geometry_msgs/Twist twist
string reference_frame
