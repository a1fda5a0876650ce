# A contact (bumper) sensor's reading: like gazebo_msgs/ContactsState.
std_msgs/Header header
ContactState[] states
