"""The decorators a transfer-function file uses to declare its wiring.

A transfer function (TF) is a plain function; the decorators only attach a :class:`Declaration` to it.
The loader (:mod:`tf_node.transfer.loader`) collects the declarations of a file, and the framework, not the
user, creates the subscribers and publishers through an adapter. Four kinds exist:

``@world_state(topic, msg_type)``
    ``f(msg, ...) -> Tensor | tuple[Tensor, ...] | None``. Each message on ``topic`` triggers one actor step:
    the return value is the model input (a tuple for a model with several inputs); ``None`` skips the message.
``@supervisor(topic, msg_type)``
    ``f(msg, ...) -> Tensor | None``: the learning target. It is paired with the world state of the same
    header stamp (or, for messages without a header, with the latest world state); on the world-state topic
    itself it is evaluated on the same message. The pair goes into the replay memory.
``@action(topic, msg_type)``
    ``f(output, msg, ...) -> Message | None``: turns the model output (a CPU tensor without batch dimension)
    for world-state message ``msg`` into the message published on ``topic``; ``None`` publishes nothing.
``@latest(name, topic, msg_type)`` (stacks on any of the above)
    binds keyword argument ``name`` to the latest message received on ``topic`` (``None`` before the first).

For the RL rules (``algorithm.name: td3 | ddpg | sac``) three more kinds, without a topic of their own:

``@reward``
    ``f(msg, action, ...) -> float``: the reward of the step that led to world-state message ``msg``, with
    ``action`` the action taken there (scaled to the declared bounds).
``@episode_end``
    ``f(msg, ...) -> terminal(success=...) | time_limit(success=...) | None``: whether ``msg`` ends the
    episode, as a terminal state (no bootstrap) or a time limit (bootstrap); ``terminal`` and ``time_limit``
    come from ``tf_node.transfer`` too. It runs after ``@world_state`` and before ``@reward`` on the same
    message, never on an episode's first state (the order, and what ``episode.step`` is then:
    :mod:`tf_node.core.episodes`). ``episodes.max_steps`` cuts an episode it lets go on as
    ``time_limit(success=False)``.
``@episode_reset``
    ``f(world, episode, ...)``: set up the next episode through the world's services. After it the actor
    publishes the neutral action (the middle of the bounds) through the ``@action`` TFs with ``msg=None``, so
    a lockstep world advances into the new episode
    (``world.call("set_model_state", SetModelState, request)``, names resolved in the actor's namespace) and
    store what the other TFs need (the goal) in ``episode.data``.

For training from recordings (``offline.dataset`` naming bags, :mod:`tf_node.data.bags`) an RL rule needs one more:

``@recorded_action(topic, msg_type)``
    ``f(msg, ...) -> Tensor | list``: the inverse of ``@action``: the recorded command (the node's own, or a
    teleoperator's) as the action in the declared bounds (``algorithm.action_low/high``). It is only read
    from bags; online the node does not subscribe to it.

A function that also takes a parameter named ``params`` receives the ``transfer.params`` mapping of the
node's config, so constants live in the YAML file rather than in the code; one named ``episode`` receives
the actor's current :class:`tf_node.core.episodes.Episode` (its number, step, evaluation flag and data).

Topic names follow ROS rules: a relative name (``odom``) is resolved in each actor's namespace, so the same
file serves m actors, each with its own world; an absolute name (``/clock``) is shared.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Dict, Optional, Tuple

WORLD_STATE = "world_state"
SUPERVISOR = "supervisor"
ACTION = "action"
REWARD = "reward"
EPISODE_END = "episode_end"
EPISODE_RESET = "episode_reset"
RECORDED_ACTION = "recorded_action"
KINDS = (WORLD_STATE, SUPERVISOR, ACTION, REWARD, EPISODE_END, EPISODE_RESET, RECORDED_ACTION)
TOPICLESS = (REWARD, EPISODE_END, EPISODE_RESET)
"""Kinds that read the world-state message (or the world's services) rather than a topic of their own."""

_ATTRIBUTE = "__tf_node_declaration__"


@dataclasses.dataclass(frozen=True)
class Binding:
    """A keyword argument bound to the latest message of a topic (``@latest``)."""

    name: str
    topic: str
    msg_type: type


@dataclasses.dataclass
class Declaration:
    """What the decorators say about one function."""

    kind: Optional[str] = None
    """One of :data:`KINDS`, or ``None`` while only ``@latest`` has been applied."""
    topic: str = ""
    """Topic the function subscribes to (world_state, supervisor) or publishes on (action)."""
    msg_type: Optional[type] = None
    """ROS message class of that topic."""
    bindings: Tuple[Binding, ...] = ()
    """Extra ``@latest`` inputs, outermost last."""
    kind_conflict: Optional[str] = None
    """Set when two kind decorators are stacked on one function; the loader reports it."""


def declaration_of(function: Callable) -> Optional[Declaration]:
    """The declaration attached to ``function``, or ``None`` for an undecorated function."""
    return getattr(function, _ATTRIBUTE, None)


def _declare(function: Callable) -> Declaration:
    if not callable(function):
        raise TypeError(f"transfer-function decorators apply to functions, not {type(function).__name__}")
    declaration = declaration_of(function)
    if declaration is None:
        declaration = Declaration()
        setattr(function, _ATTRIBUTE, declaration)
    return declaration


def _set_kind(function: Callable, kind: str) -> Declaration:
    """Declare ``function`` of ``kind``; a second, different kind is recorded for the loader to report."""
    declaration = _declare(function)
    if declaration.kind is not None and declaration.kind != kind:
        declaration.kind_conflict = f"both @{declaration.kind} and @{kind}"
    declaration.kind = kind
    return declaration


def _check_topic(topic: Any, msg_type: Any) -> None:
    if not isinstance(topic, str) or not topic:
        raise ValueError(f"topic must be a non-empty string, got {topic!r}")
    if not isinstance(msg_type, type) or not hasattr(msg_type, "_type"):
        raise TypeError(f"msg_type for {topic!r} must be a ROS message class, got {msg_type!r}")


def _kind_decorator(kind: str) -> Callable[[str, type], Callable[[Callable], Callable]]:
    def decorator_factory(topic: str, msg_type: type) -> Callable[[Callable], Callable]:
        _check_topic(topic, msg_type)

        def decorate(function: Callable) -> Callable:
            declaration = _set_kind(function, kind)
            declaration.topic, declaration.msg_type = topic, msg_type
            return function

        return decorate

    decorator_factory.__name__ = kind
    decorator_factory.__doc__ = f"Declare the function as a {kind} transfer function on ``topic``."
    return decorator_factory


world_state = _kind_decorator(WORLD_STATE)
supervisor = _kind_decorator(SUPERVISOR)
action = _kind_decorator(ACTION)
recorded_action = _kind_decorator(RECORDED_ACTION)


def _topicless_decorator(kind: str) -> Callable:
    """``@kind`` or ``@kind()``: the function is declared as a ``kind`` TF."""

    def decorate(function: Callable) -> Callable:
        _set_kind(function, kind)
        return function

    def decorator(function: Optional[Callable] = None) -> Callable:
        return decorate if function is None else decorate(function)

    decorator.__name__ = kind
    decorator.__doc__ = f"Declare the function as the {kind} transfer function (reads the world-state message)."
    return decorator


reward = _topicless_decorator(REWARD)
episode_end = _topicless_decorator(EPISODE_END)
episode_reset = _topicless_decorator(EPISODE_RESET)


def latest(name: str, topic: str, msg_type: type) -> Callable[[Callable], Callable]:
    """Bind keyword argument ``name`` to the latest message on ``topic`` (``None`` until one arrives)."""
    _check_topic(topic, msg_type)
    if not name.isidentifier():
        raise ValueError(f"@latest name must be a Python identifier, got {name!r}")

    def decorate(function: Callable) -> Callable:
        declaration = _declare(function)
        declaration.bindings = declaration.bindings + (Binding(name, topic, msg_type),)
        return function

    return decorate


def bound_topics(declaration: Declaration) -> Dict[str, Binding]:
    """The ``@latest`` bindings by keyword name."""
    return {binding.name: binding for binding in declaration.bindings}
