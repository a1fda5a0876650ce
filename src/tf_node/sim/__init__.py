"""bullet_sim: the pybullet world that stands in for Gazebo, for any robot (docs/worlds.md).

ROS-free except ``robot_node.py`` (the world node, scripts/bullet_world), ``node_params.py`` (what it reads of
its parameters), ``ros_messages.py`` (its message conversions) and ``spawn.py`` (scripts/spawn_model). The rooms, by what they do:

- the world: ``world`` (pybullet client, models, stepping, reset), ``robot_world`` (robots, controllers and
  sensors in one world), ``scene`` (the world YAML and the robots' specs), ``lockstep`` (when it advances);
- a robot: ``description`` (URDF and xacro), ``robot`` (joints' interfaces and state), ``kinematics``;
- ``controllers/`` (ros_control's controllers), ``sensors/`` (Gazebo's sensor plugins), ``outputs`` (what both
  hand the node to publish), ``trajectory`` (joint trajectories);
- handles for ROS-free code: ``arm`` (a robot under a trajectory controller), ``wheeled`` (under a diff drive);
- the thesis's robots as configuration: ``thesis_husky``, ``thesis_ur10``;
- measurements: ``husky_tracking``, ``bench``; and the classes they compare against, ``husky`` (HuskyWorld) and
  ``ur10`` (Ur10World), with their ``config`` (WorldConfig): the worlds before the generic one, kept as
  ``make sim-bench``'s baseline only.
"""
