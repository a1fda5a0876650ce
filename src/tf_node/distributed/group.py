"""A learner group across hosts: rendezvous with a config check, then gradients all-reduced every step.

``join(learner, group)`` is what a learner process does when ``learners.group.world_size > 1``:

1. **Rendezvous** on rank 0's ``torch.distributed.TCPStore``: every member posts the keys it must share with
   the others (``learners.group.agreed``: model, algorithm, the learners' hyperparameters); rank 0 compares
   each member's with its own and posts a verdict. A member with another value is refused with an error
   naming the key, the value on each side and the ranks; so is everyone else (nobody waits for it).
2. ``init_process_group`` over the same store (gloo on CPU, nccl on GPUs), and rank 0's parameters are
   broadcast: every member starts from the same network whatever its seed.
3. Each optimizer is wrapped in :class:`AllReduceOptimizer`: before a step, the gradients of all members
   are summed (one all-reduce of one flat buffer) and divided by the group's size, so every member takes the
   same step and the networks stay equal, as DistributedDataParallel keeps them. torch.distributed.rpc is
   not used (maintenance mode, deprecated in current PyTorch docs).

The group steps together: before each step the members vote (:meth:`Group.vote`), and all step or none,
so the slowest member (or one held for a checkpoint, or not learning) sets the pace; a collective waits at
most ``timeout_s``.
"""
from __future__ import annotations

import datetime
import json
import time
from typing import Any, Dict, Iterator, List, Optional

import torch
import torch.distributed as dist

from tf_node.config import ConfigError, LearnerGroupConfig

VERDICT = "tf_node/verdict"
VERDICT_READ = "tf_node/verdict_read"
"""How many members other than rank 0 have read a refusal (rank 0 waits for all of them before it leaves)."""


class GroupRefused(ConfigError):
    """A member whose configuration differs from rank 0's; the message names the key."""


def _store(group: LearnerGroupConfig) -> dist.TCPStore:
    return dist.TCPStore(group.master_addr, group.master_port, group.world_size, group.rank == 0,
                         timeout=datetime.timedelta(seconds=group.timeout_s), wait_for_workers=False)


def differences(mine: Dict[str, Any], theirs: Dict[str, Any]) -> List[str]:
    """The keys whose values differ (or that one side lacks), sorted."""
    return sorted(key for key in set(mine) | set(theirs) if mine.get(key, "<missing>") != theirs.get(key, "<missing>"))


def rendezvous(group: LearnerGroupConfig, store: Optional[dist.TCPStore] = None) -> dist.TCPStore:
    """Post this member's keys and wait for rank 0's verdict; raises :class:`GroupRefused` naming the key."""
    store = store or _store(group)
    store.set(f"tf_node/keys/{group.rank}", json.dumps(group.agreed, sort_keys=True))
    if group.rank == 0:
        verdict = ""
        for rank in range(1, group.world_size):
            theirs = json.loads(store.get(f"tf_node/keys/{rank}"))  # waits up to timeout_s for that member
            wrong = differences(group.agreed, theirs)
            if wrong:
                key = wrong[0]
                verdict = (f"learners.group: rank {rank} has {key} = {theirs.get(key, '<missing>')!r}, rank 0 "
                           f"{group.agreed.get(key, '<missing>')!r}" + (f" (and {len(wrong) - 1} more keys)"
                                                                         if len(wrong) > 1 else ""))
                break
        store.set(VERDICT, verdict or "ok")
    verdict = store.get(VERDICT).decode()
    if verdict != "ok":
        if group.rank == 0:
            _wait_until_read(store, group)
        else:
            store.add(VERDICT_READ, 1)
        raise GroupRefused(f"refused at the rendezvous on {group.master_addr}:{group.master_port}: {verdict}")
    return store


