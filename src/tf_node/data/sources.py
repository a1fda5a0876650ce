"""Which files a data-set value names: one ``.npz``, or bags (a ``.bag``, a folder of them, a list).

Paths only, nothing read: the config's checks (:func:`tf_node.config.checks.check_dataset`) use it before anything
loads, and the bag readers after.
"""
from __future__ import annotations

import os
from typing import Callable, List, Sequence, Tuple, Union

DatasetSpec = Union[str, Sequence[str]]


class DatasetError(ValueError):
    """A data set that cannot be trained on; the message names the file, topic or function at fault."""


def is_bag_spec(spec: DatasetSpec, resolve: Callable[[str], str] = os.path.abspath) -> bool:
    """Whether a data-set value names bags (a list, a folder, a ``.bag``) rather than one ``.npz``."""
    if isinstance(spec, (list, tuple)):
        return True
    return spec.endswith(".bag") or os.path.isdir(resolve(spec))


def expand(spec: DatasetSpec, resolve: Callable[[str], str] = os.path.abspath, key: str = "dataset") -> List[str]:
    """The bag files a data-set value names, in order (a folder: its ``*.bag`` files sorted by name)."""
    return expand_sources(spec, resolve, key)[0]


def expand_sources(spec: DatasetSpec, resolve: Callable[[str], str] = os.path.abspath,
                   key: str = "dataset") -> Tuple[List[str], List[str]]:
    """:func:`expand`'s bags, and those of them found in a folder: a damaged one of those is skipped (counted,
    logged), while a bag named by itself is an error."""
    items = [spec] if isinstance(spec, str) else list(spec)
    if not items:
        raise DatasetError(f"{key}: an empty list of bags")
    paths: List[str] = []
    in_folders: List[str] = []
    named: set = set()
    for item in items:
        path = resolve(item)
        if os.path.isdir(path):
            found = sorted(os.path.join(path, name) for name in os.listdir(path) if name.endswith(".bag"))
            if not found:
                raise DatasetError(f"{key}: folder {path} holds no .bag file")
            paths += found
            in_folders += found
        elif not path.endswith(".bag"):
            raise DatasetError(f"{key}: {path} is not a .bag file (a list or folder names bags only)")
        elif not os.path.isfile(path):
            raise DatasetError(f"{key}: bag not found: {path}")
        else:
            paths.append(path)
            named.add(path)
    return paths, [path for path in in_folders if path not in named]
