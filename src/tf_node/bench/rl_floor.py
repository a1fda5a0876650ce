"""The RL update's floor (issue #29): ms per gradient update of tf_node's TD3 and SAC beside Stable-Baselines3's.

Per case (an algorithm at a size: the study's, read from ``config/rl_full.yaml`` and its tasks' node configs,
and SB3's defaults, read from the installed SB3), in one process on one torch thread, as the study's learner and
its SB3 runs use:

``ours_update``   ``algorithm.update`` on mini-batches sampled beforehand (the update alone)
``ours_sampled``  ``replay.sample_columns`` from tf_node's replay memory, then ``algorithm.update``
``ours_learner``  ``Learner.step``: the sampling, the update, the learner's stats and the parameter publish,
                  as a learner process runs it between its checks of the rate limiter
``sb3``           SB3's ``model.train(gradient_steps=1, batch_size=...)``, what its ``learn`` calls once per env
                  step in the study (``train_freq=1``): its replay sampling included
``ours_<rev>``    with ``--baseline REV``: the update of ``src/tf_node/algorithms/`` as of that git revision,
                  for a before/after in the same run

Both replays hold ``--fill`` random transitions. The variants run in interleaved rounds (ours, SB3, ours, ...;
the order reversed every other round), so that the machine's noise reaches all of them; each number is the
median over the rounds of a round's mean. The target (the issue's) is ``ours_sampled / sb3 <= 0.6``.

With ``results/rl/summary.json`` (the last ``make rl``), it reports that run's wall per 1,000 env steps as a
multiple of the floor, per task and algorithm (``make_rl.tasks.TASK.ALGORITHM``): the floor being
``ours_learner`` x that run's gradient steps per env step x 1,000.

python -m tf_node.bench.rl_floor --out results/rl                 # make rl-bench (~10 min here)
python -m tf_node.bench.rl_floor --out /tmp/floor --quick         # a smoke run
"""
from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np
import torch
import yaml

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SOURCE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__)))))
"""The checkout itself (the catkin workspace holds links to it): where git finds a baseline revision."""
TARGET_RATIO = 0.6
"""The issue's target: our update at most this multiple of SB3's, for the same sizes."""


@dataclasses.dataclass
class Case:
    name: str
    algorithm: str
    observation: int
    action: int
    hidden: List[int]
    batch: int
    source: str
    task: str = ""
    """The study's task whose hyperparameters SB3 gets (build_agent); empty: SB3's defaults."""


def study_cases(study_path: str, algorithms: Sequence[str] = ("td3", "sac")) -> List[Case]:
    """Each task of the study at its sizes (hidden, batch size; observation and action from the task's node
    config), for each algorithm: the study runs TD3, and the issue asks for SAC beside SB3's too."""
    from tf_node.studies.rl.study import load_study

    study = load_study(study_path)
    cases = []
    for task, config in study.tasks.items():
        with open(os.path.join(PACKAGE_DIR, "config", f"rl_{task}.yaml")) as stream:
            model = yaml.safe_load(stream)["model"]
        observation = int(sum(np.prod(shape) for shape in model["input_shapes"]))
        for algorithm in algorithms:
            cases.append(Case(f"{algorithm}_{task}", algorithm, observation, int(np.prod(model["output_shape"])),
                              list(config.hyper.hidden), config.hyper.batch_size,
                              f"{os.path.relpath(study_path, PACKAGE_DIR)} tasks.{task}", task))
    return cases


def sb3_default_cases(observation: int, action: int) -> List[Case]:
    """SB3's own defaults of the installed version (net_arch and batch_size of a model made without them)."""
    import stable_baselines3

    cases = []
    for algorithm in ("td3", "sac"):
        model = _sb3_model(Case("", algorithm, observation, action, [], 0, ""), None)
        arch = model.policy.net_arch
        hidden = list(arch["qf"] if isinstance(arch, dict) else arch)
        cases.append(Case(f"{algorithm}_sb3_defaults", algorithm, observation, action, hidden, model.batch_size,
                          f"stable-baselines3 {stable_baselines3.__version__} defaults"))
    return cases


