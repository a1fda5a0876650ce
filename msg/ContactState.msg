# One touching pair, with the fields of gazebo_msgs/ContactState that bullet gives (gazebo_msgs is not in
# Debian): names are "model::link".
string info
string collision1_name
string collision2_name
geometry_msgs/Wrench total_wrench
geometry_msgs/Vector3[] contact_positions
geometry_msgs/Vector3[] contact_normals
float64[] depths
