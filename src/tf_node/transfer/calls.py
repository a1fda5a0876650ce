"""One actor's transfer functions, called: their arguments bound, their results checked, their raises recorded.

:class:`ActorFunctions` is the :class:`~tf_node.core.actor.StepFunctions` an actor steps with. It calls the
version of each function its :class:`Slot` holds now, hands a ``@latest`` binding, ``params``, ``episode``
or ``world`` to a function that asks for it, turns what comes back into checked tensors
(:mod:`tf_node.transfer.checks`) and tells its manager (:class:`tf_node.transfer.manager.TransferManager`)
when a function raises, which then falls back to the function's last good version.
"""
from __future__ import annotations

import math
from typing import Any, Optional, Sequence, Tuple

import numpy as np
import torch

from tf_node.core.actor import SampleRejected
from tf_node.core.episodes import EpisodeEnd, as_episode_end
from tf_node.transfer import errors
from tf_node.transfer.checks import as_tensor, check, is_number_list
from tf_node.transfer.loader import TransferFunction
from tf_node.transfer.services import WorldServices


class Slot:
    """The active version of one function name, and the last version that ran without raising."""

    def __init__(self, current: TransferFunction):
        self.current = current
        self.good: Optional[TransferFunction] = None
        self.failures = 0


class ActorFunctions:
    """The :class:`~tf_node.core.actor.StepFunctions` of one actor: calls, conversions and checks.

    ``manager`` is the :class:`tf_node.transfer.manager.TransferManager` that wired it (named, not imported:
    that module imports this one)."""

    def __init__(self, manager: "TransferManager", namespace: str, world_state: Slot,
                 supervisor: Optional[Slot], actions: Sequence[Tuple[Slot, Any]], index: int = 0,
                 reward: Optional[Slot] = None, episode_end: Optional[Slot] = None,
                 episode_reset: Optional[Slot] = None, recorded_action: Optional[Slot] = None):
        self.manager = manager
        self.namespace = namespace
        self.index = index
        self.world_state = world_state
        self.supervisor = supervisor
        self.actions = list(actions)
        self.reward = reward
        self.episode_end_function = episode_end
        self.episode_reset = episode_reset
        self.recorded_action = recorded_action
        self.world = WorldServices(manager.adapter, namespace)
        self.same_topic_supervisor = (supervisor is not None and
                                      manager.resolve(supervisor.current.topic, namespace) ==
                                      manager.resolve(world_state.current.topic, namespace))
        self.latest = manager.latest_cache(namespace)

    def _call(self, slot: Slot, *args: Any) -> Any:
        function = slot.current
        try:
            if function.plain:
                result = function.function(*args)
            else:
                kwargs = {b.name: self.latest.get((b.topic, self.namespace)) for b in function.bindings}
                if function.wants_params:
                    kwargs["params"] = self.manager.params
                if function.wants_episode:
                    kwargs["episode"] = self.manager.episodes[self.index]
                if function.wants_world:
                    kwargs["world"] = self.world
                result = function.function(*args, **kwargs)
        except SampleRejected:
            raise
        except Exception as error:  # noqa: BLE001 - user code
            self.manager.runtime_error(slot, error)
            raise SampleRejected("transfer_function_error", f"{function.label} raised {errors.describe(error)}")
        if slot.good is not function:
            slot.good = function
        return result

    def _check_message(self, slot: Slot, msg: Any) -> None:
        expected = slot.current.msg_type
        if not isinstance(msg, expected):
            raise SampleRejected("wrong_message_type", f"{slot.current.label} expects {expected._type}, "
                                 f"got {getattr(msg, '_type', type(msg).__name__)}")

    def to_input(self, msg: Any) -> Optional[Tuple[torch.Tensor, ...]]:
        self._check_message(self.world_state, msg)
        result = self._call(self.world_state, msg)
        if result is None:
            return None
        values = result if isinstance(result, (tuple, list)) and not is_number_list(result) else (result,)
        shapes = self.manager.input_shapes
        if len(values) != len(shapes):
            raise SampleRejected("wrong_shape", f"{self.world_state.current.label} returned {len(values)} inputs, "
                                 f"the model takes {len(shapes)}")
        label = self.world_state.current.label
        if len(shapes) == 1:
            return (check(as_tensor(values[0], label), shapes[0], label, "input 0"),)
        return tuple(check(as_tensor(v, label), shape, label, f"input {i}")
                     for i, (v, shape) in enumerate(zip(values, shapes)))

    def to_target(self, msg: Any) -> Optional[torch.Tensor]:
        return self._output_of(self.supervisor, msg, "target")

    def _output_of(self, slot: Optional[Slot], msg: Any, what: str) -> Optional[torch.Tensor]:
        """``slot``'s TF on ``msg`` as a tensor of the model's output shape (None without the TF, or when it
        returns None): the @supervisor's target and the @recorded_action's action take the same checks."""
        if slot is None:
            return None
        self._check_message(slot, msg)
        result = self._call(slot, msg)
        if result is None:
            return None
        label = slot.current.label
        return check(as_tensor(result, label), self.manager.output_shape, label, what)

    def publish_actions(self, output: torch.Tensor, msg: Any) -> None:
        for slot, publisher in self.actions:
            message = self._call(slot, output, msg)
            if message is None:
                continue
            if not isinstance(message, slot.current.msg_type):
                raise SampleRejected("wrong_message_type", f"{slot.current.label} returned "
                                     f"{getattr(message, '_type', type(message).__name__)}, "
                                     f"declared {slot.current.msg_type._type}")
            publisher.publish(message)


    # -- RL ---------------------------------------------------------------------------------------------
    def to_reward(self, msg: Any, action: torch.Tensor) -> float:
        """The ``@reward`` TF's value for the step that led to ``msg``; rejected unless a finite number."""
        if self.reward is None:
            raise SampleRejected("no_reward_function", "no loaded @reward transfer function")
        result = self._call(self.reward, msg, action)
        label = self.reward.current.label
        try:
            value = float(result.item() if isinstance(result, (torch.Tensor, np.ndarray)) else result)
        except (TypeError, ValueError) as error:
            raise SampleRejected("not_a_number", f"{label} returned {type(result).__name__}, not a number: {error}")
        if not math.isfinite(value):
            raise SampleRejected("not_finite", f"{label} reward is {value}")
        return value

    def episode_end(self, msg: Any) -> Optional[EpisodeEnd]:
        """What the ``@episode_end`` TF says of ``msg`` (None without one: only the time limit ends episodes)."""
        if self.episode_end_function is None:
            return None
        result = self._call(self.episode_end_function, msg)
        try:
            return as_episode_end(result)
        except TypeError as error:
            raise SampleRejected("bad_episode_end", f"{self.episode_end_function.current.label} {error}")

    def reset(self) -> None:
        """Run the ``@episode_reset`` TF (none: episodes simply go on from where the last one ended)."""
        if self.episode_reset is not None:
            self._call(self.episode_reset)

    def to_recorded_action(self, msg: Any) -> Optional[torch.Tensor]:
        """The ``@recorded_action`` TF's action for a recorded command, in the declared bounds (bags only)."""
        return self._output_of(self.recorded_action, msg, "recorded action")
