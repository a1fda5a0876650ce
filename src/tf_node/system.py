"""The whole multi actor-learner system of one node, ROS-free (thesis figure 4's main thread).

:class:`System` composes the pieces: it builds the model from the config, runs the optional offline
stage, then starts the replay memory, the parameter store, n learners and m actors wired to their
transfer functions, and serves the commands (learning on/off, save/load, reload, status). The ROS node
(:mod:`tf_node.ros.node`) is a thin layer of services and topics over it; unit tests drive it with the fake
adapter of :mod:`tf_node.transfer.inprocess`.
"""
from __future__ import annotations

import dataclasses
import os
import threading
import time
from typing import Any, Callable, Dict, List, Optional

import numpy as np
import torch

from tf_node.algorithms import build_algorithm, policy_model_config
from tf_node import config as config_module
from tf_node.config import NodeConfig, action_bounds
from tf_node.core.actor import Actor, RejectCounter, SampleRejected
from tf_node.core.episodes import EpisodeRecord, EpisodeStartRecord, EpisodeStats, EvaluationResult
from tf_node.core.affinity import pin_to_cpus
from tf_node.core.checkpoints import (CHECKPOINT_FORMAT, AutoCheckpointer, WriterSpec, check_file,
                                      checkpoint_state, load_newest, shared_copy,
                                      write_atomically)
from tf_node.core.learner import (EVALS, LOSS, LOSS_EMA, SKIPPED, TEST_LOSS, TIMING_COLUMNS, UPDATES, VERSION,
                                  dataset_tensors, load_dataset)
from tf_node.core.offline import OfflineReport, OfflineTrainer, load_transitions, offline_rl, transition_columns
from tf_node.core.pairing import Pairer
from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model
from tf_node.core.replay import ReplayMemory
from tf_node.core.rl_actor import EpisodeLog, RateLimiter, RlActor, Schedule
from tf_node.core.runner import LearnerPool
from tf_node.core.socket_dir import ensure_short_socket_dir
from tf_node.core.timing import STAGES, TimingLog
from tf_node.models import build_model, count_parameters
from tf_node.transfer import errors as tf_errors
from tf_node.transfer.errors import FlawedRecord
from tf_node.transfer.loader import Adapter, TransferManager

DEFAULT_EXPLORATION = {"td3": 0.1, "ddpg": 0.1, "sac": 1.0}
"""Each actor's exploration scale when ``actors.exploration`` is empty (SB3's documented TD3 noise, 0.1)."""
PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TRANSFER_DIR = config_module.TRANSFER_DIR


def resolve_transfer_file(path: str, config: NodeConfig) -> str:
    """A TF file named in the config: absolute, relative to the config file, or in transfer_functions/."""
    candidates = config_module.transfer_file_candidates(path, config.config_dir)
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    from tf_node.config import ConfigError

    raise ConfigError(f"transfer.files: {path!r} not found (looked in {', '.join(candidates)})")


def _write_atomically(state: Dict[str, Any], path: str) -> None:
    """``torch.save`` to a temp file in the same folder, fsync, rename: a reader never sees half a checkpoint."""
    write_atomically(state, path)


