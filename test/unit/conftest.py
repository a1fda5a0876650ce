"""Shared by every unit test: torch computes on one thread in the test processes.

make unit runs two pytest workers on this machine's two cores. At torch's default of one thread per core each
worker's small matrix products waited on a sibling thread that the other worker, or a node a test started,
held: test_rule_learns_a_one_step_task_serial_and_seeded[td3] took 40 s beside two busy processes at two
threads and 13 s at one, and its three cases 625 s of a loaded tier's 1,324 s. tf_node's own learners and
actors set their thread counts from the config in the processes they start; this only sets the tests' own.
"""
import torch

torch.set_num_threads(1)
