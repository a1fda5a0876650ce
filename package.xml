<?xml version="1.0"?>
<package format="3">
  <name>tf_node</name>
  <version>0.1.0</version>
  <description>
    A reusable ROS 1 node hosting a PyTorch multi actor-learner system, wired to ROS topics by
    user-written transfer-function scripts, and a pybullet robot node (Husky, UR10) standing in for Gazebo.
  </description>
  <maintainer email="maintainers@tf-node.org">tf_node maintainers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>rosgraph_msgs</depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>  <!-- robot_world.launch: tf of every link, as Gazebo users run it -->
  <exec_depend>visualization_msgs</exec_depend>   <!-- the studies' rviz markers (tf_node_markers) -->
  <exec_depend>rviz</exec_depend>                 <!-- rviz:=true -->
  <test_depend>cv_bridge</test_depend>   <!-- the UR10 rostest checks images with it -->
  <exec_depend>python3-yaml</exec_depend>
  <!-- torch, pybullet, opencv-python-headless: pinned in requirements.txt (pip, see tools/setup.sh). -->

  <test_depend>rostest</test_depend>
</package>
