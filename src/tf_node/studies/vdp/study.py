"""The study config (``config/vdp_full.yaml``, ``vdp_demo.yaml``, ``vdp_test.yaml``): sizes of the study.

Separate from tf_node's node configs (``config/vdp_offline.yaml``, ``vdp_online.yaml``, ``vdp_drive.yaml``),
which each stage copies per trial with the trial's seed and paths merged in. Relative paths are relative
to the package root.
"""
from __future__ import annotations

import dataclasses
import os
from typing import List

import yaml

from tf_node.studies.vdp.launcher import package_path
from tf_node.typed_config import from_mapping


@dataclasses.dataclass
class DataConfig:
    train: int = 5000
    """Offline training samples, uniform in the 5 m x 5 m state space (thesis: 5,000)."""
    test: int = 2000
    """Test samples (thesis: 2,000), used by every stage's evaluation."""


@dataclasses.dataclass
class OfflineStage:
    trials: int = 6
    """Trials (seeds seed, seed + 1, ...) for mean and std (thesis: 6)."""
    updates: int = 5000
    """Parameter updates per trial (batch 5)."""
    eval_every: int = 100
    """Updates between two test evaluations (100 random test samples each)."""
    node_config: str = "config/vdp_offline.yaml"
    """tf_node config the trials start from."""
    timeout_s: float = 300.0
    """Wall seconds one trial may take."""


@dataclasses.dataclass
class OnlineStage:
    trials: int = 6
    updates: int = 5000
    eval_every: int = 100
    respawn_every_steps: int = 10
    """Exploration: respawn the Husky at a random pose every this many control periods; 0 = none (thesis)."""
    node_config: str = "config/vdp_online.yaml"
    timeout_s: float = 300.0


@dataclasses.dataclass
class RecordStage:
    samples: int = 0
    """Odometry messages to record (the lockstep world stops after them); 0 = as many as ``data.train``."""
    respawn_every_steps: int = 10
    """Respawn the Husky at a random pose every this many control periods, as the online stage explores."""
    node_config: str = "config/vdp_record.yaml"
    """tf_node config of the recording run: the exact field steers (``transfer.params.steer_with``)."""
    timeout_s: float = 300.0


@dataclasses.dataclass
class TrajectoryStage:
    starts: List[List[float]] = dataclasses.field(default_factory=lambda: [
        [-2.3, 2.3, 0.0], [2.3, -2.3, 3.14159], [0.2, 0.1, 0.0], [-2.4, -0.8, 0.0]])
    """Start poses [x, y, yaw] (figures 9 and 16)."""
    duration_s: float = 60.0
    """Simulated seconds driven from each start."""
    network: str = "online"
    """Which trained network drives: ``online`` (thesis figure 16), ``offline`` or ``online_no_exploration``
    (trial 0 of that stage)."""
    reach_distance_m: float = 0.25
    """A trajectory has reached the limit cycle when it ends within this distance of it."""
    node_config: str = "config/vdp_drive.yaml"
    timeout_s: float = 300.0


@dataclasses.dataclass
class StudyConfig:
    mu: float = 1.0
    """Oscillator damping (equation 3.1)."""
    seed: int = 0
    """Data seed; trial i of every stage runs with seed + i."""
    results_dir: str = "results/vdp"
    """Figures and summary.json."""
    work_dir: str = "data/vdp/full"
    """Data sets, per-trial configs, CSV logs, checkpoints, ROS logs (git-ignored)."""
    mode: str = "lockstep"
    """World mode: ``lockstep`` (repeatable for a seed) or ``realtime``."""
    fast: bool = True
    """No wall-clock pacing of the world."""
    world_config: str = "config/worlds/empty.yaml"
    """The world file of the generic world the Husky drives in (husky_world.launch's ``world``)."""
    data: DataConfig = dataclasses.field(default_factory=DataConfig)
    offline: OfflineStage = dataclasses.field(default_factory=OfflineStage)
    online: OnlineStage = dataclasses.field(default_factory=OnlineStage)
    online_no_exploration: OnlineStage = dataclasses.field(
        default_factory=lambda: OnlineStage(respawn_every_steps=0))
    trajectories: TrajectoryStage = dataclasses.field(default_factory=TrajectoryStage)
    record: RecordStage = dataclasses.field(default_factory=RecordStage)
    """The Husky driven by the exact field, recorded into a bag (``make vdp-bag``; issue 15)."""
    offline_bag: OfflineStage = dataclasses.field(default_factory=OfflineStage)
    """The offline stage trained from that bag instead of ``train.npz``, read through the TFs."""

    def path(self, value: str) -> str:
        return value if os.path.isabs(value) else package_path(value)


def load_study(path: str) -> StudyConfig:
    """Read a study YAML; keys not given keep the full study's defaults."""
    with open(path) as stream:
        return from_mapping(StudyConfig, yaml.safe_load(stream) or {})
