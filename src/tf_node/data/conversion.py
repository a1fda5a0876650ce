"""What a conversion of bags depends on (:class:`Conversion`, from the node's config) and what it did
(:class:`BagReport`)."""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Dict, List, Sequence, Tuple

from tf_node.config import action_bounds

@dataclasses.dataclass
class Conversion:
    """What turns a recording into samples: the node's TFs and the config keys they depend on."""

    transfer_files: List[str]
    namespaces: List[str]
    input_shapes: List[List[int]]
    output_shape: List[int]
    params: Dict[str, Any] = dataclasses.field(default_factory=dict)
    pairing_slop_s: float = 0.0
    pairing_window_s: float = 1.0
    remap: Dict[str, str] = dataclasses.field(default_factory=dict)
    """Bag topic -> the topic the node's TFs read."""
    reinforcement: bool = False
    """An RL rule: transitions through the reward, episode and recorded-action TFs."""
    action_low: List[float] = dataclasses.field(default_factory=list)
    action_high: List[float] = dataclasses.field(default_factory=list)
    max_steps: int = 0
    """``episodes.max_steps``: the time limit, as online."""
    seed: int = 0
    """The experiment's seed: each actor's ``episode.rng`` stream (:func:`tf_node.core.episodes.episode_rng`)."""
    episode_starts: str = ""
    """``bags.episode_starts``."""
    reorder_s: float = 0.01
    """``bags.reorder_s``."""

    @classmethod
    def of(cls, config: Any, transfer_files: Sequence[str]) -> "Conversion":
        """From a :class:`tf_node.config.NodeConfig` and its resolved TF files."""
        rl = config.algorithm.name != "supervised"
        low, high = action_bounds(config) if rl else ([], [])
        return cls(list(transfer_files), list(config.actors.namespaces), [list(s) for s in config.model.input_shapes],
                   list(config.model.output_shape), dict(config.transfer.params), config.actors.pairing_slop_s,
                   config.actors.pairing_window_s, dict(config.bags.remap), rl, [float(v) for v in low],
                   [float(v) for v in high], int(config.episodes.max_steps), int(config.seed),
                   config.bags.episode_starts, float(config.bags.reorder_s))

    def fields(self) -> List[Tuple[str, Tuple[int, ...]]]:
        """The arrays a conversion gives, in order: ``input_i``, ``target``, or an RL rule's transitions."""
        if self.reinforcement:
            from tf_node.algorithms.td3 import transition_fields
            return transition_fields(self.input_shapes, len(self.action_low))
        return ([(f"input_{i}", tuple(s)) for i, s in enumerate(self.input_shapes)]
                + [("target", tuple(self.output_shape))])


@dataclasses.dataclass
class BagReport:
    """What a conversion did (logged; kept in the cache entry)."""

    bags: List[str]
    reader: str
    messages: int = 0
    """Messages of the TFs' topics handed to the TFs."""
    samples: int = 0
    rejected: Dict[str, int] = dataclasses.field(default_factory=dict)
    """Dropped samples by reason (``transfer_function_error``, ``wrong_shape``, ``not_finite``, ...)."""
    skipped: int = 0
    """Messages a TF returned None for (skipped on purpose, as online)."""
    unpaired: int = 0
    """World states whose supervising signal never came (or targets without their state)."""
    seconds: float = 0.0
    cached: bool = False
    key: str = ""
    errors: List[str] = dataclasses.field(default_factory=list)
    """The first run-time errors of the TFs, with file and line."""
    episodes: int = 0
    """RL: episodes started (training and evaluation)."""
    actions_clipped: int = 0
    """RL: recorded commands outside the declared action bounds, clipped into them."""
    damaged: Dict[str, str] = dataclasses.field(default_factory=dict)
    """Damaged bags of a folder, left out: path -> where reading stopped and the reader's error."""

    def summary(self) -> str:
        source = f"{len(self.bags)} bag{'s' if len(self.bags) != 1 else ''} ({os.path.basename(self.bags[0])}" + \
                 (", ...)" if len(self.bags) > 1 else ")")
        text = f"{self.samples} samples from {self.messages} messages of {source}"
        if self.cached:
            text += f", from the cache ({self.seconds:.2f} s)"
        else:
            rate = self.messages / self.seconds if self.seconds > 0 else float("inf")
            text += f" in {self.seconds:.2f} s ({rate:,.0f} messages/s, {self.reader})"
        if self.rejected:
            text += "; dropped " + ", ".join(f"{reason}: {count}" for reason, count in sorted(self.rejected.items()))
        if self.skipped:
            text += f"; {self.skipped} skipped by a TF"
        if self.unpaired:
            text += f"; {self.unpaired} unpaired"
        if self.episodes:
            text += f"; {self.episodes} episodes"
        if self.actions_clipped:
            text += f"; {self.actions_clipped} recorded actions clipped into the bounds"
        if self.damaged:
            count = len(self.damaged)
            text += (f"; {count} damaged bag{'s' if count != 1 else ''} skipped: "
                     + "; ".join(self.damaged.values()))
        return text