def _wait_until_read(store: dist.TCPStore, group: LearnerGroupConfig) -> None:
    """Rank 0 hosts the store: leaving at once would close it under the members still reading the verdict
    (under load they read it after rank 0 had gone, and failed with 'Failed to recv' instead of the reason).
    It stays until each has said it read it, at most ``timeout_s``."""
    deadline = time.monotonic() + group.timeout_s
    while store.add(VERDICT_READ, 0) < group.world_size - 1 and time.monotonic() < deadline:
        time.sleep(0.01)


class Group:
    """This process's membership: the vote before each step and the step every member must take part in."""

    def __init__(self, optimizers: Dict[str, "AllReduceOptimizer"]):
        self.optimizers = optimizers
        self._vote = torch.zeros(1, dtype=torch.int32)

    def vote(self, ready: bool) -> bool:
        """True when every member can step now. Every member votes in every turn of its loop, also while held,
        stopped or waiting for samples, so a member that cannot step holds the others instead of leaving
        them in a gradient all-reduce it will not join (a hold for a checkpoint, ~stop_learning on one host)."""
        self._vote[0] = int(ready)
        dist.all_reduce(self._vote, op=dist.ReduceOp.MIN)
        return bool(self._vote[0])

    def after_step(self) -> None:
        """An optimizer the update did not step (a non-finite loss skips it) still joins the all-reduce with zero
        gradients, so the collectives stay in order and this member takes the others' averaged step."""
        for optimizer in self.optimizers.values():
            if not optimizer.stepped:
                optimizer.zero_grad(set_to_none=True)
                optimizer.step()
            optimizer.stepped = False


def join(learner, group: LearnerGroupConfig) -> Group:
    """Make ``learner`` (a :class:`tf_node.core.learner.Learner`) a member of the group."""
    store = rendezvous(group)
    dist.init_process_group(group.backend, store=dist.PrefixStore("tf_node/pg", store), rank=group.rank,
                            world_size=group.world_size, timeout=datetime.timedelta(seconds=group.timeout_s))
    with torch.no_grad():
        for tensor in _tensors(learner.algorithm):
            dist.broadcast(tensor, src=0)
    learner.optimizers = {name: AllReduceOptimizer(optimizer, group.world_size)
                          for name, optimizer in learner.optimizers.items()}
    return Group(learner.optimizers)


def leave() -> None:
    if dist.is_initialized():
        dist.destroy_process_group()


def _tensors(module: torch.nn.Module) -> Iterator[torch.Tensor]:
    for tensor in list(module.parameters()) + list(module.buffers()):
        yield tensor.data


class AllReduceOptimizer:
    """An optimizer whose step first averages the gradients over the group (one flat all-reduce)."""

    def __init__(self, inner: torch.optim.Optimizer, world_size: int):
        self.inner = inner
        self.world_size = world_size
        self.stepped = False
        """Stepped in this update (Group.after_step steps the ones an update left out)."""

    @property
    def param_groups(self):
        return self.inner.param_groups

    @property
    def state(self):
        return self.inner.state

    def zero_grad(self, set_to_none: bool = True) -> None:
        self.inner.zero_grad(set_to_none=set_to_none)

    def step(self, closure=None):
        parameters = [p for group in self.inner.param_groups for p in group["params"]]
        # A parameter without a gradient this step still takes part (zeros), so every member reduces the same
        # buffer: a mismatch would hang the group instead of raising.
        grads = [p.grad if p.grad is not None else torch.zeros_like(p) for p in parameters]
        flat = torch.cat([g.reshape(-1) for g in grads])
        dist.all_reduce(flat)
        flat /= self.world_size
        offset = 0
        for parameter, grad in zip(parameters, grads):
            size = grad.numel()
            averaged = flat[offset:offset + size].view_as(grad)
            if parameter.grad is None:
                parameter.grad = averaged.clone()
            else:
                parameter.grad.copy_(averaged)
            offset += size
        self.stepped = True
        return self.inner.step(closure)

    def state_dict(self) -> Dict[str, Any]:
        return self.inner.state_dict()

    def load_state_dict(self, state: Dict[str, Any]) -> None:
        self.inner.load_state_dict(state)
