"""``make distributed``: what remote actors cost and how they scale, on namespace hosts (docs/distributed.md).

python -m tf_node.bench.distributed --out results/distributed [--vdp-work-dir data/vdp/full] [--quick]

Measured in one run, on hosts made of network namespaces on this machine (:mod:`tf_node.bench.netns`):

* ``sizes``: the bytes of one experience batch (VDP rows) and of one parameter broadcast, 3 x 50 to 20 x 500
  (the serialised messages, exact);
* ``lag``: for each model size, a probe learner host publishing parameter versions at a fixed rate and
  broadcasting them by the K-or-T rule, and a probe actor host stepping at 500 Hz: the time from a broadcast
  to the actor's first step on it, and how many versions behind the learner that step was;
* ``ingest``: one actor host floods the learner host's tf_node with VDP experience batches: rows/s accepted;
* ``scaling``: tf_node on the learner host, 1, 2 and 4 actor hosts each with a bullet Husky world (the VDP
  study's set-up): actor steps/s per host, experience rows and bytes/s, learner updates/s;
* ``one_host_reference``: the VDP study's one-host online trials (``--vdp-work-dir``, from ``make vdp``):
  their last evaluation and the mean over their last fifth, what the three-host rostest compares with;
* ``paper``: the limits for 100 actor hosts at 50 Hz, from the measured sizes and rates.

Every figure is a median or a ratio of this run. The probes are the subcommands ``probe-learner``,
``probe-actor`` and ``flood``, which this module starts inside the namespaces.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import threading
import time
from typing import Any, Dict, List, Optional

import numpy as np

from tf_node.studies.vdp.launcher import package_path, write_node_config

SIZES = {"3x50": [50] * 3, "3x500": [500] * 3, "20x50": [50] * 20, "20x500": [500] * 20}
VDP_FIELDS = [("input_0", (2,)), ("target", (2,))]
BATCH_ROWS = 50
PROBE_TOPIC = "/tf_node_remote/parameters"
WINDOW = (4000, 5000)
"""The updates whose evaluations the three-host test averages: the last fifth of the study's 5,000."""
ACTOR_HZ = 50.0
"""The control rate of the paper figures (the bullet worlds' 50 Hz control period)."""
TARGETS = {"lag_median_ms": {"3x50": 5.0, "20x500": 300.0}, "ingest_rows_per_s": 10000}


def model(hidden: List[int]):
    import torch
    from tf_node.models.mlp import MLP

    torch.manual_seed(0)
    return MLP([[2]], [2], list(hidden))


# -- message sizes ------------------------------------------------------------------------------------------
def sizes() -> Dict[str, Any]:
    import torch
    from tf_node.core.parameters import ParameterStore
    from tf_node.models import count_parameters
    from tf_node.msg import Experience, Parameters
    from tf_node.remote.codec import RowLayout, message_bytes, pack_parameters, pack_rows, tensor_layout
    from rospy.numpy_msg import numpy_msg

    layout = RowLayout.of(VDP_FIELDS)
    rows = [(torch.rand(2), torch.rand(2)) for _ in range(BATCH_ROWS)]
    batch = pack_rows(layout, rows, numpy_msg(Experience)(host="host1", run_id="learner-1234-abcdef01",
                                                          parameter_version=123456))
    batch_bytes = message_bytes(batch) + 4  # TCPROS's length prefix
    result = {"experience": {"rows_per_batch": BATCH_ROWS, "bytes_per_batch": batch_bytes,
                             "bytes_per_row": batch_bytes / BATCH_ROWS,
                             "bytes_per_s_per_actor_at_50_hz": batch_bytes / BATCH_ROWS * ACTOR_HZ},
              "parameters": {}}
    for name, hidden in SIZES.items():
        net = model(hidden)
        store = ParameterStore(net)
        flat = torch.empty(store.numel)
        store.read_flat(flat)
        msg = pack_parameters(tensor_layout(net), flat.numpy(), 123456, "learner-1234-abcdef01", time.time(),
                              numpy_msg(Parameters)())
        result["parameters"][name] = {"parameters": count_parameters(net), "bytes_per_broadcast": message_bytes(msg) + 4}
    return result