class _BoxEnv:
    """The spaces of a task, nothing else: SB3 needs them to build its networks and its replay."""

    def __new__(cls, observation: int, action: int):
        import gymnasium

        class BoxEnv(gymnasium.Env):
            observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (observation,), np.float32)
            action_space = gymnasium.spaces.Box(-1.0, 1.0, (action,), np.float32)

            def reset(self, *, seed=None, options=None):
                return np.zeros(observation, np.float32), {}

            def step(self, a):
                return np.zeros(observation, np.float32), 0.0, False, False, {}

        return BoxEnv()


def _sb3_model(case: Case, hyper, seed: int = 0):
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.logger import Logger

    env = _BoxEnv(case.observation, case.action)
    if hyper is not None:
        from tf_node.studies.rl.sb3_run import build_agent
        from tf_node.studies.rl.study import TaskConfig

        return build_agent(case.task, TaskConfig(hyper=hyper), seed, env)
    model = (TD3 if case.algorithm == "td3" else SAC)("MlpPolicy", env, seed=seed, verbose=0, device="cpu")
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def _transitions(case: Case, count: int, seed: int) -> Dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {"obs": rng.standard_normal((count, case.observation), dtype=np.float32),
            "action": rng.uniform(-1, 1, (count, case.action)).astype(np.float32),
            "reward": rng.standard_normal((count, 1), dtype=np.float32),
            "next_obs": rng.standard_normal((count, case.observation), dtype=np.float32),
            "terminal": (rng.random((count, 1)) < 0.05).astype(np.float32)}


def sb3_runner(case: Case, hyper, fill: int, seed: int = 0) -> Callable[[int], None]:
    model = _sb3_model(case, hyper, seed)
    data = _transitions(case, fill, seed)
    for i in range(fill):
        model.replay_buffer.add(data["obs"][i:i + 1], data["next_obs"][i:i + 1], data["action"][i:i + 1],
                                data["reward"][i, :], data["terminal"][i, :].astype(bool), [{}])
    batch = case.batch

    def run(updates: int) -> None:
        for _ in range(updates):
            model.train(gradient_steps=1, batch_size=batch)

    return run


def node_config(case: Case, hyper, seed: int = 0):
    """tf_node's config for the case, with what ``tf_node.studies.rl.ours.node_overrides`` sets (the study's
    hyperparameters; SB3's defaults for its own learning rate, gamma, tau and TD3's delays and noise)."""
    from tf_node.config import load_config
    from tf_node.studies.rl.study import Hyper

    h = hyper or Hyper(algorithm=case.algorithm, hidden=case.hidden, batch_size=case.batch)
    algorithm = {"name": case.algorithm, "gamma": h.gamma, "tau": h.tau, "critic_hidden": list(case.hidden)}
    if case.algorithm == "td3":
        algorithm.update(policy_delay=h.policy_delay, target_noise=h.target_noise, target_noise_clip=h.target_noise_clip)
    return load_config({"seed": seed, "algorithm": algorithm,
                        "model": {"input_shapes": [[case.observation]], "output_shape": [case.action],
                                  "hidden": list(case.hidden)},
                        "learners": {"learning_rate": h.learning_rate, "batch_size": case.batch},
                        "replay": {"capacity": h.buffer_size, "min_size": 1}})