class System:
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

    def save_offline(self, path: str = "") -> str:
        """The checkpoint of a node that trained offline and will not start (``offline.exit_when_done``): the
        model, an empty replay memory and no optimizer states, in the format :meth:`load` reads."""
        path = os.path.abspath(path or self.config.resolve(self.config.checkpoint_path))
        # An empty memory of capacity 1: its state holds no rows, and a full-size one could be gigabytes.
        replay = ReplayMemory.with_fields(self.algorithm.replay_fields(), 1, 0)
        updates = self.offline_report.updates if self.offline_report else 0
        state = self._checkpoint_state([], replay.state_dict(), updates, 0)
        _write_atomically(state, path)
        self.saved_version = updates
        return path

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

    # -- commands -----------------------------------------------------------------------------------------
    def poll(self) -> None:
        """Periodic work of the main thread: watch the TF files."""
        transfer = self.config.transfer
        now = time.monotonic()
        if transfer.watch and now - self._last_watch >= transfer.watch_period_s:
            self._last_watch = now
            # A flawed file is reported by the loader itself (~tf_errors and the log, once); a good reload is
            # said here, so the user who saved a file sees it taken.
            for path in self.transfer.changed_files():
                if not self.transfer.reload(path):
                    self.log(f"transfer functions: reloaded {os.path.basename(path)}: "
                             f"{', '.join(self.transfer.labels_of(path)) or 'no functions'}")

    def set_learning(self, on: bool) -> None:
        self.learners.set_learning(on)

    def reload_transfer_functions(self) -> List[FlawedRecord]:
        return self.transfer.reload()

    def save(self, path: str = "") -> str:
        """Write a checkpoint atomically (a temp file in the same folder, then rename)."""
        path = os.path.abspath(path or self.config.resolve(self.config.checkpoint_path))
        with self._save_lock, self.learners.held():
            for actor in self.actors:
                actor.flush_backlog()  # every sample an actor has stored goes into the checkpoint
            state = self._checkpoint_state(self.learners.get_states(), self.replay.state_dict(),
                                           self.store.version, self.actor_steps)
            _write_atomically(state, path)
            self.saved_version = state["parameter_version"]
            self.learners.checkpoint_states = shared_copy(state["learners"])
        return path

    def _on_checkpoint_written(self, path: str, learner_states: List[Dict[str, Any]]) -> None:
        # The optimizer states a restarted learner resumes from (issue #14: "from the last checkpoint").
        self.learners.checkpoint_states = learner_states

    def load_newest(self) -> Optional[str]:
        """``load_checkpoint: auto``: load the newest valid checkpoint next to ``checkpoint_path``; a truncated
        or corrupt newer one is named in the log and skipped. None (a fresh start) when there is none."""
        checkpoint_path = self.config.resolve(self.config.checkpoint_path)
        path, version, problems = load_newest(checkpoint_path, self.load, self.warn)
        self.checkpoint_problems = problems
        if path is None:
            self.log(f"load_checkpoint: auto: no valid checkpoint next to {checkpoint_path}"
                     f"{f' ({len(problems)} unreadable)' if problems else ''}; starting fresh")
            return None
        self.loaded_checkpoint = path
        self.checkpoints_loaded += 1
        self.log(f"load_checkpoint: auto: resumed from {path} (parameter version {version}, "
                 f"replay {len(self.replay)} samples)")
        return path

    def _checkpoint_state(self, learners: List[Dict[str, Any]], replay: Dict[str, torch.Tensor],
                          parameter_version: int, actor_steps: int) -> Dict[str, Any]:
        """What a checkpoint holds, in the format :meth:`load` reads (save and save_offline both write it)."""
        return checkpoint_state(self.algorithm.name, dataclasses.asdict(self.config.model), self.model,
                                self.algorithm.state_dict() if self.algorithm.reinforcement else None,
                                learners, replay, parameter_version, actor_steps)

    def load(self, path: str = "") -> int:
        """Load a checkpoint into the running system; returns the parameter version restored."""
        path = os.path.abspath(path or self.config.resolve(self.config.checkpoint_path))
        if not os.path.isfile(path):
            raise FileNotFoundError(f"checkpoint not found: {path}")
        check_file(path)
        state = torch.load(path, map_location="cpu", weights_only=True)
        if state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{path}: unknown checkpoint format {state.get('format')!r}")
        saved_algorithm = state.get("algorithm", "supervised")
        if saved_algorithm != self.algorithm.name:
            raise ValueError(f"{path}: algorithm.name is {saved_algorithm!r} in the checkpoint, "
                             f"{self.algorithm.name!r} here")
        saved = state["model_config"]
        for key in ("kind", "input_shapes", "output_shape"):
            mine = dataclasses.asdict(self.config.model)[key]
            if saved.get(key) != mine:
                raise ValueError(f"{path}: model.{key} is {saved.get(key)!r} in the checkpoint, {mine!r} here")
        # Check every tensor first: load_state_dict copies the tensors that fit before it raises for the rest.
        current = self.model.state_dict()
        for key in sorted(set(current) | set(state["model"])):
            theirs = tuple(state["model"][key].shape) if key in state["model"] else "missing"
            ours = tuple(current[key].shape) if key in current else "missing"
            if theirs != ours:
                raise ValueError(f"{path}: model tensor {key} is {theirs} in the checkpoint, {ours} here "
                                 f"(model.hidden or model.kwargs differ?)")
        networks = state.get("networks") or {}
        if self.algorithm.reinforcement:
            mine = self.algorithm.state_dict()
            wrong = sorted(k for k in set(mine) | set(networks)
                           if k not in networks or k not in mine or networks[k].shape != mine[k].shape)
            if wrong:
                raise ValueError(f"{path}: networks differ from this node's {self.algorithm.name} "
                                 f"(algorithm.critic_hidden?): {', '.join(wrong[:5])}")
        with self._save_lock, self.learners.held():
            if networks:
                self.algorithm.load_state_dict(networks)
            self.model.load_state_dict(state["model"])
            self.store.publish(self.model)
            self.store.set_version(int(state["parameter_version"]))
            for actor in self.actors:
                with actor._lock:  # not in the middle of an actor's forward pass on these weights
                    actor.parameters.refresh()
            self.replay.load_state_dict(state["replay"])
            learner_states = state["learners"]
            if len(learner_states) == self.learners.count:
                self.learners.set_states(learner_states)
                self.learners.checkpoint_states = shared_copy(learner_states)
            else:
                self.log(f"load: checkpoint has {len(learner_states)} learner optimizer states, this node runs "
                         f"{self.learners.count}; optimizers start fresh")
        return int(state["parameter_version"])

    def batch_done(self) -> Optional[str]:
        """Why a batch run should end now (``learners.exit_after_updates`` reached), or None."""
        limit = self.config.learners.exit_after_updates
        if limit and hasattr(self, "learners"):
            updates = sum(s["updates"] for s in self.learner_stats())
            if updates >= limit:
                return f"learners.exit_after_updates: {updates} updates (limit {limit})"
        return None

    # -- observation --------------------------------------------------------------------------------------
    @property
    def actor_steps(self) -> int:
        return sum(actor.timing.steps for actor in getattr(self, "actors", []))

    def learner_stats(self) -> List[Dict[str, float]]:
        stats = self.learners.stats.clone()
        return [{"learner": i, "updates": int(row[UPDATES]), "loss": float(row[LOSS]),
                 "loss_ema": float(row[LOSS_EMA]), "test_loss": float(row[TEST_LOSS]),
                 "evaluations": int(row[EVALS]), "parameter_version": int(row[VERSION]),
                 "skipped_updates": int(row[SKIPPED]),
                 **{name: float(row[column]) for name, column in TIMING_COLUMNS.items()}}
                for i, row in enumerate(stats[:self.learners.count])]

    def status(self) -> Dict[str, Any]:
        learners = self.learner_stats() if hasattr(self, "learners") else []
        replay = self.replay.counts() if hasattr(self, "replay") else {}
        trained = [s["loss_ema"] for s in learners if s["updates"]]
        return {
            "phase": self.phase,
            "learning": self.learners.learning if hasattr(self, "learners") else False,
            "parameter_version": self.store.version if self.store else 0,
            "actors": len(getattr(self, "actors", [])),
            "learners": self.config.learners.count,
            "actor_steps": self.actor_steps,
            "learner_updates": sum(s["updates"] for s in learners),
            "loss_ema": float(np.mean(trained)) if trained else float("nan"),
            "replay": replay,
            "samples_rejected": self.rejects.total,
            "rejected_reasons": self.rejects.counts(),
            "transfer_functions": self.transfer.loaded() if hasattr(self, "transfer") else [],
            "flawed": [str(r) for r in self.transfer.flawed_records()] if hasattr(self, "transfer") else [],
            "learners_alive": self.learners.alive() if hasattr(self, "learners") else [],
            "learner_restarts": list(self.learners.restarts[:self.learners.count]) if hasattr(self, "learners") else [],
            "learners_given_up": list(self.learners.given_up) if hasattr(self, "learners") else [],
            "learner_pids": self.learners.pids() if hasattr(self, "learners") else [],
            "checkpoints": dict(self.checkpointer.stats() if self.checkpointer else {"written": 0, "failed": 0},
                                loaded=self.checkpoints_loaded, loaded_path=self.loaded_checkpoint,
                                skipped=list(self.checkpoint_problems)),
            "algorithm": self.config.algorithm.name,
            "episodes": self._episode_summary() if self.algorithm.reinforcement else {},
        }

    def timing_rows(self) -> Dict[str, np.ndarray]:
        return {f"actor_{actor.index}": actor.timing.rows() for actor in self.actors}

    def write_timing_log(self, path: str) -> None:
        """Every actor step's stage durations (seconds) as ``.npz``: columns :data:`STAGES`, then with
        ``actors.timing_detail`` :data:`~tf_node.core.timing.DETAIL` (array ``columns`` names them)."""
        rows = self.timing_rows()
        folder = os.path.dirname(os.path.abspath(path))
        os.makedirs(folder, exist_ok=True)
        temporary = path + ".tmp.npz"
        columns = self.actors[0].timing.columns if self.actors else STAGES
        np.savez(temporary, stages=np.array(STAGES), columns=np.array(columns),
                 scheduling=np.array([actor.scheduling for actor in self.actors]), **rows)
        os.replace(temporary, path)

    def finished(self) -> str:
        """Why the run is over ("" while it goes on): ``episodes.max_env_steps`` reached."""
        budget = self.config.episodes.max_env_steps
        if budget and self.algorithm.reinforcement and self.schedule.env_steps >= budget:
            return f"episodes.max_env_steps: {self.schedule.env_steps} environment steps"
        return ""

    # -- episodes (RL) ----------------------------------------------------------------------------------
    def _episode_summary(self) -> Dict[str, Any]:
        summary = self.episode_stats.summary()
        if hasattr(self, "schedule"):
            summary["env_steps"] = self.schedule.env_steps
            summary["actor_waits"] = self.rate_limiter.waits
            summary["actor_wait_timeouts"] = self.rate_limiter.timeouts
            summary["actor_wait_s"] = self.rate_limiter.wait_s
        return summary

    def _on_episode(self, record: EpisodeRecord) -> None:
        self.episode_log.episode(self.schedule.env_steps, record)
        for sink in self.episode_sinks:
            sink(record)

    def _on_episode_start(self, record: EpisodeStartRecord) -> None:
        for sink in self.episode_start_sinks:
            sink(record)

    def learner_updates(self) -> int:
        """The learners' updates: this host's, or on an actor host the learner host's as last reported."""
        if getattr(self, "remote", None) is not None and self.algorithm.reinforcement:
            return self.remote.pace.updates
        return sum(s["updates"] for s in self.learner_stats())

    def _on_evaluation(self, result: EvaluationResult) -> None:
        self.episode_log.evaluation(result)
        self.log(f"evaluation at {result.env_steps} env steps: success {result.success_rate:.0%}, "
                 f"return {result.mean_return:.2f} +- {result.std_return:.2f} over {result.episodes} episodes")
        for sink in self.evaluation_sinks:
            sink(result)

    # -- errors ---------------------------------------------------------------------------------------------
    def _report(self, record: FlawedRecord) -> None:
        self._report_sink(record)

    def _on_reject(self, error: SampleRejected) -> None:
        count = self._reject_seen.get(error.reason, 0) + 1
        self._reject_seen[error.reason] = count
        if error.reason == "transfer_function_error":
            return  # already reported with its file and line by the transfer manager
        if count == 1 or count % 100 == 0:
            self._report(FlawedRecord("", "", tf_errors.CONVERSION,
                                      f"sample dropped ({count} so far for {error.reason}): {error.detail}",
                                      severity="warning"))

    def shutdown(self) -> None:
        self.phase = "stopping"
        # The actors first: no step may run from here on (Actor.stop says why), nor wait for stopping learners.
        if getattr(self, "rate_limiter", None) is not None:
            self.rate_limiter.stopped = True
        for actor in getattr(self, "actors", []):
            if not actor.stop():
                self.warn(f"actor {actor.index}: a step still running 5 s after the stop")
        if hasattr(self, "transfer"):
            self.transfer.shutdown()
        if self.checkpointer is not None:
            self.checkpointer.stop()
        if hasattr(self, "learners"):
            self.learners.stop()
        if hasattr(self, "episode_log"):
            self.episode_log.close()
