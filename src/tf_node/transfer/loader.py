"""Loading one transfer-function file: run in a fresh module, its declared functions or its flawed records.

:func:`load_file` executes a file and returns its declared functions, or flawed records (compile error with
line and offset, import error with its line, nothing declared, a duplicate name, two kinds on one function);
it never raises for a bad file. Keeping a node's files running (reloads, the last good version, the wiring to
topics) is :mod:`tf_node.transfer.manager`'s; calling them for an actor is :mod:`tf_node.transfer.calls`'s.
"""
from __future__ import annotations

import dataclasses
import functools
import inspect
import itertools
import os
import types
from typing import Callable, List, Tuple

from tf_node.transfer import errors
from tf_node.transfer.decorators import Binding, declaration_of
from tf_node.transfer.errors import FlawedRecord

_module_ids = itertools.count()


@dataclasses.dataclass(frozen=True)
class TransferFunction:
    name: str
    file: str
    kind: str
    topic: str
    msg_type: type
    bindings: Tuple[Binding, ...]
    function: Callable
    wants_params: bool
    line: int
    wants_episode: bool = False
    """Has a parameter named ``episode``: gets the actor's current Episode."""
    wants_world: bool = False
    """Has a parameter named ``world``: gets the actor's WorldServices (reset TFs)."""

    @functools.cached_property  # read on every call of the function (a basename per call before)
    def label(self) -> str:
        return f"{os.path.basename(self.file)}:{self.name}"

    @functools.cached_property
    def plain(self) -> bool:
        """Called with its positional arguments only: no ``@latest`` bindings, no ``params``."""
        return not self.bindings and not self.wants_params and not self.wants_episode and not self.wants_world


def load_file(path: str) -> Tuple[List[TransferFunction], List[FlawedRecord]]:
    """Execute ``path`` and collect its declared transfer functions; never raises for a bad file."""
    try:
        with open(path) as stream:
            source = stream.read()
    except OSError as error:
        return [], [FlawedRecord(path, "", errors.IMPORT, f"cannot read file: {error.strerror}")]
    try:
        code = compile(source, path, "exec")
    except SyntaxError as error:
        return [], [FlawedRecord(path, "", errors.COMPILE, f"{type(error).__name__}: {error.msg}",
                                 error.lineno or 0, error.offset or 0)]
    module = types.ModuleType(f"tf_node_user_{os.path.splitext(os.path.basename(path))[0]}_{next(_module_ids)}")
    module.__file__ = path
    try:
        exec(code, module.__dict__)  # noqa: S102 - running the user's TF file is the point
    except BaseException as error:  # noqa: BLE001 - any failure of user code is a flawed record
        if isinstance(error, (KeyboardInterrupt, SystemExit)):
            raise
        return [], [errors.record_from_exception(path, "", errors.IMPORT, error)]

    functions: List[TransferFunction] = []
    flawed: List[FlawedRecord] = []
    for name, value in list(module.__dict__.items()):
        declaration = declaration_of(value) if callable(value) else None
        if declaration is None or getattr(value, "__module__", module.__name__) != module.__name__:
            continue  # undecorated, or imported from elsewhere
        line = errors.first_line(value) or 0
        if declaration.kind is None:
            flawed.append(FlawedRecord(path, name, errors.NO_DEFINITION,
                                       "@latest without a kind (@world_state, @supervisor, @action, "
                                       "@reward, @episode_end, @episode_reset or @recorded_action)", line))
            continue
        if declaration.kind_conflict:
            flawed.append(FlawedRecord(path, name, errors.DUPLICATE,
                                       f"one function cannot be {declaration.kind_conflict}", line))
            continue
        parameters = inspect.signature(value).parameters
        functions.append(TransferFunction(value.__name__, path, declaration.kind, declaration.topic,
                                          declaration.msg_type, declaration.bindings, value, "params" in parameters,
                                          line, "episode" in parameters, "world" in parameters))
    names = [f.name for f in functions]
    for name in sorted({n for n in names if names.count(n) > 1}):
        flawed.append(FlawedRecord(path, name, errors.DUPLICATE, f"Duplicate definition name {name!r}"))
    if not functions and not flawed:
        flawed.append(FlawedRecord(path, "", errors.NO_DEFINITION,
                                   "no transfer function declared (use @world_state, @supervisor, @action, @reward, "
                                   "@episode_end, @episode_reset or @recorded_action)"))
    return functions, flawed
