"""The benchmark's world-state node, in its own process: a closed loop over real ROS topics.

``client``  publishes a 3-float ``std_msgs/Float32MultiArray`` state on ``NS/bench/state`` and waits for the
            action on ``NS/bench/action``; the next state goes out from the action's callback, so there is
            no hand-off between threads on the world's side either. ``layout.data_offset`` tags each state
            with its step number, and an action that answers another step is ignored. It records every
            round trip (publish to action received) and writes them as ``.npz``; with ``--status`` it reads
            tf_node's ``~get_status`` at the start and the end of the measured window (learner updates).
``echo``    the bare floor: answers each state with the same numbers, no node logic; with ``--forward`` it
            answers with the output of the benchmark's MLP instead (the forward and nothing else of tf_node).

python -m tf_node.bench.world_client client --ns /actor_0 --warmup 1000 --steps 5000 --out rtt.npz
"""
from __future__ import annotations

import argparse
import threading
import time
from typing import List, Optional

import numpy as np
import rospy
from std_msgs.msg import Float32MultiArray


def topic(ns: str, name: str) -> str:
    ns = ns.rstrip("/")
    return f"{ns}/bench/{name}" if ns else f"/bench/{name}"


class Client:
    def __init__(self, ns: str, warmup: int, steps: int, seed: int, status: str = "",
                 queue_size: Optional[int] = 1, resend_s: float = 0.2):
        self.warmup, self.steps, self.total = warmup, steps, warmup + steps
        self.states = np.random.default_rng(seed).uniform(-1.0, 1.0, (self.total, 3)).astype(np.float32).tolist()
        self.rtt = np.zeros(self.total)
        self.resend_s = resend_s
        self.status_name = status
        self.snapshots = []  # (perf_counter, actor_steps, learner_updates) at the window's start and end
        self.i = 0
        self.resent = 0
        self.stale = 0
        self.t_sent = 0.0
        self.done = threading.Event()
        self._lock = threading.Lock()
        self.msg = Float32MultiArray()
        self.pub = rospy.Publisher(topic(ns, "state"), Float32MultiArray, queue_size=queue_size, tcp_nodelay=True)
        self.sub = rospy.Subscriber(topic(ns, "action"), Float32MultiArray, self._on_action, queue_size=1,
                                    tcp_nodelay=True)
        self._status = None
        if status:
            from tf_node.srv import GetStatus

            rospy.wait_for_service(status, timeout=120.0)
            self._status = rospy.ServiceProxy(status, GetStatus, persistent=True)

    def _snapshot(self) -> None:
        if self._status is None:
            self.snapshots.append((time.perf_counter(), -1, -1))
            return
        status = self._status().status
        self.snapshots.append((time.perf_counter(), status.actor_steps, status.learner_updates))

    def _send(self) -> None:
        msg = self.msg
        msg.data = self.states[self.i]
        msg.layout.data_offset = self.i
        self.t_sent = time.perf_counter()
        self.pub.publish(msg)

    def _on_action(self, msg: Float32MultiArray) -> None:
        t = time.perf_counter()
        with self._lock:
            if self.done.is_set():
                return
            if msg.layout.data_offset != self.i:
                self.stale += 1
                return
            self.rtt[self.i] = t - self.t_sent
            self.i += 1
            if self.i == self.warmup:
                self._snapshot()
            if self.i >= self.total:
                self._snapshot()
                self.done.set()
                return
            self._send()

    def wait_connected(self, timeout: float = 120.0) -> None:
        deadline = time.monotonic() + timeout
        while self.pub.get_num_connections() < 1 or self.sub.get_num_connections() < 1:
            if time.monotonic() > deadline or rospy.is_shutdown():
                raise TimeoutError(f"no subscriber on {self.pub.resolved_name} or no publisher on "
                                   f"{self.sub.resolved_name} within {timeout} s")
            time.sleep(0.05)
        time.sleep(0.3)  # both directions' connections settle

    def run(self, timeout: float) -> None:
        with self._lock:
            if self.warmup == 0:
                self._snapshot()
            self._send()
        last, deadline = -1, time.monotonic() + timeout
        while not self.done.wait(self.resend_s):
            if rospy.is_shutdown() or time.monotonic() > deadline:
                break
            with self._lock:  # no answer for resend_s (a state dropped, a sample rejected): send it again
                if self.i == last and not self.done.is_set():
                    self.resent += 1
                    self._send()
                last = self.i


def echo(ns: str, queue_size: Optional[int], forward: Optional[List[int]] = None, realtime: int = 0) -> None:
    """Answer each state: with the same numbers, or with ``forward`` (the hidden widths of the benchmark's
    MLP) with the model's output, computed as the actor computes it (tensor, ``forward_sample``, list) and with
    nothing else of tf_node. ``realtime``: the thread that answers enters SCHED_FIFO at its first message, as
    an actor's thread does (the rest of the process stays at the normal class: with all of rospy's threads at
    SCHED_FIFO on one core, its XML-RPC thread spins at shutdown and starves the others for good)."""
    pub = rospy.Publisher(topic(ns, "action"), Float32MultiArray, queue_size=queue_size, tcp_nodelay=True)
    reply = Float32MultiArray()
    if forward:
        from tf_node.bench.floors import bare_forward

        compute = bare_forward(forward)
    else:
        compute = None
    promoted = set()

    def answer(msg: Float32MultiArray) -> None:
        if realtime and threading.get_ident() not in promoted:
            from tf_node.core.affinity import set_realtime

            promoted.add(threading.get_ident())
            set_realtime(realtime)  # refused: the echo stays at the normal class, as the actor does then
        reply.data = compute(msg.data) if compute is not None else msg.data
        reply.layout.data_offset = msg.layout.data_offset
        pub.publish(reply)

    rospy.Subscriber(topic(ns, "state"), Float32MultiArray, answer, queue_size=1, tcp_nodelay=True)
    rospy.spin()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("mode", choices=["client", "echo"])
    parser.add_argument("--ns", default="")
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--status", default="", help="tf_node's get_status service, for learner updates")
    parser.add_argument("--queue-size", type=int, default=1, help="publisher queue size; 0 = synchronous")
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--forward", default="", help="echo: answer with this MLP's output (hidden widths: 50,50,50)")
    parser.add_argument("--realtime", type=int, default=0, help="echo: SCHED_FIFO priority of the answering thread")
    parser.add_argument("--out", default="")
    args = parser.parse_args(rospy.myargv(argv)[1:] if argv is None else argv)
    queue_size = args.queue_size or None
    name = ("bench_world_" if args.mode == "client" else "bench_echo_") + (args.ns.strip("/").replace("/", "_") or "root")
    rospy.init_node(name, disable_signals=args.mode == "client")
    if args.mode == "echo":
        echo(args.ns, queue_size, [int(w) for w in args.forward.split(",")] if args.forward else None, args.realtime)
        return
    client = Client(args.ns, args.warmup, args.steps, args.seed, args.status, queue_size)
    client.wait_connected()
    started = time.perf_counter()
    client.run(args.timeout)
    wall = time.perf_counter() - started
    measured = client.rtt[client.warmup:client.i]
    if args.out:
        snapshots = np.array(client.snapshots, dtype=np.float64).reshape(-1, 3)
        np.savez(args.out, rtt=measured, snapshots=snapshots, resent=client.resent, stale=client.stale,
                 completed=client.i, wall=wall)
    print(f"{name}: {client.i} steps, {client.resent} resent, {client.stale} stale, round trip median "
          f"{np.median(measured) * 1e3 if len(measured) else float('nan'):.3f} ms", flush=True)


if __name__ == "__main__":
    main()
