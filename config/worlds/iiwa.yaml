# An empty world for the iiwa under effort control: a 1 ms physics step (its PID gains in
# config/robots/iiwa_controllers.yaml need it), 20 steps per 20 ms control period.
time_step: 0.001
control_period_steps: 20
