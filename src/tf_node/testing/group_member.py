"""One member of a learner group for the tests (tf_node.distributed): a real Learner on a replay of identical
rows, so its batches (and so the group's averaged gradients) are known; writes its parameters after each
update to ``out`` (``torch.save``), or the refusal's message.

python -m tf_node.testing.group_member RANK WORLD ADDR PORT HIDDEN SEED OUT [UPDATES]
"""
from __future__ import annotations

import sys

import torch

from tf_node.config import LearnerConfig, LearnerGroupConfig
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory
from tf_node.models.mlp import MLP


def member_row(rank: int):
    """Rank r's one training row (every batch is five copies of it)."""
    g = torch.Generator().manual_seed(100 + rank)
    return torch.rand(2, generator=g), torch.rand(2, generator=g)


def agreed(hidden):
    return {"model.hidden": list(hidden), "learners.learning_rate": 0.01, "learners.batch_size": 5}


def run_member(rank: int, world: int, addr: str, port: int, hidden, seed: int, out: str, updates: int = 3) -> None:
    from tf_node.core.learner import Learner
    from tf_node.distributed.group import GroupRefused, join, leave

    torch.manual_seed(seed)  # every member its own seed: the group must still start from rank 0's network
    model = MLP([[2]], [2], list(hidden))
    replay = ReplayMemory([[2]], [2], capacity=5)
    x, y = member_row(rank)
    for _ in range(5):
        replay.add([x], y)
    group = LearnerGroupConfig(world_size=world, rank=rank, master_addr=addr, master_port=port, timeout_s=30.0,
                               agreed=agreed(hidden))
    config = LearnerConfig(count=1, mode="thread", learning_rate=0.01, batch_size=5, group=group)
    learner = Learner(0, model, replay, ParameterStore(model), config, seed)
    try:
        join(learner, group)
    except GroupRefused as error:
        torch.save({"refused": str(error)}, out)
        return
    states = [{k: v.clone() for k, v in model.state_dict().items()}]
    for _ in range(updates):
        learner.step()
        states.append({k: v.clone() for k, v in model.state_dict().items()})
    leave()
    torch.save({"states": states}, out)


if __name__ == "__main__":
    rank, world, addr, port, hidden, seed, out = sys.argv[1:8]
    run_member(int(rank), int(world), addr, int(port), [int(h) for h in hidden.split(",")], int(seed), out,
               int(sys.argv[8]) if len(sys.argv) > 8 else 3)