# -- probes (run inside the namespaces) -------------------------------------------------------------------------
def probe_learner(args) -> None:
    """A learner host's broadcast path with a fake learner: a new version every 1/rate s, the K-or-T rule."""
    import rospy
    import torch
    from tf_node.config import RemoteConfig
    from tf_node.core.parameters import ParameterStore
    from tf_node.remote.learner_host import Broadcaster
    from tf_node.remote.ros import ParametersMsg

    rospy.init_node("probe_learner", disable_signals=True)
    net = model(SIZES[args.size])
    store = ParameterStore(net)
    broadcaster = Broadcaster(RemoteConfig(publish_every_versions=args.every, publish_period_s=args.period),
                              store, net, f"probe-{os.getpid()}")
    publisher = rospy.Publisher(PROBE_TOPIC, ParametersMsg, queue_size=1, latch=True, tcp_nodelay=True)
    deadline = time.monotonic() + 60
    while publisher.get_num_connections() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    versions: List[float] = []  # versions[v - 1] = when version v was published into the store
    stop = threading.Event()

    def learner():
        first = next(net.parameters())
        period = 1.0 / args.rate
        next_time = time.monotonic()
        while not stop.is_set():
            with torch.no_grad():
                first.add_(1e-6)
            store.publish(net)
            versions.append(time.time())
            next_time += period
            stop.wait(max(0.0, next_time - time.monotonic()))
    thread = threading.Thread(target=learner, daemon=True)
    thread.start()
    end = time.monotonic() + args.duration
    broadcasts = []
    while time.monotonic() < end:
        if broadcaster.due():
            msg = broadcaster.make(ParametersMsg())
            publisher.publish(msg)
            broadcasts.append((int(msg.version), float(msg.published_wall), time.time()))
        time.sleep(0.001)
    stop.set()
    thread.join()
    with open(args.out, "w") as stream:
        json.dump({"versions": versions, "broadcasts": broadcasts}, stream)
    time.sleep(1.0)  # the last broadcast's bytes leave before the node goes


def probe_actor(args) -> None:
    """An actor host's receive path (ParameterInbox, TimedParameterClient) and an actor stepping at 500 Hz."""
    import rospy
    from tf_node.core.parameters import ParameterStore, clone_model
    from tf_node.remote.actor_host import LagClock, ParameterInbox, TimedParameterClient
    from tf_node.remote.ros import BIG_BUFFER, ParametersMsg

    rospy.init_node("probe_actor", disable_signals=True)
    net = model(SIZES[args.size])
    store = ParameterStore(net)
    lag = LagClock(keep=100000)
    inbox = ParameterInbox(store, net, lag)
    client = TimedParameterClient(store, clone_model(net), lag=lag)
    rospy.Subscriber(PROBE_TOPIC, ParametersMsg, inbox.apply, queue_size=1, buff_size=BIG_BUFFER, tcp_nodelay=True)
    uses = []
    start = time.monotonic()
    while time.monotonic() - start < args.duration:
        if client.maybe_refresh():
            uses.append((client.version, time.time()))
        time.sleep(0.002)
    with open(args.out, "w") as stream:
        json.dump({"uses": uses, "lags_ms": list(lag.lags_ms), "received": inbox.received, "stale": inbox.stale,
                   "refused": inbox.refused}, stream)


def flood(args) -> None:
    """Experience batches of VDP rows as fast as this process can publish them, for ``duration`` s."""
    import rospy
    import torch
    from tf_node.remote.codec import RowLayout, pack_rows
    from tf_node.remote.ros import ExperienceMsg

    rospy.init_node("flood", disable_signals=True)
    layout = RowLayout.of(VDP_FIELDS)
    publisher = rospy.Publisher(args.topic, ExperienceMsg, queue_size=1000, tcp_nodelay=True)
    deadline = time.monotonic() + 60
    while publisher.get_num_connections() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    rows = [(torch.rand(2), torch.rand(2)) for _ in range(args.rows)]
    msg = pack_rows(layout, rows, ExperienceMsg(host="flood", run_id="", parameter_version=0))
    sent, end = 0, time.monotonic() + args.duration
    while time.monotonic() < end:
        publisher.publish(msg)
        sent += args.rows
        if sent % (args.rows * 50) == 0:
            time.sleep(0.0005)  # let the queue's writer thread have the interpreter
    with open(args.out, "w") as stream:
        json.dump({"rows_sent": sent}, stream)
    time.sleep(2.0)


