"""Bags as data sets: rosbag recordings read through the node's own transfer functions.

``offline.dataset``, ``offline.test_dataset`` and ``evaluation.dataset`` may name a ``.bag``, a folder of bags
or a list of bags. :func:`load_bags` turns them into the arrays an ``.npz`` data set holds (``input_0``..,
``target``), by the rules of the online node, so that a recording trains the network the way the robot
would have online:

* the node's TF files are loaded by a :class:`~tf_node.transfer.manager.TransferManager`, as
  :meth:`tf_node.composition.Composition.start` loads them, through an adapter that only records the
  subscriptions: the topics the TFs read, resolved in each actor's namespace by the node's own name resolution
  (``bags.remap`` maps a recording's other names onto them);
* the messages of those topics are read in the order they were recorded (record time, across every bag),
  deserialized into the classes the TFs declare, and handed to the same callbacks a subscriber would call:
  ``@latest`` bindings keep their latest message, world states go through ``to_input``, supervising signals
  through ``to_target``, with the same shape and finiteness checks as online;
* a state pairs with its target in the core's :class:`~tf_node.core.pairing.Pairer` with the record time as
  its clock: by header stamp, else by arrival within ``actors.pairing_window_s``; a supervisor on the
  world-state topic reads the same message;
* a sample a TF rejects (it raises, returns the wrong shape or NaN) is dropped and counted by reason; a
  recording without one usable sample is an error before training starts;
* a bag that does not open, or whose data cannot be read past some point (damaged inside its data, its index
  intact), is a :class:`BagDamaged` naming the bag and where reading stopped (the message, its record time,
  its byte), from either reader; one of a folder's bags is left out instead, named and counted in the report.

With an RL rule (``algorithm.name`` td3, ddpg, sac) the same reading gives transitions (``obs_i``, ``action``,
``reward``, ``next_obs_i``, ``terminal``), by the rules of :class:`~tf_node.core.rl_actor.RlActor`:

* the ``@recorded_action`` TF turns the recorded command (the node's own ``cmd_vel``, a teleoperator's) into
  the action in the declared bounds, scaled to [-1, 1] as the replay stores it. A stamped command answers
  the state of its stamp (tf_node's action TFs copy the state's header); an unstamped one (a Twist) is the
  action of a step if it is the latest recorded before the next state, no older than
  ``actors.pairing_window_s`` (a world holds its last command). rosbag writes each topic from its own
  connection, so a state and the command answering it can be recorded in either order a moment apart:
  commands up to ``bags.reorder_s`` before a state count as its own. At fast-lockstep rates (a few ms per
  step) that cannot tell them apart: record such runs in real time, or stamp the commands;
* the ``@reward`` and ``@episode_end`` TFs (and ``episodes.max_steps``) read each state as online;
* episodes start where a recording of the node's ``~episode_starts`` says (the ``@episode_reset`` TF runs
  again there, with the actor's own ``episode.rng`` stream, the recorded evaluation flag and held-out index
  and as many calls as it took online: the goals online are drawn again), or, in a recording without them,
  at the first state and after each end. The reset TF's ``world.call`` reaches no world here: it answers
  with the service's default response, ``success`` set. States stamped up to a reset are from before it;
  evaluation episodes give no transitions, as online.

The result is cached (``bags.cache``, one folder of ``.npy`` files per entry) under a key of the bags (path,
size, modification time), the contents of the TF files and of the modules they import of their own, and
everything else the conversion depends on, so a second run starts at once and an edited TF
file or changed ``transfer.params`` converts again. Two readers: ``rosbags`` (pure Python, from PyPI) and
Debian's ``rosbag`` Python API; ``bags.reader: auto`` takes rosbags, measured faster
(``python -m tf_node.bench.bags``, ``results/rosbag/read.json``). Either way tf_node deserializes the raw
bytes itself into the TFs' declared classes: rosbag's own messages are classes generated from the bag's
definitions, which a TF's ``isinstance`` check (and ``ActorFunctions``' type check) would reject.

Nothing here needs a ROS master. The rooms, one job each: :mod:`.sources` (which files), :mod:`.readers` (the
two readers), :mod:`.conversion` (what a conversion depends on, what it did), :mod:`.reading` (the TFs wired to a
recording), :mod:`.supervised` (paired samples), :mod:`.transitions` (RL transitions), :mod:`.cache`;
:func:`load_bags` here puts them together, and this module keeps the names users import from it.
"""
from __future__ import annotations

import os
import time
from typing import Callable, Dict, Tuple

import numpy as np

from tf_node.data.cache import CACHE_FORMAT, cache_key, default_cache_dir, helper_files, read_cache, write_cache
from tf_node.data.conversion import BagReport, Conversion
from tf_node.data.readers import READERS, BagDamaged, RosbagReader, RosbagsReader, reader_class
from tf_node.data.reading import Wiring, read_bags
from tf_node.data.sources import DatasetError, DatasetSpec, expand, expand_sources, is_bag_spec
from tf_node.transfer.inprocess import resolve_name

__all__ = ["load_bags", "read_bags", "Conversion", "BagReport", "DatasetError", "BagDamaged", "DatasetSpec",
           "expand", "expand_sources", "is_bag_spec", "reader_class", "READERS", "RosbagReader", "RosbagsReader",
           "CACHE_FORMAT", "cache_key", "default_cache_dir", "helper_files"]


def load_bags(spec: DatasetSpec, conversion: Conversion, reader: str = "auto", cache: bool = True,
              cache_dir: str = "", resolve: Callable[[str, str], str] = resolve_name,
              resolve_path: Callable[[str], str] = os.path.abspath, progress: bool = False,
              key: str = "dataset") -> Tuple[Dict[str, np.ndarray], BagReport]:
    """The arrays of the bags ``spec`` names (a bag, a folder, a list), from the cache where it has them."""
    paths, skippable = expand_sources(spec, resolve_path, key)
    try:
        wiring = Wiring(conversion, resolve)
        reader_name = reader_class(reader).name
        if not cache:
            return read_bags(paths, conversion, reader, resolve, progress, wiring, skippable=skippable)
        started = time.perf_counter()
        entry = os.path.join(cache_dir or default_cache_dir(), cache_key(paths, wiring, reader_name))
        if os.path.isdir(entry):
            hit = read_cache(entry, paths)
            if hit is not None:
                hit[1].seconds = time.perf_counter() - started
                named = [text for bag, text in hit[1].damaged.items() if bag not in skippable]
                if named:  # the same bags, named by themselves now (the key holds paths, not how they were named)
                    raise DatasetError(named[0])
                return hit
        arrays, report = read_bags(paths, conversion, reader, resolve, progress, wiring, skippable=skippable)
        report.key = os.path.basename(entry)
        write_cache(entry, arrays, report)
        return arrays, report
    except DatasetError as error:
        raise DatasetError(f"{key}: {error}") from error
