# A JointTrajectoryController's <name>/state, with the fields of control_msgs/JointTrajectoryControllerState
# (control_msgs is not in Debian): desired, actual and their difference, in joint_names order.
std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error
