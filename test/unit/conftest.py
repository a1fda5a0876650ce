"""Shared by every unit test: torch computes on one thread in the test processes.

make unit runs two pytest workers on this machine's two cores. At torch's default of one thread per core each
worker's small matrix products waited on a sibling thread that the other worker, or a node a test started,
held: test_rule_learns_a_one_step_task_serial_and_seeded[td3] took 40 s beside two busy processes at two
threads and 13 s at one, and its three cases 625 s of a loaded tier's 1,324 s. tf_node's own learners and
actors set their thread counts from the config in the processes they start; this only sets the tests' own.
"""
import torch

torch.set_num_threads(1)


def pytest_configure(config):
    config.addinivalue_line("markers", "long: a test of tens of seconds (a whole tiny run); started first")


def pytest_collection_modifyitems(items):
    """The ``long`` tests first (a stable sort keeps every other test's order): pytest-xdist hands tests out in
    this order, so the tier's three tiny runs (the soak, the benchmark and the RL study, about 2 min between
    them) start at once on both workers and the short tests fill in around them, instead of one of them
    starting near the end and running on while the other worker has nothing left."""
    items.sort(key=lambda item: item.get_closest_marker("long") is None)
