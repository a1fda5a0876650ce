"""One node's parts, composed from its config: where the model, the learning rule, the replay memory, the
parameter store, the learners, the actors and their transfer functions are built and wired (thesis figure 4's
main thread up to "running").

:class:`Composition` builds the model and the learning rule when it is made, runs the optional offline stage
(the trained parameters are what the actors start with) and, in :meth:`~Composition.start`, builds and starts
every other part in the order they need each other. It is not used alone: :class:`tf_node.system.System` is a
Composition with the commands of a running node (learning on/off, save/load, reload, status) and the
callbacks the parts are wired to here (``_on_reject``, ``_on_episode``, ``_on_evaluation``,
``_on_episode_start``, ``_report``, ``_on_checkpoint_written``, ``learner_updates``, ``load``,
``load_newest``), so that reading what a node is made of does not mean reading what it answers.
"""
from __future__ import annotations

import dataclasses
import os
import threading
from typing import Any, Callable, Dict, List, Optional

import torch

from tf_node.algorithms import build_algorithm, policy_model_config
from tf_node import config as config_module
from tf_node.config import NodeConfig, action_bounds
from tf_node.core.actor import Actor, RejectCounter
from tf_node.core.episodes import EpisodeRecord, EpisodeStartRecord, EpisodeStats, EvaluationResult
from tf_node.core.affinity import pin_to_cpus
from tf_node.core.checkpoints import AutoCheckpointer, WriterSpec
from tf_node.core.learner import UPDATES, dataset_tensors, load_dataset
from tf_node.core.offline import OfflineReport, OfflineTrainer, load_transitions, offline_rl, transition_columns
from tf_node.core.pairing import Pairer
from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model
from tf_node.core.replay import ReplayMemory
from tf_node.core.rl_actor import EpisodeLog, RateLimiter, RlActor, Schedule
from tf_node.core.runner import LearnerPool
from tf_node.core.socket_dir import ensure_short_socket_dir
from tf_node.core.timing import TimingLog
from tf_node.models import build_model, count_parameters
from tf_node.transfer.errors import FlawedRecord
from tf_node.transfer.manager import Adapter, TransferManager

DEFAULT_EXPLORATION = {"td3": 0.1, "ddpg": 0.1, "sac": 1.0}
"""Each actor's exploration scale when ``actors.exploration`` is empty (SB3's documented TD3 noise, 0.1)."""


def resolve_transfer_file(path: str, config: NodeConfig) -> str:
    """A TF file named in the config: absolute, relative to the config file, or in transfer_functions/."""
    candidates = config_module.transfer_file_candidates(path, config.config_dir)
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    from tf_node.config import ConfigError

    raise ConfigError(f"transfer.files: {path!r} not found (looked in {', '.join(candidates)})")