# -- the measurements ---------------------------------------------------------------------------------------------
def measure_lag(work: str, size: str, duration: float, rate: float, every: int, period: float) -> Dict[str, Any]:
    from tf_node.bench.netns import NetnsHosts

    with NetnsHosts(2, os.path.join(work, f"lag_{size}")) as hosts:
        master = hosts.popen(0, ["roscore", "-p", "11311"], "roscore.log")
        _wait_master(hosts, master)
        out_l, out_a = (os.path.join(hosts.work_dir, f"{who}.json") for who in ("learner", "actor"))
        me = [sys.executable, "-m", "tf_node.bench.distributed"]
        actor = hosts.popen(1, me + ["probe-actor", "--size", size, "--duration", str(duration + 8), "--out", out_a],
                            "actor.log")
        learner = hosts.popen(0, me + ["probe-learner", "--size", size, "--duration", str(duration),
                                       "--rate", str(rate), "--every", str(every), "--period", str(period),
                                       "--out", out_l], "learner.log")
        for process, name in ((learner, "learner"), (actor, "actor")):
            if process.wait(duration + 120) != 0:
                raise RuntimeError(f"lag probe {name} ({size}) failed: {hosts.work_dir}/{name}.log")
    with open(out_l) as stream:
        published = json.load(stream)
    with open(out_a) as stream:
        used = json.load(stream)
    versions = np.array(published["versions"])
    lags = np.array(used["lags_ms"])
    behind = [int(np.searchsorted(versions, wall, side="right")) - version for version, wall in used["uses"]]
    skip = max(1, len(lags) // 10)  # the first second: the subscriber connects, the latched copy arrives
    return {"size": size, "broadcasts": len(published["broadcasts"]), "first_uses": len(used["uses"]),
            "learner_versions_per_s": rate, "every_versions": every, "period_s": period,
            "lag_ms_median": float(np.median(lags[skip:])), "lag_ms_p95": float(np.percentile(lags[skip:], 95)),
            "lag_ms_max": float(np.max(lags[skip:])),
            "version_lag_median": float(np.median(behind[skip:])), "version_lag_max": int(np.max(behind[skip:])),
            "received": used["received"], "stale": used["stale"], "refused": used["refused"]}


def _wait_master(hosts, master, host: int = 0) -> None:
    import rosgraph
    uri = f"http://{hosts.addresses[host]}:11311"
    deadline = time.monotonic() + 60
    while not rosgraph.is_master_online(uri):
        if master.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"roscore in {hosts.names[host]} did not come up")
        time.sleep(0.2)


def node_configs(work: str, vdp_data: str, overrides: Optional[Dict[str, Any]] = None) -> Dict[str, str]:
    learner = {"evaluation": {"dataset": os.path.join(vdp_data, "test.npz"),
                              "log_csv": os.path.join(work, "online_eval.csv")},
               "checkpoint_path": os.path.join(work, "online.pt")}
    learner.update(overrides or {})
    return {"learner": write_node_config(package_path("config", "remote_learner.yaml"), learner,
                                         os.path.join(work, "learner.yaml")),
            "actor": write_node_config(package_path("config", "remote_actor.yaml"), {},
                                       os.path.join(work, "actor.yaml"))}


def measure_ingest(work: str, vdp_data: str, duration: float) -> Dict[str, Any]:
    from tf_node.bench.cluster import Cluster

    folder = os.path.join(work, "ingest")
    configs = node_configs(folder, vdp_data, {"learners": {"updates_per_sample": 0.0}})
    with Cluster(folder, 1) as cluster:
        cluster.watch("/tf_node/remote_stats")
        cluster.start_learner(configs["learner"])
        cluster.wait_for(lambda: cluster.stats("/tf_node/remote_stats"), 120, "the learner host")
        out = os.path.join(cluster.hosts.work_dir, "flood.json")
        flooder = cluster.hosts.popen(1, [sys.executable, "-m", "tf_node.bench.distributed", "flood", "--duration",
                                          str(duration), "--rows", str(BATCH_ROWS), "--out", out], "flood.log")
        samples = []
        start = time.monotonic()
        while flooder.poll() is None and time.monotonic() - start < duration + 60:
            stats = cluster.stats("/tf_node/remote_stats", time.monotonic() - 0.6)
            if stats is not None:
                samples.append((time.monotonic(), dict(zip(stats.senders, stats.rows_received)).get("flood", 0)))
            time.sleep(0.5)
        with open(out) as stream:
            sent = json.load(stream)["rows_sent"]
        status = cluster.status()
    times, rows = np.array([t for t, _ in samples]), np.array([r for _, r in samples])
    moving = np.nonzero(np.diff(rows) > 0)[0]
    if len(moving) < 2:
        raise RuntimeError(f"ingest: the flood did not reach the learner host ({folder})")
    first, last = moving[0], moving[-1] + 1
    rate = (rows[last] - rows[first]) / (times[last] - times[first])
    return {"rows_per_batch": BATCH_ROWS, "rows_sent": int(sent), "rows_accepted": int(rows[-1]),
            "accepted_rows_per_s": float(rate), "learner_updates_beside": int(status.learner_updates) if status else 0,
            "replay_inserted": int(status.replay_inserted) if status else 0}


