"""Learners across hosts: one torch.distributed data-parallel group (docs/distributed.md), ROS-free."""
