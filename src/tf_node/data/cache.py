"""The cache of converted bags (``bags.cache``): one folder of ``.npy`` files per entry, under a key of
everything the conversion depends on."""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import shutil
import tempfile
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from tf_node.data.conversion import BagReport
from tf_node.data.reading import Wiring

CACHE_FORMAT = 4  # 3: states recorded late are placed at their stamps (real-time worlds); 4: real time judged
#                  by the quickest states of each half of the window (core/world_clock.py)
"""Bumped when the conversion's rules or the cache's layout change: old entries are then never read."""

def default_cache_dir() -> str:
    """``$ROS_HOME/tf_node/bag_cache`` (ROS_HOME defaults to ~/.ros, where ROS keeps its own files)."""
    return os.path.join(os.environ.get("ROS_HOME") or os.path.expanduser("~/.ros"), "tf_node", "bag_cache")


def _file_digest(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _is_library(path: str) -> bool:
    """Installed code (the standard library, site- and dist-packages, ROS's): not the user's helpers."""
    return ("/site-packages/" in path or "/dist-packages/" in path or path.startswith(_STDLIB)
            or path.startswith("/opt/ros/"))


_STDLIB = os.path.dirname(os.path.realpath(os.__file__)) + os.sep


_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+(\.*[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^#\n]+)|import[ \t]+([^#\n]+))",
                     re.MULTILINE)
"""An import statement (a regular expression: ``ast.parse`` costs ~50 ms a file here, more than a cache hit)."""


def helper_files(sources: Sequence[str]) -> List[str]:
    """The source files of the modules the files ``sources`` import of their own (``from
    tf_node.studies.vdp.oscillator import field``), followed through those modules' imports; installed
    libraries are left out. Read from the import statements (the TFs have run: what they import is loaded)."""
    import sys

    files: set = set()
    todo = [(os.path.realpath(path), "") for path in sources]
    seen = {path for path, _ in todo}
    while todo:
        path, package = todo.pop()
        try:
            with open(path) as stream:
                source = stream.read()
        except OSError:
            continue  # a TF file that cannot be read is reported by the loader
        names = []
        for base, imported, plain in _IMPORT.findall(source):
            if plain:
                names += [part.split()[0] for part in plain.split(",") if part.strip()]
                continue
            level = len(base) - len(base.lstrip("."))
            if level:  # relative: from the importing module's package
                parts = package.split(".") if package else []
                parts = parts[:len(parts) - level + 1]
                base = ".".join(p for p in parts + [base.lstrip(".")] if p)
            names.append(base)
            names += [f"{base}.{alias.split()[0]}" for alias in imported.strip("()").replace("\n", " ").split(",")
                      if alias.strip()]
        for name in names:
            module = sys.modules.get(name)
            file = getattr(module, "__file__", None)
            if not file or not file.endswith(".py"):
                continue
            file = os.path.realpath(file)
            if file in seen or _is_library(file):
                continue
            seen.add(file)
            files.add(file)
            is_package = os.path.basename(file) == "__init__.py"
            todo.append((file, name if is_package else name.rpartition(".")[0]))
    return sorted(files)


def cache_key(paths: Sequence[str], wiring: Wiring, reader_name: str) -> str:
    """A digest of everything the conversion depends on. Bags by path, size and modification time (hashing
    gigabytes of recording would cost what the cache saves); TF files by content, so an edit converts again."""
    conversion = wiring.conversion
    bags = []
    for path in paths:
        status = os.stat(path)
        bags.append([os.path.abspath(path), status.st_size, status.st_mtime_ns])
    payload = {
        "format": CACHE_FORMAT,
        "bags": bags,
        "transfer": [[os.path.abspath(f), _file_digest(f)] for f in conversion.transfer_files],
        # what the TFs import of their own (a task module, a study's maths): an edit there converts again too
        "helpers": [[f, _file_digest(f)] for f in helper_files(conversion.transfer_files)],
        "params": conversion.params,
        "namespaces": conversion.namespaces,
        "shapes": [conversion.input_shapes, conversion.output_shape],
        "pairing": [conversion.pairing_slop_s, conversion.pairing_window_s],
        "remap": conversion.remap,
        "topics": wiring.topics(),
        "rl": [conversion.reinforcement, conversion.action_low, conversion.action_high, conversion.max_steps,
               conversion.seed, conversion.episode_starts, conversion.reorder_s],
    }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def write_cache(path: str, arrays: Dict[str, np.ndarray], report: BagReport) -> None:
    """One folder per key: an ``.npy`` per array (read back memory-mapped: a zip's CRC check would halve the
    speed of a large image entry) and ``meta.json``; written as a temp folder beside it and renamed (atomic)."""
    parent = os.path.dirname(path)
    os.makedirs(parent, exist_ok=True)
    temporary = tempfile.mkdtemp(prefix=".tmp-", dir=parent)
    try:
        for name, array in arrays.items():
            np.save(os.path.join(temporary, f"{name}.npy"), array)
        meta = dict(dataclasses.asdict(report), arrays=sorted(arrays))
        with open(os.path.join(temporary, "meta.json"), "w") as stream:
            json.dump(meta, stream)
        if os.path.isdir(path):
            shutil.rmtree(path)  # a damaged entry (a rename cannot replace a folder that holds files)
        os.replace(temporary, path)
    except BaseException:
        shutil.rmtree(temporary, ignore_errors=True)
        raise


def read_cache(path: str, paths: Sequence[str]) -> Optional[Tuple[Dict[str, np.ndarray], BagReport]]:
    try:
        with open(os.path.join(path, "meta.json")) as stream:
            meta = json.load(stream)
        # copy-on-write maps: nothing is read until used, and a writer of the array never touches the file
        arrays = {name: np.load(os.path.join(path, f"{name}.npy"), mmap_mode="c") for name in meta.pop("arrays")}
        report = BagReport(**meta)
    except (OSError, ValueError, KeyError, TypeError):
        return None  # a damaged entry: convert again (and overwrite it)
    report.bags = [bag for bag in paths if bag not in report.damaged]
    report.cached = True
    return arrays, report
