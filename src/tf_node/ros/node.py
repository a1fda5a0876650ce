"""tf_node's ROS face: parameters in, services and stats topics out, around a ROS-free :class:`System`.

Services (in the node's private namespace): ``start_learning``, ``stop_learning``,
``reload_transfer_functions`` (std_srvs/Trigger), ``save_checkpoint``, ``load_checkpoint``
(tf_node/Checkpoint), ``get_status`` (tf_node/GetStatus).
Topics: ``loss`` and ``test_loss`` (std_msgs/Float32), ``replay_size`` (std_msgs/UInt32),
``parameter_version`` (std_msgs/UInt64), ``status`` (tf_node/NodeStatus), ``learner_stats``
(tf_node/LearnerStats), ``actor_timing`` (tf_node/ActorTiming), ``tf_errors`` (tf_node/TFError, latched: one
message per flawed record; a fixed TF publishes nothing there, ``status``'s ``flawed`` is the current list); with an
RL rule also ``episodes`` (tf_node/Episode, one per finished episode), ``episode_starts`` (tf_node/EpisodeStart,
one per reset: a recording trains again through the same TFs), ``evaluation`` (tf_node/Evaluation, latched),
``episode_return`` and ``success_rate`` (std_msgs/Float32: the last evaluation's, for rqt_plot).
"""
from __future__ import annotations

import math
import os
import time
from typing import Any, Dict, Optional

import rospy
from std_msgs.msg import Float32, UInt32, UInt64
from std_srvs.srv import Trigger, TriggerResponse

from tf_node.config import ConfigError, NodeConfig, load_config
from tf_node.core.learner import TIMING_COLUMNS
from tf_node.core.process_exit import exit_process
from tf_node.core.timing import window_figures
from tf_node.msg import ActorTiming, Episode, EpisodeStart, Evaluation, LearnerStats, NodeStatus, TFError
from tf_node.ros import signals
from tf_node.ros.adapter import RosAdapter
from tf_node.srv import Checkpoint, CheckpointResponse, GetStatus, GetStatusResponse
from tf_node.system import System
from tf_node.transfer.errors import FlawedRecord


def _finite(value: float) -> float:
    return value if math.isfinite(value) else 0.0


