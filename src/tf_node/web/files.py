"""The TF files the page may read and write: exactly those of tf_node's ``transfer.files``, nothing else.

A request names a file by its entry in ``transfer.files`` (as the config spells it); the server looks the
name up in a fixed table built at start. No request path is ever joined to a directory, so ``../`` or an
absolute path cannot reach another file: an unknown name is refused whatever it contains.

A TF file that is a symbolic link is written through: the save goes to the file the link names now
(atomically, in that file's folder), and the link stays a link, as tf_node reads it. A link that leads out
of the TF folders (the folders its entry is looked up in: the config file's, the package's
``transfer_functions/``, an absolute entry's own) is refused with a message instead.
"""
from __future__ import annotations

import dataclasses
import os
import tempfile
from typing import Dict, List, Sequence

from tf_node.config import TRANSFER_DIR, transfer_file_candidates


class FileRefused(LookupError):
    """A name that is not one of the node's TF files (the server answers 404 with this message)."""


class LinkRefused(PermissionError):
    """A TF file whose symbolic link leads out of the TF folders (the server answers 403 with this message)."""


@dataclasses.dataclass(frozen=True)
class TfFile:
    name: str
    """The entry of ``transfer.files`` (what the page shows and sends back)."""
    path: str
    """Where it is on disk, as tf_node finds it (a link stays a link: :meth:`TfFiles.target` follows it)."""


class TfFiles:
    def __init__(self, entries: Sequence[str], config_dir: str):
        self._files: Dict[str, TfFile] = {}
        for entry in entries:
            candidates = transfer_file_candidates(entry, config_dir)
            found = next((c for c in candidates if os.path.isfile(c)), None)
            if found is None:
                raise FileNotFoundError(f"transfer.files: {entry!r} not found (looked in {', '.join(candidates)})")
            self._files[entry] = TfFile(entry, os.path.abspath(found))
        # Where a link may lead: the folders tf_node looks TF files up in (and each entry's own).
        folders = {TRANSFER_DIR} | {os.path.dirname(os.path.abspath(candidate)) for entry in entries
                                    for candidate in transfer_file_candidates(entry, config_dir)}
        self.folders = sorted({os.path.realpath(f) for f in folders})

    def listing(self) -> List[TfFile]:
        return list(self._files.values())

    def get(self, name: str) -> TfFile:
        try:
            return self._files[name]
        except (KeyError, TypeError):
            raise FileRefused(f"not one of the node's transfer.files: {name!r}") from None

    def name_of(self, path: str) -> str:
        """The entry for a file tf_node reports (``TFError.file``), or '' when it is not one of ours."""
        if not path:
            return ""
        real = os.path.realpath(path)
        found = next((f for f in self._files.values() if real == os.path.realpath(f.path)), None)
        return found.name if found else ""

    def names_by_base(self, base: str) -> List[str]:
        """The entries whose file has this base name (``~status``'s ``flawed`` names files so)."""
        return [f.name for f in self._files.values()
                if base in (os.path.basename(f.path), os.path.basename(os.path.realpath(f.path)))]

    def target(self, name: str) -> str:
        """The file a save writes: the entry's file, or the one its symbolic link names now, if that stays in
        the TF folders; LinkRefused naming both otherwise."""
        path = self.get(name).path
        real = os.path.realpath(path)
        if real != path and not any(real.startswith(folder + os.sep) for folder in self.folders):
            raise LinkRefused(f"{name} is a symbolic link to {real}, outside the TF folders "
                              f"({', '.join(self.folders)}): not saved (edit {real} itself, or copy it into a "
                              "TF folder and point the link there)")
        return real

    def read(self, name: str) -> str:
        with open(self.get(name).path, encoding="utf-8") as stream:
            return stream.read()

    def write(self, name: str, text: str) -> None:
        """Write atomically: a temp file in the same folder, fsync, os.replace. tf_node's watcher, polling
        modification times, never loads half a file; the file keeps its permission bits. A symbolic link is
        written through (:meth:`target`): the temp file goes in the target's folder and replaces the target."""
        path = self.target(name)
        folder = os.path.dirname(path)
        mode = os.stat(path).st_mode & 0o7777
        fd, temp = tempfile.mkstemp(prefix=".tf_web_", suffix=".py.tmp", dir=folder)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as stream:
                stream.write(text)
                stream.flush()
                os.fsync(stream.fileno())
            os.chmod(temp, mode)
            os.replace(temp, path)
        except BaseException:
            if os.path.exists(temp):
                os.unlink(temp)
            raise
