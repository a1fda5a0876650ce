"""The rospy face of :mod:`tf_node.remote`: the topics between actor hosts and the learner host.

* an actor host (:class:`ActorHostLink`) publishes its experience batches (tf_node/Experience, a queued
  publisher: the actor's thread never waits on a socket), takes
  parameter versions from the latched ``remote.parameters_topic`` and the learner's ``~parameter_version``,
  and publishes ``~remote_stats`` (tf_node/RemoteStats: version lag, publish-to-use lag, rows sent, held and
  dropped, the link's state and the age of what was last heard); with an RL rule it also takes the learner
  host's pace (tf_node/LearnerProgress) for its rate limiter and warm-up. Experience leaves only while the
  learner host's subscriber is connected and the publisher's queue has room; the outbox holds it meanwhile;
* the learner host (:class:`LearnerHostLink`) takes experience into its replay memory, broadcasts parameter
  versions from a thread that watches the version counter, sends its pace (tf_node/LearnerProgress) every
  ``remote.progress_period_s`` from the same thread, and publishes ``~remote_stats`` (rows by host, drops by
  host and reason, ingest rate).

Both use ``rospy.numpy_msg``: the float32[] fields travel as numpy buffers, not lists of Python floats.
"""
from __future__ import annotations

import os
import threading
import time
import uuid
from typing import Any, List

import rospy
from rospy.numpy_msg import numpy_msg
from std_msgs.msg import String, UInt64

from tf_node.msg import Experience, LearnerProgress, Parameters, RemoteStats
from tf_node.remote.actor_host import host_name
from tf_node.remote.codec import ParametersRefused, pack_rows
from tf_node.remote.learner_host import Broadcaster, ExperienceIngest, Progress

ExperienceMsg = numpy_msg(Experience)
ParametersMsg = numpy_msg(Parameters)
BIG_BUFFER = 1 << 26
"""rospy's receive buffer for parameter messages: a 20 x 500 model is 19 MB (the default is 64 KB)."""
RUN_WAIT_S = 10.0
"""A learner group's other members: how long experience that comes before rank 0's run id waits for it."""


def link(system, config) -> Any:
    """The link for ``remote.role`` (None for ``local``)."""
    role = config.remote.role
    if role == "actor":
        return ActorHostLink(system, config)
    if role == "learner":
        return LearnerHostLink(system, config)
    return None