def ours_runners(case: Case, hyper, fill: int, seed: int = 0,
                 algorithms_module=None, prefix: str = "ours") -> Dict[str, Callable[[int], None]]:
    """The three tf_node variants over one algorithm, its optimizers and a filled replay (or, with
    ``algorithms_module``, that module's update alone: a baseline revision's)."""
    from tf_node.core.learner import Learner
    from tf_node.core.parameters import ParameterStore
    from tf_node.core.replay import ReplayMemory
    from tf_node.models import build_model

    algorithms = algorithms_module or importlib.import_module("tf_node.algorithms")
    config = node_config(case, hyper, seed)
    algorithm = algorithms.build_algorithm(config, build_model(algorithms.policy_model_config(config), seed))
    replay = ReplayMemory.with_fields(algorithm.replay_fields(), capacity=max(fill, config.replay.capacity),
                                      min_size=1)
    data = _transitions(case, fill, seed)
    replay.add_block([data["obs"], data["action"], data["reward"], data["next_obs"], data["terminal"]])
    if algorithms_module is None:
        learner = Learner(0, algorithm, replay, ParameterStore(algorithm.policy), config.learners, seed)
        generator, optimizers = learner.generator, learner.optimizers
    else:  # another revision's Algorithm class: the Learner would not know it for one
        generator, optimizers = torch.Generator().manual_seed(seed), algorithm.make_optimizers(config.learners)
    batches = [replay.sample_columns(case.batch, generator) for _ in range(16)]
    algorithm.train()
    counter = [0]

    def update(updates: int) -> None:
        for _ in range(updates):
            counter[0] += 1
            algorithm.update(batches[counter[0] % len(batches)], optimizers, counter[0], generator)

    def sampled(updates: int) -> None:
        for _ in range(updates):
            counter[0] += 1
            algorithm.update(replay.sample_columns(case.batch, generator), optimizers, counter[0], generator)

    def step(updates: int) -> None:
        for _ in range(updates):
            learner.step()

    if algorithms_module is not None:
        return {f"{prefix}_update": update}
    return {f"{prefix}_update": update, f"{prefix}_sampled": sampled, f"{prefix}_learner": step}


def algorithms_at(revision: str):
    """``tf_node.algorithms`` as of a git revision, imported as a package of its own beside this tree's."""
    name = "tf_node_algorithms_" + "".join(c if c.isalnum() else "_" for c in revision)
    root = tempfile.mkdtemp(prefix="rl_floor_")
    os.makedirs(os.path.join(root, name))
    listing = subprocess.run(["git", "ls-tree", "--name-only", f"{revision}:src/tf_node/algorithms"], cwd=SOURCE_DIR,
                             check=True, capture_output=True, text=True).stdout.split()
    for file in listing:
        if file.endswith(".py"):
            text = subprocess.run(["git", "show", f"{revision}:src/tf_node/algorithms/{file}"], cwd=SOURCE_DIR,
                                  check=True, capture_output=True, text=True).stdout
            text = text.replace("tf_node.algorithms.", f"{name}.").replace("from tf_node.algorithms import",
                                                                           f"from {name} import")
            with open(os.path.join(root, name, file), "w") as stream:
                stream.write(text)
    sys.path.insert(0, root)
    return importlib.import_module(name)


def interleaved(runners: Dict[str, Callable[[int], None]], rounds: int, per_round: int, warmup: int,
                bar=None) -> Dict[str, List[float]]:
    """ms per update of each runner in each round; the runners take turns within a round, in an order that
    is reversed every other round."""
    for run in runners.values():
        run(warmup)
    samples: Dict[str, List[float]] = {name: [] for name in runners}
    names = list(runners)
    for index in range(rounds):
        for name in (names if index % 2 == 0 else names[::-1]):
            started = time.perf_counter()
            runners[name](per_round)
            samples[name].append(1e3 * (time.perf_counter() - started) / per_round)
        if bar is not None:
            bar.update(1)
    return samples


def stats(values: Sequence[float]) -> Dict[str, float]:
    v = np.asarray(values, dtype=np.float64)
    return {"median": float(np.median(v)), "p25": float(np.percentile(v, 25)), "p75": float(np.percentile(v, 75)),
            "min": float(v.min()), "rounds": int(len(v))}


