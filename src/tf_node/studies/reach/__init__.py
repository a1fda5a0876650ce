"""Case study 2 (thesis section 3.2): a UR10 reaching spheres from camera images, open and closed loop.

planner (IK + quintic joint trajectory + waypoints, standing in for MoveIt!), dataset (recorder, shards,
reader, summary), train (through tf_node's offline stage), evaluate (open loop, closed loop in sim),
plots, run_all (``make reach``). See docs/reach.md.
"""