def measure_scaling(work: str, vdp_data: str, hosts_count: int, window: float) -> Dict[str, Any]:
    from tf_node.bench.cluster import Cluster

    folder = os.path.join(work, f"scaling_{hosts_count}")
    # As fast as the learner can (no updates_per_sample): how many updates a learner host makes beside k hosts.
    configs = node_configs(folder, vdp_data, {"learners": {"updates_per_sample": 0.0}})
    with Cluster(folder, hosts_count) as cluster:
        cluster.watch("/tf_node/remote_stats")
        cluster.start_learner(configs["learner"])
        for host in range(1, hosts_count + 1):
            cluster.start_actor_host(host, configs["actor"], seed=host)

        def everyone_acts():
            statuses = [cluster.status(f"/host{h}/tf_node") for h in range(1, hosts_count + 1)]
            learner = cluster.status()
            return (learner is not None and learner.learner_updates > 0
                    and all(s is not None and s.actor_steps > 200 for s in statuses))
        cluster.wait_for(everyone_acts, 240, f"{hosts_count} actor hosts acting")

        def snapshot():
            return (time.monotonic(), cluster.status(),
                    [cluster.status(f"/host{h}/tf_node") for h in range(1, hosts_count + 1)],
                    cluster.stats("/tf_node/remote_stats"))
        t0, learner0, actors0, ingest0 = snapshot()
        time.sleep(window)
        t1, learner1, actors1, ingest1 = snapshot()
        lags = [cluster.stats(f"/host{h}/tf_node/remote_stats") for h in range(1, hosts_count + 1)]
    elapsed = t1 - t0
    steps = [(b.actor_steps - a.actor_steps) / elapsed for a, b in zip(actors0, actors1)]
    rows0, rows1 = (dict(zip(s.senders, s.rows_received)) for s in (ingest0, ingest1))
    rows = [(rows1.get(f"host{h}", 0) - rows0.get(f"host{h}", 0)) / elapsed for h in range(1, hosts_count + 1)]
    return {"actor_hosts": hosts_count, "window_s": elapsed,
            "actor_steps_per_s_per_host": steps, "actor_steps_per_s_total": float(sum(steps)),
            "experience_rows_per_s_per_host": rows,
            "learner_updates_per_s": (learner1.learner_updates - learner0.learner_updates) / elapsed,
            "lag_ms_median_per_host": [s.lag_ms_median if s else None for s in lags],
            "dropped": list(ingest1.dropped)}


def measured(work: str, vdp_data: str, what: str, hosts: int, seconds: float) -> Dict[str, Any]:
    """:func:`measure_ingest` or :func:`measure_scaling` in a child process: rospy allows one init_node per
    process, and each measurement joins a new master."""
    import subprocess
    result = os.path.join(work, f"{what}_{hosts}.json")
    subprocess.run([sys.executable, "-m", "tf_node.bench.distributed", "measure", what, "--work", work,
                    "--vdp-data", vdp_data, "--hosts", str(hosts), "--seconds", str(seconds), "--result", result],
                   check=True, timeout=900)
    with open(result) as stream:
        return json.load(stream)


