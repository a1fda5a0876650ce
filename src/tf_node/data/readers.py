"""The two bag readers, one interface: ``rosbags`` (pure Python, from PyPI) and Debian's ``rosbag`` Python API.

Each yields the raw bytes of the messages on the topics asked for, in record order, and names where reading
stopped in a damaged bag (:class:`BagDamaged`); ``bags.reader: auto`` takes rosbags, measured faster
(``python -m tf_node.bench.bags``, ``results/rosbag/read.json``).
"""
from __future__ import annotations

import heapq
import itertools
from typing import Any, Iterator, List, Optional, Sequence, Tuple

from tf_node.data.sources import DatasetError

READERS = ("auto", "rosbags", "rosbag")


class BagDamaged(DatasetError):
    """A bag that cannot be opened, or whose data cannot be read past some point (a bag damaged inside its
    data can have an intact index, so opening it succeeds): names the bag and where reading stopped. A bag
    named by itself stops the conversion with it; one of a folder's bags is skipped, counted and logged."""

    def __init__(self, path: str, where: str, error: BaseException):
        self.path = path
        self.where = where
        """``opening``, or the message and the byte where reading stopped."""
        self.error = error
        detail = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        text = (f"{path}: not a readable bag: {error}" if where == "opening"
                else f"{path}: damaged bag, reading stopped at {where}: {detail}")
        super().__init__(text)


Connection = Tuple[str, str, str, int]
"""(topic, message type as ``pkg/Name``, md5 sum, message count) of one connection in a bag."""


def _place(index: int, total: int, stamp_ns: Optional[int], byte: str) -> str:
    """Where reading stopped: the message (1-based, of those on the TFs' topics), its record time, its byte."""
    text = f"message {index + 1:,} of {total:,} on the transfer functions' topics"
    if stamp_ns is not None:
        text += f" (record time {stamp_ns * 1e-9:.3f} s"
        text += f", {byte})" if byte else ")"
    return text


class RosbagsReader:
    """A bag through ``rosbags.rosbag1`` (pure Python): raw message bytes in record order."""

    name = "rosbags"

    def __init__(self, path: str):
        from pathlib import Path

        from rosbags.rosbag1 import Reader
        self.path = path
        self._reader = Reader(Path(path))
        try:
            self._reader.open()
        except Exception as error:  # rosbags' ReaderError and whatever a truncated file raises
            raise BagDamaged(path, "opening", error) from error

    def connections(self) -> List[Connection]:
        # rosbags names ROS 1 types the ROS 2 way (nav_msgs/msg/Odometry)
        return [(c.topic, c.msgtype.replace("/msg/", "/"), c.digest, c.msgcount) for c in self._reader.connections]

    def messages(self, topics: Sequence[str]) -> Iterator[Tuple[float, str, bytes]]:
        wanted = [c for c in self._reader.connections if c.topic in set(topics)]
        count = 0
        # The try around the loop: an error the consumer raises never reaches a generator (only GeneratorExit at
        # a close, which is no Exception), so what is caught here is the reader's.
        try:
            for connection, stamp_ns, raw in self._reader.messages(connections=wanted):
                yield stamp_ns * 1e-9, connection.topic, raw
                count += 1
        except Exception as error:  # ReaderError, a short read, the record's time not the index's (an assert)
            raise BagDamaged(self.path, self._where(wanted, count), error) from error

    def _where(self, wanted: Sequence[Any], index: int) -> str:
        total = sum(len(self._reader.indexes.get(c.id, ())) for c in wanted)
        try:
            from rosbags.rosbag1.reader import decompressors
            entry = next(itertools.islice(heapq.merge(*[self._reader.indexes[c.id] for c in wanted]), index, None))
            chunk = self._reader.chunks[entry.chunk_pos]
            if chunk.decompressor is decompressors["none"]:
                byte = f"record at byte {chunk.datapos + entry.offset:,}"
            else:
                byte = f"compressed chunk at byte {chunk.datapos:,}, record at {entry.offset:,} in it"
            return _place(index, total, entry.time, byte)
        except Exception:  # noqa: BLE001 - the index entry is a detail: the message number stands without it
            return _place(index, total, None, "")

    def close(self) -> None:
        self._reader.close()


class RosbagReader:
    """A bag through Debian's ``rosbag`` Python API, raw mode (tf_node deserializes)."""

    name = "rosbag"

    def __init__(self, path: str):
        import rosbag
        self.path = path
        try:
            self._bag = rosbag.Bag(path)
        except Exception as error:  # ROSBagException, ROSBagUnindexedException, OSError
            raise BagDamaged(path, "opening", error) from error

    def connections(self) -> List[Connection]:
        topics = self._bag.get_type_and_topic_info().topics
        # The public API gives types and counts; the md5 sums are on the bag's connection records.
        md5 = {c.topic: c.md5sum for c in self._bag._connections.values()}
        return [(topic, info.msg_type, md5.get(topic, "*"), info.message_count) for topic, info in topics.items()]

    def messages(self, topics: Sequence[str]) -> Iterator[Tuple[float, str, bytes]]:
        count = 0
        try:
            for topic, raw, stamp in self._bag.read_messages(topics=list(topics), raw=True):
                yield stamp.to_sec(), topic, raw[1]
                count += 1
        except Exception as error:  # ROSBagFormatException, a short read, a chunk that does not decompress
            raise BagDamaged(self.path, self._where(topics, count), error) from error

    def _where(self, topics: Sequence[str], index: int) -> str:
        # rosbag's own order of reading (Bag._get_entries), so the index-th entry is the record that failed
        try:
            connections = list(self._bag._get_connections(list(topics)))
            total = sum(len(index_) for index_ in self._bag._get_indexes(connections))
        except Exception:  # noqa: BLE001
            return f"message {index + 1:,} on the transfer functions' topics"
        try:
            entry = next(itertools.islice(self._bag._get_entries(connections), index, None))
            header = self._bag._chunk_headers[entry.chunk_pos]
            if header.compression == "none":
                byte = f"record at byte {header.data_pos + entry.offset:,}"
            else:
                byte = f"compressed chunk at byte {header.data_pos:,}, record at {entry.offset:,} in it"
            return _place(index, total, entry.time.to_nsec(), byte)
        except Exception:  # noqa: BLE001 - the index entry is a detail: the message number stands without it
            return _place(index, total, None, "")

    def close(self) -> None:
        self._bag.close()


def reader_class(name: str) -> type:
    """The reader ``bags.reader`` names; ``auto``: rosbags where it is installed, else Debian's rosbag."""
    if name not in READERS:
        raise DatasetError(f"bags.reader: one of {', '.join(READERS)}, got {name!r}")
    if name == "auto":
        try:
            import rosbags.rosbag1  # noqa: F401
            return RosbagsReader
        except ImportError:
            return RosbagReader
    return RosbagsReader if name == "rosbags" else RosbagReader
