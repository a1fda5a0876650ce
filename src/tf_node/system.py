"""The whole multi actor-learner system of one node, ROS-free: what a running node is asked.

:class:`System` is the node's :class:`~tf_node.composition.Composition` (its parts built from the config, in
:mod:`tf_node.composition`) with the commands a node serves at run time: learning on/off, save/load and the
automatic checkpoints' restore, reloading the transfer functions, status and timing; and the callbacks its
parts report episodes, evaluations and rejected samples through. The ROS node (:mod:`tf_node.ros.node`) is a
thin layer of services and topics over it; unit tests drive it with the fake adapter of
:mod:`tf_node.transfer.inprocess`.
"""
from __future__ import annotations

import dataclasses
import os
import time
from typing import Any, Dict, List, Optional

import numpy as np
import torch

# resolve_transfer_file lives with the composition; test/rostest/rl_bag_checks.py still imports it from here
from tf_node.composition import Composition, resolve_transfer_file  # noqa: F401
from tf_node.core.actor import SampleRejected
from tf_node.core.episodes import EpisodeRecord, EpisodeStartRecord, EvaluationResult
from tf_node.core.checkpoints import (CHECKPOINT_FORMAT, check_file, checkpoint_state, load_newest, shared_copy,
                                      write_atomically)
from tf_node.core.learner import EVALS, LOSS, LOSS_EMA, SKIPPED, TEST_LOSS, TIMING_COLUMNS, UPDATES, VERSION
from tf_node.core.replay import ReplayMemory
from tf_node.core.timing import STAGES
from tf_node.transfer import errors as tf_errors
from tf_node.transfer.errors import FlawedRecord


def _write_atomically(state: Dict[str, Any], path: str) -> None:
    """``torch.save`` to a temp file in the same folder, fsync, rename: a reader never sees half a checkpoint."""
    write_atomically(state, path)


class System(Composition):
    """A composed node (:class:`~tf_node.composition.Composition`) and its commands."""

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

    def batch_done(self) -> Optional[str]:
        """Why a batch run should end now (``learners.exit_after_updates`` reached), or None."""
        limit = self.config.learners.exit_after_updates
        if limit and hasattr(self, "learners"):
            updates = sum(s["updates"] for s in self.learner_stats())
            if updates >= limit:
                return f"learners.exit_after_updates: {updates} updates (limit {limit})"
        return None

    # -- checkpoints ---------------------------------------------------------------------------------------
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
