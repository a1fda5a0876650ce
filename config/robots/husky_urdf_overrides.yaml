# Corrections of pybullet_data's husky.urdf (2015), which a Gazebo user would make in the URDF itself
# (robot_world.launch urdf_overrides:=...; docs/worlds.md). They make the generic world's Husky the thesis's:
#  - base_link's centre of mass: the old URDF has it at x = -0.087, which puts two thirds of the weight on the
#    rear axle, so the Husky turned about a point near its rear wheels (0.15 m/s of drift per rad/s of an
#    in-place turn). Clearpath's current husky_description has x = -0.00065 (inertial_link); y and z are the
#    URDF's.
#  - the wheels' effort: the URDF gives the wheel joints no <limit>, so their motors would be unbounded; 100 N m
#    is the torque the calibration of `make husky-tracking` was made with.
urdf_overrides:
  links:
    base_link: {inertial_origin: [-0.00065, -0.00085, 0.09947]}
  joints:
    front_left_wheel: {effort: 100.0}
    front_right_wheel: {effort: 100.0}
    rear_left_wheel: {effort: 100.0}
    rear_right_wheel: {effort: 100.0}
