"""What the machine allows, measured in the same run as the closed loop (the benchmark's floors).

``forward_floor``   the same model's forward pass alone: 3 floats in, tensor, ``inference_mode`` forward
                    (the actor's call, :func:`tf_node.core.actor.forward_sample`),
                    3 floats out, one torch thread (what the actor's compute stage cannot go below)
``training_floor``  a bare Adam + MSE step on one fixed batch of the learner's size, in a loop alone
                    (the learner's ceiling: no replay sampling, no parameter publication)
``rospy_floor_samples``  a bare rospy ping-pong of the benchmark's message with an echo node: the world client
                    of the closed loop against :func:`tf_node.bench.world_client.echo` (no node logic);
                    unpinned, and again placed as the closed loop places the world node and the actor;
                    and placed with an echo that answers with the model's output (the forward echo: the
                    forward where the actor runs it, between the world node's turns on the same core)
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np
import torch

from tf_node.config import ModelConfig
from tf_node.models import build_model
from tf_node.core.actor import forward_sample
from tf_node.core.parameters import clone_model


def percentiles(values_s, scale: float = 1e3) -> Dict[str, float]:
    """Median, p99, max and mean in ms of durations in seconds."""
    v = np.asarray(values_s, dtype=np.float64) * scale
    if not len(v):
        return {"median": float("nan"), "p99": float("nan"), "max": float("nan"), "mean": float("nan")}
    return {"median": float(np.median(v)), "p99": float(np.percentile(v, 99)), "max": float(v.max()),
            "mean": float(v.mean())}


def model_for(hidden: List[int], seed: int = 0) -> torch.nn.Module:
    return build_model(ModelConfig(input_shapes=[[3]], output_shape=[3], hidden=list(hidden)), seed)


def bare_forward(hidden: List[int]) -> Callable[[Sequence[float]], list]:
    """The benchmark model's forward for one state, as the actor computes it and with nothing else: 3 floats
    to a tensor, :func:`tf_node.core.actor.forward_sample` under ``inference_mode``, the output as a list, on
    one torch thread. The forward floor times it; the forward echo answers with it."""
    torch.set_num_threads(1)
    model = clone_model(model_for(hidden))

    def compute(state: Sequence[float]) -> list:
        with torch.inference_mode():
            return forward_sample(model, (torch.tensor(state, dtype=torch.float32),)).tolist()

    return compute


def forward_floor(hidden: List[int], iterations: int = 2000, warmup: int = 200) -> Dict[str, float]:
    compute = bare_forward(hidden)
    rng = np.random.default_rng(1)
    states = rng.uniform(-1, 1, (iterations + warmup, 3)).astype(np.float32).tolist()
    times = np.zeros(iterations + warmup)
    for i, state in enumerate(states):
        t0 = time.perf_counter()
        compute(state)
        times[i] = time.perf_counter() - t0
    return percentiles(times[warmup:])


def training_floor(hidden: List[int], batch_size: int = 5, seconds: float = 2.0, lr: float = 1e-3) -> float:
    """Updates per second of a bare training loop on one fixed batch."""
    torch.set_num_threads(1)
    model = model_for(hidden)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr)
    loss_fn = torch.nn.MSELoss()
    generator = torch.Generator().manual_seed(3)
    x = torch.rand(batch_size, 3, generator=generator) * 2 - 1
    y = torch.rand(batch_size, 3, generator=generator)

    def step():
        optimizer.zero_grad(set_to_none=True)
        loss = loss_fn(model(x), y)
        loss.backward()
        optimizer.step()
        return float(loss.detach())

    for _ in range(20):
        step()
    count, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        step()
        count += 1
    return count / (time.perf_counter() - start)


def world_placement(cpus: List[int], batch: bool) -> None:
    """In a world node's child process before exec: pin it to ``cpus``; ``batch``: SCHED_BATCH.

    Where the world node shares the actor's core, a world node woken by the action would preempt the actor in
    the middle of its publish and save stages, which then count the world's work as the actor's (3x50: publish
    0.071 -> 0.021 ms, save 0.054 -> 0.034 ms). SCHED_BATCH never preempts a running task on wake-up; it runs
    when the actor blocks for the next state. It needs no privileges.
    """
    from tf_node.core.affinity import pin_to_cpus

    pin_to_cpus(cpus)
    if batch and hasattr(os, "SCHED_BATCH"):
        try:
            os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
        except OSError:
            pass


def rospy_floor_samples(env: Dict[str, str], workdir: str, steps: int = 2000, warmup: int = 200,
                        queue_size: int = 1, cpus: Optional[List[int]] = None, realtime: int = 0,
                        forward: Optional[List[int]] = None) -> np.ndarray:
    """Round trips (s) of the world client against a bare echo node, both in their own processes.

    Unplaced (``cpus`` None): wherever the scheduler puts them, both with rospy's queued publisher. Placed:
    both on ``cpus``, the client SCHED_BATCH as the closed loop's world node, and the echo in the actor's
    place: synchronous publisher, its answering thread at the actor's class (``realtime``). ``forward``: the
    echo answers with that MLP's output (:func:`tf_node.bench.world_client.echo`).
    """
    echo_args = ["--queue-size", str(queue_size)]
    echo_placement = client_placement = None
    if cpus:
        echo_args = ["--queue-size", "0", "--realtime", str(realtime)]
        echo_placement = lambda: world_placement(cpus, batch=False)  # noqa: E731
        client_placement = lambda: world_placement(cpus, batch=True)  # noqa: E731
    if forward:
        echo_args += ["--forward", ",".join(str(w) for w in forward)]
    out = os.path.join(workdir, "floor_rospy.npz")
    if os.path.exists(out):
        os.unlink(out)
    ns = "/floor"
    echo = subprocess.Popen([sys.executable, "-m", "tf_node.bench.world_client", "echo", "--ns", ns, *echo_args],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=echo_placement)
    try:
        subprocess.run([sys.executable, "-m", "tf_node.bench.world_client", "client", "--ns", ns,
                        "--warmup", str(warmup), "--steps", str(steps), "--queue-size", str(queue_size),
                        "--timeout", "120", "--out", out], env=env, check=True, timeout=180,
                       stdout=subprocess.DEVNULL, preexec_fn=client_placement)
    finally:
        echo.terminate()
        try:
            echo.wait(10)
        except subprocess.TimeoutExpired:
            echo.kill()
    with np.load(out) as data:
        return np.array(data["rtt"])