class TfNode:
    def __init__(self, config: NodeConfig):
        self.config = config
        self.errors = rospy.Publisher("~tf_errors", TFError, queue_size=100, latch=True)
        adapter = RosAdapter(config.ros.queue_size, config.ros.tcp_nodelay, config.ros.synchronous_publish)
        self.system = System(config, adapter,
                             report=self.publish_error, log=rospy.loginfo, warn=rospy.logwarn)
        self.status_pub = rospy.Publisher("~status", NodeStatus, queue_size=1, latch=True)
        self.loss_pub = rospy.Publisher("~loss", Float32, queue_size=1)
        self.test_loss_pub = rospy.Publisher("~test_loss", Float32, queue_size=1)
        self.replay_pub = rospy.Publisher("~replay_size", UInt32, queue_size=1)
        self.version_pub = rospy.Publisher("~parameter_version", UInt64, queue_size=1)
        self.learner_pub = rospy.Publisher("~learner_stats", LearnerStats, queue_size=10)
        self.timing_pub = rospy.Publisher("~actor_timing", ActorTiming, queue_size=10)
        if self.system.algorithm.reinforcement:
            self.episode_pub = rospy.Publisher("~episodes", Episode, queue_size=100)
            self.evaluation_pub = rospy.Publisher("~evaluation", Evaluation, queue_size=10, latch=True)
            self.eval_return_pub = rospy.Publisher("~episode_return", Float32, queue_size=10, latch=True)
            self.eval_success_pub = rospy.Publisher("~success_rate", Float32, queue_size=10, latch=True)
            self.system.episode_sinks.append(self.publish_episode)
            self.system.evaluation_sinks.append(self.publish_evaluation)
            # Where each episode began, for a recording to be trained on again (tf_node.data.bags).
            self.episode_start_pub = rospy.Publisher("~episode_starts", EpisodeStart, queue_size=100)
            self.system.episode_start_sinks.append(self.publish_episode_start)
        self._last_evals = 0
        self._last_updates: Dict[int, int] = {}
        self._last_stats_time = time.monotonic()
        self._dead_learners_reported = set()
        self.remote_link = None
        self.stats_topics = [publisher.resolved_name for publisher in (
            self.errors, self.status_pub, self.loss_pub, self.test_loss_pub, self.replay_pub, self.version_pub,
            self.learner_pub, self.timing_pub)]
        if self.system.algorithm.reinforcement:
            self.stats_topics += [publisher.resolved_name for publisher in (
                self.episode_pub, self.episode_start_pub, self.evaluation_pub)]
        """tf_node's own topics, recorded beside the TFs' (``record:=true``)."""

    # -- errors --------------------------------------------------------------------------------------------
    def publish_error(self, record: FlawedRecord) -> None:
        (rospy.logwarn if record.severity == "warning" else rospy.logerr)(f"transfer functions: {record}")
        msg = TFError(file=record.file, function=record.function, line=record.line, offset=record.offset,
                      kind=record.kind, severity=record.severity, message=record.message)
        msg.header.stamp = rospy.Time.now()
        self.errors.publish(msg)

    # -- episodes (RL) -----------------------------------------------------------------------------------
    def publish_episode(self, record) -> None:
        msg = Episode(actor=record.actor, evaluation=record.evaluation, steps=record.steps,
                      episode_return=record.episode_return, success=record.success, terminal=record.terminal,
                      env_steps=self.system.schedule.env_steps)
        msg.header.stamp = rospy.Time.now()
        self.episode_pub.publish(msg)

    def publish_episode_start(self, record) -> None:
        msg = EpisodeStart(actor=record.actor, number=record.number, evaluation=record.evaluation,
                           eval_index=record.eval_index, attempts=record.attempts)
        if record.stamp is not None:  # to the nearest ns (from_sec truncates: 6.3 s would be 6.299999998 s)
            secs = int(record.stamp)
            msg.header.stamp = rospy.Time(secs, int(round((record.stamp - secs) * 1e9)))
        self.episode_start_pub.publish(msg)

    def publish_evaluation(self, result) -> None:
        msg = Evaluation(env_steps=result.env_steps, learner_updates=result.learner_updates,
                         episodes=result.episodes, success_rate=result.success_rate,
                         mean_return=result.mean_return, std_return=result.std_return, mean_steps=result.mean_steps)
        msg.header.stamp = rospy.Time.now()
        self.evaluation_pub.publish(msg)
        self.eval_return_pub.publish(Float32(result.mean_return))
        self.eval_success_pub.publish(Float32(result.success_rate))

    # -- services ------------------------------------------------------------------------------------------
    def _trigger(self, action, done: str):
        def handle(_request):
            try:
                result = action()
            except Exception as error:  # noqa: BLE001 - reported to the caller, the node keeps running
                return TriggerResponse(success=False, message=f"{type(error).__name__}: {error}")
            return TriggerResponse(success=True, message=done if result is None else result)
        return handle

    def _reload(self) -> str:
        records = self.system.reload_transfer_functions()
        if records:
            return "reloaded with errors (the previous versions keep running): " + "; ".join(map(str, records))
        return "reloaded: " + ", ".join(self.system.transfer.loaded())

    def _checkpoint(self, operation):
        def handle(request):
            try:
                if operation == "save":
                    path = self.system.save(request.path)
                    version = self.system.saved_version
                    message = f"saved {path}"
                else:
                    path = os.path.abspath(request.path or self.config.resolve(self.config.checkpoint_path))
                    version = self.system.load(path)
                    self.system.checkpoints_loaded += 1
                    message = f"loaded {path}"
            except Exception as error:  # noqa: BLE001
                rospy.logerr(f"{operation}_checkpoint: {type(error).__name__}: {error}")
                return CheckpointResponse(success=False, message=f"{type(error).__name__}: {error}",
                                          path=request.path, parameter_version=self.system.store.version)
            return CheckpointResponse(success=True, message=message, path=path, parameter_version=version)
        return handle

    def advertise_services(self) -> None:
        rospy.Service("~start_learning", Trigger,
                      self._trigger(lambda: self.system.set_learning(True), "learning started"))
        rospy.Service("~stop_learning", Trigger,
                      self._trigger(lambda: self.system.set_learning(False), "learning stopped"))
        rospy.Service("~reload_transfer_functions", Trigger, self._trigger(self._reload, ""))
        rospy.Service("~save_checkpoint", Checkpoint, self._checkpoint("save"))
        rospy.Service("~load_checkpoint", Checkpoint, self._checkpoint("load"))
        rospy.Service("~get_status", GetStatus, lambda _request: GetStatusResponse(self.status_message()))

    # -- stats -----------------------------------------------------------------------------------------------
    def status_message(self) -> NodeStatus:
        status = self.system.status()
        replay = status["replay"] or {}
        episodes = status["episodes"] or {}
        msg = NodeStatus(phase=status["phase"], learning=status["learning"],
                         parameter_version=status["parameter_version"], actors=status["actors"],
                         learners=status["learners"], actor_steps=status["actor_steps"],
                         learner_updates=status["learner_updates"], loss_ema=_finite(status["loss_ema"]),
                         replay_size=replay.get("size", 0), replay_capacity=replay.get("capacity", 0),
                         replay_inserted=replay.get("inserted", 0), replay_dropped=replay.get("dropped", 0),
                         samples_rejected=status["samples_rejected"],
                         rejected_reasons=[f"{k}: {v}" for k, v in sorted(status["rejected_reasons"].items())],
                         transfer_functions=status["transfer_functions"], flawed=status["flawed"],
                         learner_restarts=status["learner_restarts"], learners_stopped=status["learners_given_up"],
                         checkpoints_written=status["checkpoints"].get("written", 0),
                         checkpoints_failed=status["checkpoints"].get("failed", 0),
                         checkpoints_loaded=status["checkpoints"]["loaded"],
                         checkpoint_last=status["checkpoints"].get("last_path", ""),
                         checkpoint_loaded=status["checkpoints"]["loaded_path"],
                         learner_pids=status["learner_pids"],
                         checkpoints_skipped=status["checkpoints"]["skipped"],
                         actor_waits=episodes.get("actor_waits", 0),
                         actor_wait_timeouts=episodes.get("actor_wait_timeouts", 0),
                         actor_wait_s=episodes.get("actor_wait_s", 0.0))
        msg.header.stamp = rospy.Time.now()
        return msg

    def publish_stats(self) -> None:
        now = time.monotonic()
        elapsed = max(1e-6, now - self._last_stats_time)
        self._last_stats_time = now
        status = self.status_message()
        self.status_pub.publish(status)
        self.replay_pub.publish(UInt32(status.replay_size))
        # A dead learner is restarted by the pool (which logs it); one left stopped is an error, said once.
        stopped = list(self.system.learners.given_up)
        if not self.config.learners.max_restarts:  # unsupervised: a dead learner stays dead
            stopped += [i for i, alive in enumerate(self.system.learners.alive()) if not alive]
        for i in stopped:
            if i not in self._dead_learners_reported:
                self._dead_learners_reported.add(i)
                rospy.logerr(f"tf_node: learner {i} keeps dying and is left stopped; the actors keep acting on "
                             f"the last parameters")
        self.version_pub.publish(UInt64(status.parameter_version))
        stamp = rospy.Time.now()
        learners = self.system.learner_stats()
        for stats in learners:
            previous = self._last_updates.get(stats["learner"], 0)
            self._last_updates[stats["learner"]] = stats["updates"]
            msg = LearnerStats(learner=stats["learner"], updates=stats["updates"], loss=_finite(stats["loss"]),
                               loss_ema=_finite(stats["loss_ema"]), updates_per_s=(stats["updates"] - previous) / elapsed,
                               parameter_version=stats["parameter_version"],
                               skipped_updates=stats["skipped_updates"],
                               **{name: stats[name] for name in TIMING_COLUMNS})
            msg.header.stamp = stamp
            self.learner_pub.publish(msg)
        if learners and learners[0]["updates"]:
            self.loss_pub.publish(Float32(learners[0]["loss_ema"]))
        if learners and learners[0]["evaluations"] > self._last_evals:
            self._last_evals = learners[0]["evaluations"]
            self.test_loss_pub.publish(Float32(learners[0]["test_loss"]))
        if self.remote_link is not None:
            self.remote_link.publish_stats()
        for actor in self.system.actors:
            rows = actor.timing.window()
            if not len(rows):
                continue
            figures = window_figures(rows)
            msg = ActorTiming(actor=actor.index, steps=actor.timing.steps, window_steps=len(rows),
                              rate_hz=len(rows) / elapsed, loop_ms_median=figures["loop_median"],
                              loop_ms_p99=figures["loop_p99"], loop_ms_max=figures["loop_max"],
                              receive_ms_median=figures["receive_median"],
                              compute_ms_median=figures["compute_median"],
                              publish_ms_median=figures["publish_median"],
                              save_ms_median=figures["save_median"],
                              others_ms_median=figures["others_median"])
            msg.header.stamp = stamp
            self.timing_pub.publish(msg)

    def publish_io_topics(self) -> None:
        """``~io_topics``: what the TFs read and write and tf_node's stats topics, for ``tf_node_record``
        (set before the services appear, so a recorder that waited for ``~get_status`` reads this run's)."""
        read, written = self.system.transfer.topics()
        rospy.set_param("~io_topics", {"read": read, "written": written, "stats": self.stats_topics})

    # -- main thread ----------------------------------------------------------------------------------------
    def run(self, stop: Optional[signals.StopRequest] = None) -> int:
        """Thesis figure 4: build, offline stage, start actors and learners, serve until shutdown or until ``stop``
        is requested (SIGINT, SIGTERM). Returns the exit status: 0, or 2 for a data set that cannot be trained on.
        A signal before the serving loop (the offline stage, the learners' start) stops the node there."""
        stop = stop or signals.StopRequest()
        try:
            return self._run(stop)
        except KeyboardInterrupt:
            rospy.loginfo(f"tf_node: stopped ({stop.reason or 'SIGINT'}) during the {self.system.phase} stage")
            if self.remote_link is not None:
                self.remote_link.close()
            self.system.shutdown()
            return 0

    def _run(self, stop: signals.StopRequest) -> int:
        self.status_pub.publish(self.status_message())
        if self.config.offline.enabled:
            self.system.phase = "offline"
            self.status_pub.publish(self.status_message())
            try:
                self.system.run_offline(lambda update, train, test: rospy.loginfo(
                    f"offline: update {update}, train loss {train:.5f}, test loss {test:.5f}"))
            except (FileNotFoundError, ValueError) as error:  # DatasetError is a ValueError
                rospy.logfatal(f"tf_node: offline stage: {error}")
                return 2
            if self.config.offline.exit_when_done:
                path = self.system.save_offline()
                rospy.loginfo(f"tf_node: offline.exit_when_done: checkpoint {path} written; exiting")
                return 0
        try:
            self.system.start()
        except (FileNotFoundError, ValueError) as error:  # evaluation.dataset
            rospy.logfatal(f"tf_node: {error}")
            self.system.shutdown()
            return 2
        if self.config.remote.role != "local":  # actors or learners on other hosts (tf_node.remote)
            from tf_node.remote.ros import link
            self.remote_link = link(self.system, self.config)
        self.publish_io_topics()
        self.advertise_services()
        poll_period = min(0.05, self.config.transfer.watch_period_s)
        stats_period = 1.0 / self.config.stats_rate_hz if self.config.stats_rate_hz > 0 else float("inf")
        next_stats = time.monotonic()
        stop.polled()  # a signal from here on ends the loop below, and the finally runs
        try:
            while stop.running():
                self.system.poll()
                reason = self.system.finished()
                if reason:
                    path = self.system.save()
                    rospy.loginfo(f"tf_node: done ({reason}); checkpoint {path}")
                    self.publish_stats()
                    # Not rospy.signal_shutdown here: before the finally has stopped the actors, it closed the
                    # service connection of a reset in flight ("returned no response", a TF error). main() does.
                    break
                if time.monotonic() >= next_stats:
                    next_stats += stats_period
                    self.publish_stats()
                done = self.system.batch_done()
                if done:
                    self.system.set_learning(False)
                    path = self.system.save()
                    self.publish_stats()
                    rospy.loginfo(f"tf_node: {done}: checkpoint {path} written (version "
                                  f"{self.system.saved_version}); exiting")
                    break
                time.sleep(poll_period)  # wall time: the commands must be served even while /clock is paused
            if stop.requested:
                rospy.loginfo(f"tf_node: stopping ({stop.reason})")
        finally:
            if self.config.timing_log:
                self.system.write_timing_log(self.config.resolve(self.config.timing_log))
                rospy.loginfo(f"actor timings written to {self.config.resolve(self.config.timing_log)}")
            if self.remote_link is not None:
                self.remote_link.close()
            self.system.shutdown()
        return 0


def main(argv=None) -> None:
    # The main thread publishes the stats: rospy's own SIGINT handler would shut rospy down inside such a publish
    # and hang there, past the timing log and the learners' stop (tf_node.ros.signals).
    stop = signals.init_node("tf_node")
    params: Dict[str, Any] = rospy.get_param("~", {})
    config_file = params.pop("config_file", "")
    # What an earlier run of this node wrote there (publish_io_topics): a restarted node under the same master
    # would read it back as an unknown config key.
    params.pop("io_topics", None)
    try:
        config = load_config(params, config_dir=os.path.dirname(os.path.abspath(config_file)) if config_file else "",
                             make_data_log=rospy.loginfo, warn=rospy.logwarn)
        node = TfNode(config)
    except (ConfigError, FileNotFoundError, ValueError) as error:
        rospy.logfatal(f"tf_node: bad configuration: {error}")
        exit_process(2)
    status = node.run(stop)
    rospy.signal_shutdown("tf_node done")
    # Not sys.exit: a subscriber or service thread of rospy's still in a torch call at the interpreter's teardown
    # aborts the process (tf_node.core.process_exit), after the checkpoint is written and with exit code -6.
    exit_process(status)
