"""The forkserver the node's child processes start from: the learners (:mod:`.runner`) and the checkpoint
writer (:mod:`.checkpoints`) share it, so it lives apart from both."""
from __future__ import annotations

import torch


def preloaded_context():
    """A forkserver context whose server imports torch and the learner before it forks the first learner (None
    where there is no forkserver)."""
    try:
        from multiprocessing import forkserver

        context = torch.multiprocessing.get_context("forkserver")
        # torch._dynamo: the first optimizer a process builds imports it (1.9 s here), so the server does once.
        forkserver.set_forkserver_preload(["tf_node.core._forkserver_quiet", "torch", "torch._dynamo",
                                          "tf_node.core.learner"])
        return context
    except (ValueError, ImportError, OSError):
        return None