def one_host_reference(vdp_work_dir: str) -> Optional[Dict[str, Any]]:
    """The VDP study's one-host online trials: each one's last evaluation and the mean over :data:`WINDOW`."""
    import glob
    files = sorted(glob.glob(os.path.join(vdp_work_dir, "online", "trial_*", "online_eval.csv")))
    if not files:
        return None
    finals, windows = [], []
    for path in files:
        rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        inside = rows[(rows[:, 0] >= WINDOW[0]) & (rows[:, 0] <= WINDOW[1])]
        finals.append(float(rows[-1, 2]))
        windows.append(float(inside[:, 2].mean()))
    return {"source": "make vdp's online trials (config/vdp_full.yaml: 6 trials, 5,000 updates each)",
            "trials": len(files), "window_updates": list(WINDOW),
            "final_test_mse_per_trial": finals, "window_mean_test_mse_per_trial": windows,
            "window_mean_min": min(windows), "window_mean_max": max(windows),
            "window_mean_mean": float(np.mean(windows)), "window_mean_std": float(np.std(windows, ddof=1))}


def paper(sizes_: Dict[str, Any], ingest: Dict[str, Any], lag: List[Dict[str, Any]], hosts: int = 100) -> Dict[str, Any]:
    """What 100 actor hosts at 50 Hz would ask of the learner host, from this run's sizes and rates."""
    rows_per_s = hosts * ACTOR_HZ
    row_bytes = sizes_["experience"]["bytes_per_row"]
    big = sizes_["parameters"]["20x500"]["bytes_per_broadcast"]
    broadcasts_per_s = 1.0 / 0.1  # the default T = 0.1 s
    return {"actor_hosts": hosts, "actor_hz": ACTOR_HZ,
            "ingest_rows_per_s": rows_per_s, "ingest_bytes_per_s": rows_per_s * row_bytes,
            "ingest_share_of_measured_rate": rows_per_s / ingest["accepted_rows_per_s"],
            "broadcast_20x500_bytes": big,
            "broadcast_20x500_bytes_per_s_at_10_per_s": big * broadcasts_per_s * hosts,
            "broadcast_20x500_bytes_per_s_at_1_per_s": big * 1.0 * hosts,
            "note": "rospy sends a copy of each broadcast to every subscriber over its own TCP connection"}


