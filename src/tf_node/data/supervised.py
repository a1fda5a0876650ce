"""Supervised samples from a recording: each world state through ``to_input``, each supervising signal
through ``to_target``, paired as the online actor pairs them (:class:`~tf_node.core.pairing.Pairer`)."""
from __future__ import annotations

from typing import Any, List

from tf_node.core.actor import RejectCounter, SampleRejected, stamp_of
from tf_node.core.pairing import Pairer
from tf_node.transfer.manager import TransferManager


class SupervisedCollector:
    """One actor's saving half of a control step, as :class:`~tf_node.core.actor.Actor` does it (input,
    target, pairing), without the forward pass and the actions: a recording has its actions already."""

    def __init__(self, index: int, manager: TransferManager, pairer: Pairer, rejects: RejectCounter):
        self.index = index
        self.manager = manager
        self.pairer = pairer
        self.rejects = rejects
        self.rows: List[tuple] = []
        self.states = 0
        self.targets = 0
        self.paired = 0
        self.skipped = 0

    def on_world_state(self, msg: Any) -> None:
        functions = self.manager.functions(self.index)
        try:
            inputs = functions.to_input(msg)
            if inputs is None:
                self.skipped += 1
                return
            if functions.same_topic_supervisor:
                target = functions.to_target(msg)
                if target is None:
                    self.skipped += 1
                else:
                    self.rows.append((*inputs, target))
                return
        except SampleRejected as error:
            self.rejects.add(error.reason)
            return
        self.states += 1
        pair = self.pairer.add_state(stamp_of(msg), tuple(inputs))
        if pair is not None:
            self.paired += 1
            self.rows.append((*pair[0], pair[1]))

    def on_supervisor(self, msg: Any) -> None:
        try:
            target = self.manager.functions(self.index).to_target(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
            return
        if target is None:
            self.skipped += 1
            return
        self.targets += 1
        pair = self.pairer.add_target(stamp_of(msg), target)
        if pair is not None:
            self.paired += 1
            self.rows.append((*pair[0], pair[1]))
