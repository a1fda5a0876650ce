"""Case study 1 (thesis section 3.1): the Husky steered onto the Van der Pol limit cycle.

ROS-free building blocks: :mod:`.oscillator` (field 3.1, limit cycle), :mod:`.steering` (equations 3.3 to
3.5), :mod:`.dataset` (uniform samples). The stages :mod:`.offline`, :mod:`.online` and
:mod:`.trajectories` drive tf_node and the bullet world through roslaunch; :mod:`.evaluate` and
:mod:`.plots` turn their logs into ``results/vdp``; :mod:`.run_all` orchestrates the whole study.
"""