class ActorHostLink:
    def __init__(self, system, config):
        remote = config.remote
        self.remote_host = system.remote
        self.host = self.remote_host.host
        self.outbox = self.remote_host.outbox
        self.inbox = self.remote_host.inbox
        self._seq = 0
        self.experience_pub = rospy.Publisher(remote.experience_topic, ExperienceMsg, queue_size=remote.queue_size,
                                              tcp_nodelay=True)
        self.stats_pub = rospy.Publisher("~remote_stats", RemoteStats, queue_size=10)
        self.parameters_sub = rospy.Subscriber(remote.parameters_topic, ParametersMsg, self._on_parameters,
                                               queue_size=1, buff_size=BIG_BUFFER, tcp_nodelay=True)
        self.version_sub = rospy.Subscriber(remote.version_topic, UInt64, self._on_version, queue_size=1)
        self.progress_sub = None
        if system.algorithm.reinforcement:  # the rate limiter's and the warm-up's view of the learner host
            self.progress_sub = rospy.Subscriber(remote.progress_topic, LearnerProgress, self._on_progress,
                                                 queue_size=1, tcp_nodelay=True)
        # Rows leave only while the learner host's subscriber is connected (rospy sends a message to the
        # subscribers of that moment: published before the learner host listens, rows were lost uncounted), and
        # only as many batches as the publisher's queue has free places (a full one drops its oldest, uncounted).
        # Meanwhile the outbox holds them, bounded, counting what it cannot keep.
        self.queue_size = remote.queue_size
        self.outbox.listening = self._listening
        self.outbox.hold_while_unheard = not system.algorithm.reinforcement
        self.outbox.room = self._room
        self.outbox.warn = rospy.logwarn
        self.outbox.send = self._send
        # Rows of a slow world leave after batch_period_s even when no new row arrives to trigger it.
        self._timer = rospy.Timer(rospy.Duration(remote.batch_period_s), lambda _event: self.outbox.flush(False))
        rospy.loginfo(f"tf_node.remote: actor host {self.host}: experience to {remote.experience_topic}, "
                      f"parameters from {remote.parameters_topic}")

    def _send(self, rows: List[Any], run_id: str, version: int) -> None:
        msg = ExperienceMsg(host=self.host, run_id=run_id, parameter_version=version)
        pack_rows(self.outbox.layout, rows, msg)
        msg.header.stamp = rospy.Time.from_sec(time.time())
        self.experience_pub.publish(msg)

    def _listening(self) -> bool:
        try:
            return self.experience_pub.get_num_connections() > 0
        except AttributeError:  # unregistered at shutdown
            return False

    def _room(self) -> int:
        """Batches the experience publisher takes now without dropping one: its queue size less what the fullest
        connection's queue holds (rospy's QueuedConnection keeps them in ``_queue``; without one, all of it)."""
        try:
            connections = list(self.experience_pub.impl.connections)
        except AttributeError:  # unregistered at shutdown
            return 0
        if not connections:
            return 0
        return self.queue_size - max(len(getattr(c, "_queue", ())) for c in connections)

    def _on_progress(self, msg) -> None:
        self.remote_host.link.heard()
        self.remote_host.pace.report(msg)

    def _on_parameters(self, msg) -> None:
        try:
            if self.inbox.apply(msg):
                rospy.logdebug(f"tf_node.remote: parameters version {msg.version} of run {msg.run_id}")
        except ParametersRefused as error:
            if self.inbox.refused == 1 or self.inbox.refused % 100 == 0:  # a broadcast every 0.1 s: no flood
                rospy.logerr(f"tf_node.remote: parameters refused ({self.inbox.refused} so far), the actors keep "
                             f"version {self.inbox.store.version}: {error}")

    def _on_version(self, msg) -> None:
        self.inbox.heard_version(msg.data)

    def publish_stats(self) -> None:
        stats = self.remote_host.stats()
        msg = RemoteStats(host=stats["host"], role="actor", run_id=stats["run_id"], parameter_version=stats["parameter_version"],
                          learner_version=stats["learner_version"], version_lag=stats["version_lag"],
                          lag_ms_median=stats["lag_ms_median"], lag_ms_last=stats["lag_ms_last"],
                          rows_sent=stats["rows_sent"], batches_sent=stats["batches_sent"],
                          parameters_received=stats["parameters_received"],
                          parameters_refused=stats["parameters_refused"], last_refusal=stats["last_refusal"],
                          learner_updates=stats["learner_updates"], learner_inserted=stats["learner_inserted"],
                          update_lag=stats["update_lag"], rate_waits=stats["rate_waits"],
                          rate_timeouts=stats["rate_timeouts"], link=stats["link"],
                          link_stale_s=stats["link_stale_s"], link_down_s=stats["link_down_s"],
                          learner_heard_age_s=stats["learner_heard_age_s"],
                          parameters_age_s=stats["parameters_age_s"], rows_held=stats["rows_held"],
                          rows_dropped=stats["rows_dropped"],
                          dropped=[f"{reason}: {count}" for reason, count in stats["dropped"].items()])
        msg.header.stamp = rospy.Time.from_sec(time.time())
        self.stats_pub.publish(msg)

    def close(self) -> None:
        self._timer.shutdown()
        self.outbox.flush(True)
        if self.outbox.held:  # said, not lost unsaid: no learner host listened, or the link took no more
            rospy.logwarn(f"tf_node.remote: {self.outbox.held} rows held at shutdown were not sent (no learner "
                          f"host listening, or the link full); {self.outbox.rows_sent} sent, "
                          f"{self.outbox.rows_dropped} dropped before")


