"""Training the reaching networks through tf_node's offline stage (``System.run_offline``, ROS-free adapter).

The node config (config/reach_node.yaml) names the model (reach_cnn), the optimizer (Adam 1e-3), the batch
(10) and the loss (MSE); the study overrides the data set files (a 70/30 split by trajectory, exported by
:func:`tf_node.studies.reach.dataset.export_offline`), the epochs and the checkpoint. After the stage the
system is started with learning off and saved, so the checkpoint loads into a running node
(``load_checkpoint``) exactly like any other tf_node checkpoint.
"""
from __future__ import annotations

import os
import time
from typing import Dict, Optional

from tf_node.config import load_config_file
from tf_node.system import System
from tf_node.transfer.inprocess import InProcessAdapter


def train(node_config: str, train_path: str, test_path: str, checkpoint: str, log_csv: str, max_epochs: float,
          residual: bool, loop: str, overrides: Optional[Dict] = None, log=print,
          init_checkpoint: Optional[str] = None) -> Dict:
    """``init_checkpoint``: start from these parameters (DAgger retraining) instead of the seeded init."""
    values = {"offline": {"enabled": True, "dataset": os.path.abspath(train_path),
                          "test_dataset": os.path.abspath(test_path), "max_epochs": max_epochs,
                          "log_csv": os.path.abspath(log_csv)},
              "checkpoint_path": os.path.abspath(checkpoint),
              "model": {"kwargs": {"residual": bool(residual)}},
              "transfer": {"params": {"loop": loop}}}
    if overrides:
        from tf_node.config import merge

        values = merge(values, overrides)
    config = load_config_file(node_config, values)
    # kwargs merge: keep the file's other kwargs
    started = time.monotonic()
    system = System(config, InProcessAdapter(), log=log)
    if init_checkpoint:
        import torch

        system.model.load_state_dict(torch.load(init_checkpoint, map_location="cpu", weights_only=True)["model"])
    report = system.run_offline()
    system.start()
    try:
        system.save(os.path.abspath(checkpoint))
    finally:
        system.shutdown()
    return {"updates": report.updates, "epochs": report.epochs, "seconds": round(time.monotonic() - started, 1),
            "final_test_mse": report.final_test_loss, "best_test_mse": report.best_test_loss,
            "history": [list(map(float, row)) for row in report.history], "checkpoint": os.path.abspath(checkpoint)}
