# A ground plane and nothing else (Gazebo's empty_world), at the thesis's 4 ms physics step, 20 ms control.
time_step: 0.004
control_period_steps: 5