def make_rl_multiples(summary_path: str, cases: List[Dict[str, Any]]) -> Optional[Dict[str, Any]]:
    """The last make rl run's wall per 1,000 env steps as a multiple of the floor of its task and algorithm."""
    if not os.path.isfile(summary_path):
        return None
    with open(summary_path) as stream:
        summary = json.load(stream)
    from tf_node.studies.rl.report import algorithms_of

    by_name = {case["name"]: case for case in cases}
    tasks: Dict[str, Dict[str, Any]] = {}
    for task, entry in summary.get("tasks", {}).items():
        for algorithm, frameworks in algorithms_of(entry).items():
            ours, sb3 = frameworks.get("ours"), frameworks.get("sb3")
            case = by_name.get(f"{algorithm}_{task}")
            if not ours or case is None:
                continue
            floor_ms = case["ms_per_update"]["ours_learner"]["median"]
            per_step = ours["gradient_steps_per_env_step"]
            floor_s = floor_ms * per_step  # ms per update x updates per env step x 1,000 steps / 1,000 ms per s
            row = {"algorithm": algorithm, "wall_s_per_1k_env_steps": ours["wall_s_per_1k_env_steps"],
                   "gradient_steps_per_env_step": per_step, "floor_s_per_1k_env_steps": floor_s,
                   "wall_over_floor": ours["wall_s_per_1k_env_steps"] / floor_s,
                   "sb3_wall_s_per_1k_env_steps": sb3["wall_s_per_1k_env_steps"] if sb3 else None,
                   "sb3_floor_s_per_1k_env_steps": (case["ms_per_update"]["sb3"]["median"]
                                                    * sb3["gradient_steps_per_env_step"]) if sb3 else None}
            # make rl may have run an earlier revision's update: its floor (update alone) beside, from --baseline.
            for name, value in case["ms_per_update"].items():
                if name.startswith("ours_") and name.endswith("_update") and name != "ours_update":
                    row[f"wall_over_{name}_floor"] = ours["wall_s_per_1k_env_steps"] / (value["median"] * per_step)
            tasks.setdefault(task, {})[algorithm] = row
    return {"summary": os.path.relpath(os.path.realpath(summary_path), SOURCE_DIR), "summary_started": summary.get("started"),
            "summary_command": summary.get("command"),
            "note": "make rl ran at another time, under that run's load, with the algorithms of its revision; "
                    "the floor is this run's",
            "tasks": tasks}


