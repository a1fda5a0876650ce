"""Records of transfer functions that failed, as the NRP's CLE keeps them: typed, located, short."""
from __future__ import annotations

import dataclasses
import os
import traceback
from typing import Optional

IMPORT, COMPILE, NO_DEFINITION, DUPLICATE, RUNTIME, CONVERSION = (
    "import", "compile", "no_definition", "duplicate", "runtime", "conversion")


@dataclasses.dataclass(frozen=True)
class FlawedRecord:
    """One failure of a TF file or function (published on ``~tf_errors`` as tf_node/TFError)."""

    file: str
    function: str
    """Empty when the whole file failed."""
    kind: str
    """import | compile | no_definition | duplicate | runtime | conversion"""
    message: str
    line: int = 0
    offset: int = 0
    severity: str = "error"

    def __str__(self) -> str:
        where = os.path.basename(self.file) + (f":{self.line}" if self.line else "")
        name = f" {self.function}()" if self.function else ""
        return f"{where}{name}: {self.kind} error: {self.message}"


def line_in_file(error: BaseException, path: str) -> int:
    """The line of the innermost traceback frame inside ``path`` (0 if the error never passed through it)."""
    line = 0
    real = os.path.realpath(path)
    for frame in traceback.extract_tb(error.__traceback__):
        if os.path.realpath(frame.filename) == real:
            line = frame.lineno or 0
    return line


def describe(error: BaseException) -> str:
    return f"{type(error).__name__}: {error}"


def record_from_exception(path: str, function: str, kind: str, error: BaseException,
                          severity: str = "error") -> FlawedRecord:
    if isinstance(error, SyntaxError) and os.path.realpath(error.filename or "") == os.path.realpath(path):
        return FlawedRecord(path, function, COMPILE, f"{type(error).__name__}: {error.msg}",
                            error.lineno or 0, error.offset or 0, severity)
    return FlawedRecord(path, function, kind, describe(error), line_in_file(error, path), 0, severity)


def first_line(function) -> Optional[int]:
    code = getattr(function, "__code__", None)
    return code.co_firstlineno if code is not None else None