class LearnerHostLink:
    def __init__(self, system, config):
        remote = config.remote
        self.system = system
        self.host = host_name(remote)
        # A new id per start: versions count from the checkpoint (or 0) again, so an actor host can tell a
        # restarted learner's version 3 from the old run's version 3.
        self.run_id = f"{self.host}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        group = config.learners.group
        # One parameter version is published: by this host, or in a learner group by rank 0 alone (the members'
        # networks are equal after every averaged step). The others take rank 0's run id for the version check.
        self.leader = group.world_size == 1 or group.rank == 0
        self.ingest = ExperienceIngest(system.replay, system.store, self.run_id if self.leader else "",
                                       warn=rospy.logwarn,
                                       version_slack=0 if self.leader else 2 * max(1, config.learners.publish_every),
                                       run_wait_s=0.0 if self.leader else RUN_WAIT_S)
        self.broadcaster = Broadcaster(remote, system.store, system.model, self.run_id)
        # Every member of a learner group sends its own pace: its replay is its own actor hosts' shard.
        self.progress = Progress(remote, system.replay, system.store, self.ingest,
                                 lambda: sum(s["updates"] for s in system.learner_stats()),
                                 lambda: system.learners.learning, config.learners.updates_per_sample)
        self.progress_pub = (rospy.Publisher(remote.progress_topic, LearnerProgress, queue_size=1, tcp_nodelay=True)
                             if system.algorithm.reinforcement else None)
        self.poll_period_s = remote.poll_period_s
        if self.leader:
            self.parameters_pub = rospy.Publisher(remote.parameters_topic, ParametersMsg, queue_size=1, latch=True,
                                                  tcp_nodelay=True)
            self.run_pub = rospy.Publisher(remote.run_topic, String, queue_size=1, latch=True)
            self.run_pub.publish(String(self.run_id))
        else:
            self.run_sub = rospy.Subscriber(remote.run_topic, String, self._on_run, queue_size=1)
        self.stats_pub = rospy.Publisher("~remote_stats", RemoteStats, queue_size=10)
        self.experience_sub = rospy.Subscriber(remote.experience_topic, ExperienceMsg, self.ingest.accept,
                                               queue_size=max(100, remote.queue_size), buff_size=BIG_BUFFER,
                                               tcp_nodelay=True)
        self._last_rows, self._last_time = 0, time.monotonic()
        self._stop = threading.Event()
        if self.leader or self.progress_pub is not None:
            self._thread = threading.Thread(target=self._broadcast_loop, name="tf_node-remote-broadcast",
                                            daemon=True)
            self._thread.start()
        rospy.loginfo(f"tf_node.remote: learner host {self.host}, run {self.run_id}: experience from "
                      f"{remote.experience_topic}, parameters on {remote.parameters_topic}")

    def _on_run(self, msg) -> None:
        if msg.data != self.ingest.run_id:
            rospy.loginfo(f"tf_node.remote: the learner group's run is {msg.data}")
            self.ingest.run_id = msg.data

    def _broadcast_loop(self) -> None:
        # A shared-memory load of the version counter every poll_period_s: the learners run in other
        # processes and cannot call rospy, so this thread publishes for them.
        while not self._stop.is_set() and not rospy.is_shutdown():
            if self.leader and self.broadcaster.due():
                msg = self.broadcaster.make(ParametersMsg())
                msg.header.stamp = rospy.Time.from_sec(msg.published_wall)
                self.parameters_pub.publish(msg)
            if self.progress_pub is not None and self.progress.due():
                progress = self.progress.make(LearnerProgress())
                progress.header.stamp = rospy.Time.from_sec(time.time())
                self.progress_pub.publish(progress)
            self._stop.wait(self.poll_period_s)

    def publish_stats(self) -> None:
        totals = self.ingest.totals()
        now = time.monotonic()
        rows = sum(totals["rows"].values())
        rate = (rows - self._last_rows) / max(1e-6, now - self._last_time)
        self._last_rows, self._last_time = rows, now
        senders = sorted(totals["rows"])
        msg = RemoteStats(host=self.host, role="learner", run_id=self.ingest.run_id, parameter_version=self.system.store.version,
                          senders=senders, rows_received=[totals["rows"][h] for h in senders],
                          sender_versions=[totals["versions"].get(h, 0) for h in senders],
                          rows_dropped=totals["rows_dropped"],
                          dropped=[f"{key}: {count}" for key, count in totals["dropped"].items()],
                          ingest_rows_per_s=rate, broadcasts=self.broadcaster.broadcasts)
        msg.header.stamp = rospy.Time.from_sec(time.time())
        self.stats_pub.publish(msg)

    def close(self) -> None:
        self._stop.set()
        self.experience_sub.unregister()
