"""The checkpoints the page may save and load: files named ``*.pt`` in the folder of tf_node's
``checkpoint_path``, by name, nothing else.

A request names a checkpoint; an empty name is ``checkpoint_path`` itself. A name is refused unless it is a
plain file name (no ``/``, no ``..``, not hidden, ending in ``.pt``) that stays in the folder once links are
followed; only then is it joined to the folder. A load is refused with a clear message before tf_node sees it
when the file is missing, unreadable, or not a ``torch.save`` archive; a save never overwrites a file that is
not a checkpoint. ROS-free and torch-free (a checkpoint is recognised as a zip archive with a ``data.pkl``).
"""
from __future__ import annotations

import os
import zipfile
from typing import List

SUFFIX = ".pt"
MAX_NAME_BYTES = 255


class CheckpointRefused(ValueError):
    """A name or file the page will not pass to tf_node (the server answers 400 with this message)."""


class CheckpointMissing(LookupError):
    """No such checkpoint to load (404)."""


def is_checkpoint(path: str) -> bool:
    """A ``torch.save`` archive (what tf_node's checkpoints are): a zip file holding ``<name>/data.pkl``."""
    try:
        with zipfile.ZipFile(path) as archive:
            return any(name.endswith("/data.pkl") or name == "data.pkl" for name in archive.namelist())
    except (zipfile.BadZipFile, OSError, ValueError):
        return False


class CheckpointFolder:
    def __init__(self, default_path: str):
        """``default_path``: tf_node's ``checkpoint_path``, resolved as tf_node resolves it (absolute)."""
        self.default_path = os.path.abspath(default_path)
        self.folder = os.path.dirname(self.default_path)
        self.default_name = os.path.basename(self.default_path)

    def listing(self) -> List[str]:
        """The checkpoint names in the folder, newest first (what the page offers to load)."""
        try:
            entries = list(os.scandir(self.folder))
        except OSError:
            return []
        found = []
        for entry in entries:
            if entry.name.endswith(SUFFIX) and not entry.name.startswith("."):
                try:
                    path = self.path_of(entry.name)
                    found.append((os.stat(path).st_mtime, entry.name))
                except (CheckpointRefused, OSError):
                    continue
        return [name for _, name in sorted(found, reverse=True)]

    def path_of(self, name) -> str:
        """The file a name stands for in the folder; CheckpointRefused naming the problem otherwise."""
        if not isinstance(name, str):
            raise CheckpointRefused(f"a checkpoint is named by a string (a file name in {self.folder}), "
                                    f"got {type(name).__name__} {name!r}")
        if name == "":
            return self.default_path
        try:
            size = len(name.encode("utf-8"))
        except UnicodeEncodeError:
            raise CheckpointRefused(f"checkpoint name {name!r}: not encodable as UTF-8") from None
        if "/" in name or "\\" in name or "\0" in name or os.path.isabs(name):
            raise CheckpointRefused(f"checkpoint name {name!r}: a file name in {self.folder}, not a path")
        if name.startswith("."):
            raise CheckpointRefused(f"checkpoint name {name!r}: '.', '..' and hidden names are refused")
        if not name.endswith(SUFFIX) or name == SUFFIX:
            raise CheckpointRefused(f"checkpoint name {name!r}: must end in {SUFFIX}")
        if size > MAX_NAME_BYTES:
            raise CheckpointRefused(f"checkpoint name: longer than {MAX_NAME_BYTES} bytes")
        path = os.path.join(self.folder, name)
        if os.path.dirname(os.path.realpath(path)) != os.path.realpath(self.folder):
            raise CheckpointRefused(f"checkpoint {name!r} is a symbolic link out of {self.folder}: refused")
        return path

    def for_save(self, name) -> str:
        path = self.path_of(name)
        if os.path.lexists(path) and not (os.path.isfile(path) and is_checkpoint(path)):
            raise CheckpointRefused(f"{path} exists and is not a tf_node checkpoint: not overwritten "
                                    "(choose another name)")
        return path

    def for_load(self, name) -> str:
        path = self.path_of(name)
        if not os.path.isfile(path):
            there = self.listing()
            raise CheckpointMissing(f"no checkpoint {os.path.basename(path)!r} in {self.folder} "
                                    f"({'there: ' + ', '.join(there) if there else 'it holds none'})")
        try:
            with open(path, "rb") as stream:
                stream.read(1)
        except OSError as error:
            raise CheckpointRefused(f"{path}: cannot be read ({error.strerror})") from None
        if not is_checkpoint(path):
            raise CheckpointRefused(f"{path} is not a tf_node checkpoint (a torch.save archive): not loaded")
        return path