def plot(summary: Dict[str, Any], path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    params = summary["sizes"]["parameters"]
    names = sorted(params, key=lambda n: params[n]["parameters"])
    counts = [params[n]["parameters"] for n in names]
    lag = {row["size"]: row for row in summary["lag"]}
    ax = axes[0]
    ax.loglog(counts, [params[n]["bytes_per_broadcast"] for n in names], "o-", label="bytes per broadcast")
    for n, c in zip(names, counts):
        ax.annotate(n, (c, params[n]["bytes_per_broadcast"]), textcoords="offset points", xytext=(4, -10))
    ax.axhline(summary["sizes"]["experience"]["bytes_per_s_per_actor_at_50_hz"], color="C2", ls="--",
               label="experience bytes/s per actor at 50 Hz (VDP rows)")
    ax.set_xlabel("model parameters")
    ax.set_ylabel("bytes")
    ax.legend(fontsize=8)
    ax.set_title("message sizes")
    ax = axes[1]
    have = [n for n in names if n in lag]
    ax.loglog([params[n]["parameters"] for n in have], [lag[n]["lag_ms_median"] for n in have], "o-", label="median")
    ax.loglog([params[n]["parameters"] for n in have], [lag[n]["lag_ms_p95"] for n in have], "s--", label="p95")
    ax.set_xlabel("model parameters")
    ax.set_ylabel("ms, broadcast -> first actor step on it")
    ax.set_title("parameter lag over veth")
    ax.legend(fontsize=8)
    ax = axes[2]
    scaling = summary["scaling"]
    k = [row["actor_hosts"] for row in scaling]
    ax.plot(k, [row["actor_steps_per_s_total"] for row in scaling], "o-", label="actor steps/s, all hosts")
    ax.plot(k, [np.mean(row["actor_steps_per_s_per_host"]) for row in scaling], "s--", label="actor steps/s per host")
    ax.plot(k, [row["learner_updates_per_s"] for row in scaling], "^-", label="learner updates/s")
    ax.set_xlabel("actor hosts (each a bullet Husky world), 2 cores in all")
    ax.set_xticks(k)
    ax.set_title("scaling on one 2-core machine")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command")
    for name in ("probe-learner", "probe-actor"):
        probe = sub.add_parser(name)
        probe.add_argument("--size", choices=list(SIZES), required=True)
        probe.add_argument("--duration", type=float, default=10.0)
        probe.add_argument("--rate", type=float, default=500.0)
        probe.add_argument("--every", type=int, default=10)
        probe.add_argument("--period", type=float, default=0.1)
        probe.add_argument("--out", required=True)
    measure = sub.add_parser("measure", help="one ingest or scaling measurement (its own rospy client)")
    measure.add_argument("what", choices=("ingest", "scaling"))
    measure.add_argument("--work", required=True)
    measure.add_argument("--vdp-data", required=True)
    measure.add_argument("--hosts", type=int, default=1)
    measure.add_argument("--seconds", type=float, default=10.0)
    measure.add_argument("--result", required=True)
    flooder = sub.add_parser("flood")
    flooder.add_argument("--duration", type=float, default=10.0)
    flooder.add_argument("--rows", type=int, default=BATCH_ROWS)
    flooder.add_argument("--topic", default="/tf_node_remote/experience")
    flooder.add_argument("--out", required=True)
    parser.add_argument("--out", default="results/distributed")
    parser.add_argument("--work", default="", help="scratch folder (default: $ROS_HOME/tf_node_distributed)")
    parser.add_argument("--vdp-work-dir", default="data/vdp/full", help="the VDP study's work_dir (make vdp)")
    parser.add_argument("--quick", action="store_true", help="short windows, two sizes, 1 and 2 hosts")
    args = parser.parse_args(argv)
    if args.command == "probe-learner":
        return probe_learner(args)
    if args.command == "probe-actor":
        return probe_actor(args)
    if args.command == "flood":
        return flood(args)
    if args.command == "measure":
        if args.what == "ingest":
            result = measure_ingest(args.work, args.vdp_data, args.seconds)
        else:
            result = measure_scaling(args.work, args.vdp_data, args.hosts, args.seconds)
        with open(args.result, "w") as stream:
            json.dump(result, stream)
        return None
    return run_all(args)


def run_all(args) -> None:
    from tf_node.bench import netns

    reason = netns.unavailable()
    if reason:
        sys.exit(f"make distributed: {reason}")
    work = args.work or os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "tf_node_distributed")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    from tf_node.studies.vdp import dataset
    vdp_data = os.path.join(work, "vdp_data")
    dataset.main(["--out", vdp_data])
    started = time.monotonic()
    summary: Dict[str, Any] = {"machine": f"{os.cpu_count()} cores", "targets": TARGETS}
    summary["sizes"] = sizes()
    lag_sizes = ["3x50", "20x500"] if args.quick else list(SIZES)
    summary["lag"] = []
    for size in lag_sizes:
        summary["lag"].append(measure_lag(work, size, 5.0 if args.quick else 12.0, rate=500.0, every=10, period=0.1))
        print(f"lag {size}: {summary['lag'][-1]}", flush=True)
    summary["ingest"] = measured(work, vdp_data, "ingest", 1, 5.0 if args.quick else 10.0)
    print(f"ingest: {summary['ingest']}", flush=True)
    summary["scaling"] = []
    for hosts in ([1, 2] if args.quick else [1, 2, 4]):
        summary["scaling"].append(measured(work, vdp_data, "scaling", hosts, 8.0 if args.quick else 20.0))
        print(f"scaling {hosts}: {summary['scaling'][-1]}", flush=True)
    reference = one_host_reference(os.path.abspath(args.vdp_work_dir))
    previous = os.path.join(args.out, "summary.json")
    if reference is None and os.path.isfile(previous):  # keep the recorded one when make vdp's data is absent
        with open(previous) as stream:
            reference = json.load(stream).get("one_host_reference")
    summary["one_host_reference"] = reference
    summary["paper"] = paper(summary["sizes"], summary["ingest"], summary["lag"])
    summary["seconds"] = time.monotonic() - started
    from tf_node.studies.vdp.evaluate import write_summary  # the project's one atomic JSON writer
    write_summary(os.path.join(args.out, "summary.json"), summary)
    plot(summary, os.path.join(args.out, "distributed.png"))
    print(f"make distributed: {summary['seconds']:.0f} s, {args.out}/summary.json and distributed.png")


if __name__ == "__main__":
    main()
