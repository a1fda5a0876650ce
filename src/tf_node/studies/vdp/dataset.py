"""Offline data: positions uniform in the 5 m x 5 m state space, labelled with the exact oscillator velocity.

The ``.npz`` format is tf_node's offline format: ``input_0`` (positions, float32 ``[N, 2]``) and ``target``
(oscillator velocities, float32 ``[N, 2]``).

    python -m tf_node.studies.vdp.dataset --out data/vdp --train 5000 --test 2000 --seed 0
"""
from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
from typing import Dict, Tuple

import numpy as np

from tf_node.studies.vdp.oscillator import field

HALF_WIDTH = 2.5
"""The state space is [-HALF_WIDTH, HALF_WIDTH]^2 metres (the thesis's five times five metres)."""


def sample(count: int, rng: np.random.Generator, mu: float = 1.0,
           half_width: float = HALF_WIDTH) -> Tuple[np.ndarray, np.ndarray]:
    """``count`` uniform positions and their oscillator velocities, both float32 ``[count, 2]``."""
    positions = rng.uniform(-half_width, half_width, size=(count, 2))
    return positions.astype(np.float32), field(positions, mu).astype(np.float32)


def write(path: str, positions: np.ndarray, targets: np.ndarray) -> str:
    """Write one data set in tf_node's offline format; returns ``path``. Atomic (a temporary file in the same
    folder, then a rename): two nodes making a missing data set at once (``make_data``, tf_node.config) each
    read a whole file."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".tmp-", suffix=".npz", dir=folder)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)  # as np.savez would have made it, not mkstemp's 0600
        with os.fdopen(handle, "wb") as stream:
            np.savez(stream, input_0=positions.astype(np.float32), target=targets.astype(np.float32))
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    return path


def make(out_dir: str, train: int = 5000, test: int = 2000, seed: int = 0, mu: float = 1.0) -> Dict[str, str]:
    """Write ``train.npz`` and ``test.npz`` (disjoint draws of one seeded generator) into ``out_dir``."""
    rng = np.random.default_rng(seed)
    paths = {}
    for name, count in (("train", train), ("test", test)):
        paths[name] = write(os.path.join(out_dir, f"{name}.npz"), *sample(count, rng, mu))
    return paths


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="data/vdp", help="output directory (default data/vdp)")
    parser.add_argument("--train", type=int, default=5000)
    parser.add_argument("--test", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mu", type=float, default=1.0)
    args = parser.parse_args(argv)
    for name, path in make(args.out, args.train, args.test, args.seed, args.mu).items():
        print(f"{name}: {path}")


if __name__ == "__main__":
    main()