class Composition:
    """The parts of one node and the stages that build them; :class:`tf_node.system.System` adds what a
    running node is asked."""

    def __init__(self, config: NodeConfig, adapter: Adapter,
                 report: Callable[[FlawedRecord], None] = lambda record: None,
                 log: Callable[[str], None] = print, warn: Optional[Callable[[str], None]] = None):
        self.config = config
        self.adapter = adapter
        self._report_sink = report
        self.log = log
        self.warn = warn or log
        self.phase = "building"
        torch.set_num_threads(max(1, config.model.threads))
        self.transfer_files = [resolve_transfer_file(f, config) for f in config.transfer.files]
        self.model = build_model(policy_model_config(config), config.seed)
        self.algorithm = build_algorithm(config, self.model)
        """The learning rule, owning every network; ``self.model`` is its policy, what the actors run."""
        self.episode_stats = EpisodeStats()
        self.episode_sinks: List[Callable[[EpisodeRecord], None]] = []
        self.evaluation_sinks: List[Callable[[EvaluationResult], None]] = []
        self.episode_start_sinks: List[Callable[[EpisodeStartRecord], None]] = []
        """The ROS node's publishers of finished episodes, evaluations and episode starts (tf_node/Episode,
        tf_node/Evaluation, tf_node/EpisodeStart)."""
        self.rejects = RejectCounter()
        self._reject_seen: Dict[str, int] = {}
        self.offline_report: Optional[OfflineReport] = None
        self._last_watch = 0.0
        self._save_lock = threading.Lock()
        self.store: Optional[ParameterStore] = None
        self.saved_version = 0
        """Parameter version inside the last checkpoint written (learning goes on after the save)."""
        self.checkpointer: Optional[AutoCheckpointer] = None
        self.loaded_checkpoint = ""
        """The checkpoint loaded at start (``load_checkpoint``; with ``auto`` the newest valid one), or ""."""
        self.checkpoints_loaded = 0
        self.checkpoint_problems: List[str] = []
        """``load_checkpoint: auto``: the newer files that were skipped, each with why."""
        self.bag_reports: Dict[str, Any] = {}
        """Data-set key -> :class:`tf_node.data.bags.BagReport` of each bag data set read."""

    # -- the main thread's stages ---------------------------------------------------------------------
    def run_offline(self, progress: Optional[Callable[[int, float, float], None]] = None) -> Optional[OfflineReport]:
        """The offline stage, if enabled; the trained parameters are what the actors start with."""
        offline = self.config.offline
        if not offline.enabled:
            return None
        self.phase = "offline"
        if self.algorithm.reinforcement:
            return self._run_offline_rl(progress)
        train = self.dataset("offline.dataset", offline.dataset)
        if offline.test_dataset:
            test = self.dataset("offline.test_dataset", offline.test_dataset)
        else:
            count = len(train[1])
            order = torch.randperm(count, generator=torch.Generator().manual_seed(self.config.seed))
            cut = max(1, int(round(count * offline.test_fraction)))
            test = ([x[order[:cut]] for x in train[0]], train[1][order[:cut]])
            train = ([x[order[cut:]] for x in train[0]], train[1][order[cut:]])
        config = dataclasses.replace(offline, log_csv=self.config.resolve(offline.log_csv))
        trainer = OfflineTrainer(self.model, config, self.config.learners, train, test, self.config.seed,
                                 learners=max(1, self.config.learners.count))
        self.offline_report = trainer.run(progress)
        report = self.offline_report
        self.log(f"offline: {report.updates} updates, {report.epochs} epochs, {report.seconds:.1f} s, "
                 f"stopped by {report.stop_reason}, test loss {report.final_test_loss:.5f}")
        return report

    def _run_offline_rl(self, progress) -> OfflineReport:
        offline = self.config.offline
        from tf_node.data import bags
        fields = self.algorithm.replay_fields()
        if bags.is_bag_spec(offline.dataset, self.config.resolve):
            arrays, where = self._read_bags("offline.dataset", offline.dataset)
            columns = transition_columns(arrays, fields, where)
        else:
            columns = load_transitions(self.config.resolve(offline.dataset), fields)
        config = dataclasses.replace(offline, log_csv=self.config.resolve(offline.log_csv))
        self.offline_report = offline_rl(self.algorithm, columns, config, self.config.learners, self.config.seed,
                                         progress)
        report = self.offline_report
        self.log(f"offline ({self.algorithm.name}): {report.updates} updates on {len(columns[0])} transitions, "
                 f"{report.seconds:.1f} s, stopped by {report.stop_reason}")
        return report

    def dataset(self, key: str, value) -> tuple:
        """(input tensors, target) of a data-set key: an ``.npz``, or bags read through this node's TFs
        (:mod:`tf_node.data.bags`), checked against the model's shapes either way."""
        shapes, out = self.config.model.input_shapes, self.config.model.output_shape
        from tf_node.data import bags
        if bags.is_bag_spec(value, self.config.resolve):
            if self.algorithm.reinforcement:
                raise bags.DatasetError(f"{key}: a test set of (input, target) samples; {self.algorithm.name} "
                                        "reads bags into transitions for offline.dataset only")
            arrays, where = self._read_bags(key, value)
        else:
            where = self.config.resolve(value)
            arrays = load_dataset(where)
        return dataset_tensors(arrays, shapes, out, where)

    def _read_bags(self, key: str, value) -> tuple:
        """The arrays of a bag data set through this node's TFs (:mod:`tf_node.data.bags`) and where they came from."""
        from tf_node.data import bags
        settings = self.config.bags
        arrays, report = bags.load_bags(
            value, bags.Conversion.of(self.config, self.transfer_files), settings.reader, settings.cache,
            self.config.resolve(settings.cache_dir), self.adapter.resolve, self.config.resolve,
            settings.progress, key)
        self.bag_reports[key] = report
        self.log(f"{key}: {report.summary()}")
        for error in report.errors[:3]:
            self.warn(f"{key}: {error}")
        return arrays, f"{key} ({', '.join(report.bags)})"

    def start(self) -> None:
        """Start the replay memory, the learners, the transfer functions and the actors."""
        config = self.config
        pin_to_cpus(config.actors.cpus)  # before the learners spawn, which then pin themselves
        process = config.learners.mode == "process"
        # An actor host (remote.role: actor) has no replay memory or learners of its own to checkpoint.
        automatic = config.checkpoint_every_s > 0 and config.remote.role != "actor"
        context = torch.multiprocessing.get_context("spawn") if (process or automatic) else None
        if context is not None:
            # before the first learner, writer or forkserver (they inherit it): a learner's first tensor sent
            # needs a socket path that fits
            ensure_short_socket_dir()
        if automatic and not process:
            # The checkpoint writer is a process of its own: it reads the networks and the replay memory from
            # shared memory (in process mode they are shared for the learners anyway).
            self.algorithm.share_memory()
        self.store = ParameterStore(self.model, shared=process, mp_context=context)
        self.remote = None
        make_client = ParameterClient
        if config.remote.role == "actor":
            # An actor host (tf_node.remote): the actors store into an outbox that sends their rows to the
            # learner host, and refresh from a snapshot the learner host broadcasts. role local never gets here.
            from tf_node.remote.actor_host import ActorHost
            self.remote = ActorHost(config.remote, self.store, self.model, self.algorithm.replay_fields())
            self.replay = self.remote.outbox
            make_client = self.remote.client
        else:
            self.replay = ReplayMemory.with_fields(self.algorithm.replay_fields(), config.replay.capacity,
                                                   config.replay.min_size, shared=process or automatic,
                                                   mp_context=context)
        self.learners = LearnerPool(config.learners, self.algorithm, self.replay, self.store, config.seed,
                                    self._evaluation_spec(), config.model.threads, context,
                                    log=self.log, warn=self.warn)
        serial = config.learners.mode == "serial"
        self.actors: List[Actor] = []
        rl = self.algorithm.reinforcement
        if rl:
            episodes = config.episodes
            self.schedule = Schedule(episodes.eval_every_steps, episodes.eval_episodes, self.learner_updates)
            self.episode_log = EpisodeLog(config.resolve(episodes.log_csv), config.resolve(episodes.eval_csv),
                                          config.resolve(episodes.tensorboard_dir))
            low, high = action_bounds(config)
            random_phase = None
            if self.remote is not None:
                # An actor host: the learners, their count of transitions and their pace are on the learner
                # host, as last reported (tf_node/LearnerProgress); the ratio is the learner host's.
                from tf_node.remote.actor_host import RemoteRateLimiter
                pace = self.remote.pace
                self.rate_limiter = self.remote.rate_limiter = RemoteRateLimiter(
                    pace, config.learners.max_update_lag, config.learners.max_wait_s)
                random_phase = (lambda: pace.warming_up(config.episodes.random_steps))
            else:
                self.rate_limiter = RateLimiter(
                    self.replay, lambda: int(self.learners.stats[:, UPDATES].sum()), lambda: self.learners.learning,
                    config.learners.updates_per_sample, config.learners.max_update_lag, config.learners.max_wait_s)
            scales = config.actors.exploration or [DEFAULT_EXPLORATION[config.algorithm.name]] * len(
                config.actors.namespaces)
        for i, _ in enumerate(config.actors.namespaces):
            client = make_client(self.store, clone_model(self.model, config.model.device),
                                 config.actors.update_period_steps, config.actors.update_period_s)
            options = dict(timing=TimingLog(config.actors.timing_log_size, config.actors.timing_detail),
                           on_reject=self._on_reject, after_step=self.learners.step_serial if serial else None,
                           device=config.model.device, realtime_priority=config.actors.realtime_priority,
                           log=self.warn)
            functions = (lambda i=i: self.transfer.functions(i))
            if rl:
                random_steps = config.episodes.random_steps if config.episodes.random_steps >= 0 \
                    else config.replay.min_size
                self.actors.append(RlActor(
                    i, functions, client, self.replay, self.rejects, self.algorithm.selector(), low, high,
                    scales[i], config.seed, self.schedule, self.episode_stats, config.episodes.max_steps,
                    random_steps, self._on_episode, self._on_evaluation,
                    self.rate_limiter if not serial or self.remote is not None else None, self._on_episode_start,
                    random_phase=random_phase, **options))
            else:
                self.actors.append(Actor(i, functions, client, self.replay, self.rejects,
                                         Pairer(config.actors.pairing_slop_s, config.actors.pairing_window_s),
                                         **options))
        self.transfer = TransferManager(self.transfer_files, self.adapter, config.actors.namespaces,
                                        config.model.input_shapes, config.model.output_shape,
                                        config.transfer.params, self._report, reinforcement=rl)
        for i, actor in enumerate(self.actors):
            self.transfer.episodes[i] = getattr(actor, "episode", None)
        self.learners.start()
        if config.load_checkpoint == "auto":
            self.load_newest()
        elif config.load_checkpoint:
            self.load(config.resolve(config.load_checkpoint))
            self.loaded_checkpoint = config.resolve(config.load_checkpoint)
            self.checkpoints_loaded += 1
        if automatic:
            spec = WriterSpec(self.config.resolve(config.checkpoint_path), config.checkpoint_keep,
                              self.algorithm.name, dataclasses.asdict(config.model), self.algorithm.reinforcement,
                              list(config.actors.cpus))
            self.checkpointer = AutoCheckpointer(
                spec, config.checkpoint_every_s, self.algorithm, self.replay, context, self.learners.held,
                self.learners.get_packed_states,
                lambda: {"parameter_version": self.store.version, "actor_steps": self.actor_steps},
                self.log, self.warn, self._on_checkpoint_written, self._save_lock)
            self.checkpointer.start()
        if self.actors:  # a learner host for remote actors alone (remote.role: learner) has no TFs to wire
            self.transfer.start(self.actors)
        self.phase = "running"
        self.log(f"running: {config.algorithm.name}, {len(self.actors)} actor(s), "
                 f"{config.learners.count} {config.learners.mode} learner(s), "
                 f"{count_parameters(self.model)} parameters, TFs {', '.join(self.transfer.loaded()) or 'none'}")

    def _evaluation_spec(self) -> Optional[Dict[str, Any]]:
        evaluation = self.config.evaluation
        if not evaluation.dataset:
            return None
        inputs, target = self.dataset("evaluation.dataset", evaluation.dataset)
        if self.config.learners.mode == "process":
            for tensor in inputs + [target]:
                tensor.share_memory_()
        return {"every": evaluation.every_updates,
                "evaluator": {"inputs": inputs, "target": target, "loss": self.config.learners.loss,
                              "batch": evaluation.batch, "seed": self.config.seed + 2,
                              "log_csv": self.config.resolve(evaluation.log_csv)}}