def plot(result: Dict[str, Any], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = result["cases"]
    variants = [v for v in ("ours_update", "ours_sampled", "ours_learner", "sb3") if v in cases[0]["ms_per_update"]]
    variants += [v for v in cases[0]["ms_per_update"] if v not in variants]
    figure, axes = plt.subplots(figsize=(max(7, 1.6 * len(cases)), 4))
    width = 0.8 / len(variants)
    for j, variant in enumerate(variants):
        values = [case["ms_per_update"][variant]["median"] for case in cases]
        bars = axes.bar(np.arange(len(cases)) + (j - (len(variants) - 1) / 2) * width, values, width, label=variant)
        if variant == "ours_sampled":
            for bar, case in zip(bars, cases):
                axes.annotate(f"{case['ratios']['ours_sampled/sb3']:.2f}x", (bar.get_x() + bar.get_width() / 2,
                              bar.get_height()), ha="center", va="bottom", fontsize=7)
    axes.set_xticks(np.arange(len(cases)))
    axes.set_xticklabels([f"{c['name']}\n{c['hidden']} b{c['batch']}" for c in cases], fontsize=7)
    axes.set_yscale("log")
    axes.set_ylabel("ms per gradient update (median, 1 thread)")
    axes.set_title(f"RL update floor: tf_node beside SB3 (labels: ours_sampled / sb3; target <= {TARGET_RATIO})",
                   fontsize=9)
    axes.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(PACKAGE_DIR, "results", "rl"))
    parser.add_argument("--study", default=os.path.join(PACKAGE_DIR, "config", "rl_full.yaml"))
    parser.add_argument("--summary", default=os.path.join(PACKAGE_DIR, "results", "rl", "summary.json"))
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--per_round", type=int, default=100, help="updates per variant per round")
    parser.add_argument("--warmup", type=int, default=50)
    parser.add_argument("--fill", type=int, default=15000, help="transitions in each replay (make rl's end)")
    parser.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    parser.add_argument("--baseline", default="", help="a git revision whose algorithms/ update runs beside")
    parser.add_argument("--quick", action="store_true", help="a smoke run: 3 rounds of 5 updates")
    args = parser.parse_args(argv)
    if args.quick:
        args.rounds, args.per_round, args.warmup, args.fill = 3, 5, 2, 2000
    from tqdm import tqdm
    import stable_baselines3

    torch.set_num_threads(1)  # the study's learner process and its SB3 runs: learners.threads = 1
    from tf_node.studies.rl.study import load_study

    study = load_study(args.study)
    cases = study_cases(args.study)
    first = cases[0]
    cases += sb3_default_cases(first.observation, first.action)
    if args.cases:
        wanted = args.cases.split(",")
        cases = [case for case in cases if case.name in wanted]
    baseline = algorithms_at(args.baseline) if args.baseline else None
    load_start, started = list(os.getloadavg()), time.strftime("%Y-%m-%d %H:%M:%S")
    results = []
    with tqdm(total=args.rounds * len(cases), desc="rl-bench", unit="round", file=sys.stdout) as bar:
        for case in cases:
            bar.set_postfix_str(case.name)
            hyper = study.tasks[case.task].hyper if case.task else None
            if hyper is not None:
                hyper = dataclasses.replace(hyper, algorithm=case.algorithm)
            runners = ours_runners(case, hyper, args.fill)
            runners["sb3"] = sb3_runner(case, hyper, args.fill)
            if baseline is not None:
                runners.update(ours_runners(case, hyper, args.fill, algorithms_module=baseline,
                                            prefix=f"ours_{args.baseline}"))
            samples = interleaved(runners, args.rounds, args.per_round, args.warmup, bar)
            ms = {name: stats(values) for name, values in samples.items()}
            sb3 = ms["sb3"]["median"]
            ratios = {f"{name}/sb3": ms[name]["median"] / sb3 for name in ms if name != "sb3"}
            results.append({**dataclasses.asdict(case), "ms_per_update": ms, "ratios": ratios,
                            "target_met": {"ours_sampled": ratios["ours_sampled/sb3"] <= TARGET_RATIO,
                                           "ours_update": ratios["ours_update/sb3"] <= TARGET_RATIO}})
    result = {
        "command": "python -m tf_node.bench.rl_floor " + " ".join(argv if argv is not None else sys.argv[1:]),
        "started": started,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "torch": torch.__version__, "stable_baselines3": stable_baselines3.__version__,
                    "load_average_at_start": load_start, "load_average_at_end": list(os.getloadavg())},
        "torch_threads": torch.get_num_threads(),
        "rounds": args.rounds, "updates_per_round": args.per_round, "replay_fill": args.fill,
        "target": {"ours_sampled/sb3": TARGET_RATIO,
                   "why": "SB3's train samples its replay; ours_sampled is our update with tf_node's sampling"},
        "cases": results,
        "make_rl": make_rl_multiples(args.summary, results),
    }
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "floor.json"), "w") as stream:
        json.dump(result, stream, indent=1)
    plot(result, os.path.join(args.out, "floor.png"))
    for case in results:
        ms = case["ms_per_update"]
        print(f"{case['name']:>22} {str(case['hidden']):>10} b{case['batch']:<4} "
              + "  ".join(f"{name} {value['median']:.3f}" for name, value in ms.items())
              + f"  ours_sampled/sb3 {case['ratios']['ours_sampled/sb3']:.2f}")
    if result["make_rl"]:
        for task, rows in result["make_rl"]["tasks"].items():
            for algorithm, row in rows.items():
                print(f"make rl {task} {algorithm}: {row['wall_s_per_1k_env_steps']:.2f} s per 1,000 env steps = "
                      f"{row['wall_over_floor']:.2f}x the floor {row['floor_s_per_1k_env_steps']:.2f} s "
                      f"({result['make_rl']['summary']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
