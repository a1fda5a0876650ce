"""Small ROS-free SAC/TD3 runs on a task's gymnasium env, tf_node's rule or SB3's, for tuning (issue #29).

tf_node's rule runs in-process as SB3 does: one env, uniform random actions until ``learning_starts``, then
the policy's own samples (``actors.exploration`` 1.0) and one ``Learner.step`` per environment step. Each
curve point is the study's held-out evaluation (:func:`tf_node.studies.rl.evaluate.evaluate`, deterministic),
with the temperature and the policy's entropy estimate on a probe batch beside it::

    python -m tf_node.studies.rl.probe --framework ours --task husky_goal --seed 0 --env_steps 15000 \\
        --set initial_temperature=0.1 --out /tmp/run.json
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from typing import Any, Dict, List

import numpy as np
import torch

from tf_node.studies.rl.evaluate import evaluate, make_env
from tf_node.studies.rl.study import Hyper, TaskConfig


def _parse(values: List[str]) -> Dict[str, Any]:
    parsed = {}
    for item in values:
        key, _, text = item.partition("=")
        parsed[key] = json.loads(text) if text[:1] in "[{" else type_of(key)(text)
    return parsed


def type_of(key: str):
    field = {f.name: f for f in dataclasses.fields(Hyper)}[key]
    return {"float": float, "int": int, "str": str, "bool": lambda text: text.lower() in ("1", "true", "yes")}.get(
        str(field.type), float)


def _ours(task: str, config: TaskConfig, seed: int, log) -> Dict[str, Any]:
    from tf_node.algorithms import build_algorithm, policy_model_config
    from tf_node.config import load_config
    from tf_node.core.episodes import to_bounds
    from tf_node.core.learner import Learner
    from tf_node.core.parameters import ParameterStore
    from tf_node.core.replay import ReplayMemory
    from tf_node.models import build_model
    from tf_node.studies.rl.ours import algorithm_section

    h = config.hyper
    env, eval_env = make_env(task), make_env(task)
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    node = load_config({"seed": seed, "algorithm": algorithm_section(h),
                        "model": {"input_shapes": [[obs_dim]], "output_shape": [act_dim], "hidden": list(h.hidden)},
                        "learners": {"batch_size": h.batch_size, "learning_rate": h.learning_rate},
                        "replay": {"capacity": h.buffer_size, "min_size": h.learning_starts}})
    algorithm = build_algorithm(node, build_model(policy_model_config(node), node.seed))
    replay = ReplayMemory.with_fields(algorithm.replay_fields(), capacity=h.buffer_size,
                                      min_size=h.learning_starts)
    learner = Learner(0, algorithm, replay, ParameterStore(algorithm.policy), node.learners, seed)
    selector = algorithm.selector()
    generator = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed)
    low, high = (torch.as_tensor(b, dtype=torch.float32) for b in (env.action_space.low, env.action_space.high))
    scale = 1.0 if h.algorithm == "sac" else h.exploration

    def act(observation, explore):
        with torch.no_grad():
            output = algorithm.policy(torch.as_tensor(observation).unsqueeze(0))[0]
            return selector.select(output, scale if explore else 0.0, generator).clamp(-1, 1)

    curve, observation, updates_s = [], env.reset(seed=seed)[0], 0.0
    for step in range(1, config.env_steps + 1):
        if replay.inserted < h.learning_starts:
            action = torch.as_tensor(rng.uniform(-1, 1, act_dim), dtype=torch.float32)
        else:
            action = act(observation, True)
        next_observation, reward, terminated, truncated, _ = env.step(to_bounds(action, low, high).numpy())
        replay.add_row((torch.as_tensor(observation), action, torch.tensor([reward], dtype=torch.float32),
                        torch.as_tensor(next_observation), torch.tensor([float(terminated)])))
        observation = env.reset()[0] if terminated or truncated else next_observation
        started = time.perf_counter()
        learner.step()
        updates_s += time.perf_counter() - started
        if step % config.eval_every == 0:
            point = {"env_steps": step, **evaluate(eval_env, lambda o: to_bounds(act(o, False), low, high).numpy(),
                                                   config.eval_episodes)}
            point.update(_diagnostics_ours(algorithm, replay, generator))
            if h.algorithm == "sac":  # the sampling policy too: does the deterministic one lose what it does?
                sampled = evaluate(eval_env, lambda o: to_bounds(act(o, True), low, high).numpy(), config.eval_episodes)
                point["sampled_success_rate"] = sampled["success_rate"]
            curve.append(point)
            log(point)
    env.close()
    eval_env.close()
    return {"curve": curve, "updates": learner.updates, "update_s": updates_s}


def _diagnostics_ours(algorithm, replay, generator) -> Dict[str, float]:
    if algorithm.name != "sac":
        return {}
    from tf_node.algorithms.sac import gaussian_parameters
    columns = replay.sample_columns(512, generator)
    with torch.no_grad():
        _, log_prob = algorithm.sample([columns[0]], generator)
        mean, log_std = gaussian_parameters(algorithm.policy(columns[0]))
        q = algorithm.critics([columns[0]], columns[1]).mean()
    return {"alpha": algorithm.temperature, "entropy": float(-log_prob.mean()), "q": float(q),
            "abs_mean": float(mean.abs().mean()), "std": float(log_std.exp().mean())}


def _sb3(task: str, config: TaskConfig, seed: int, log) -> Dict[str, Any]:
    from tf_node.studies.rl.sb3_run import build_agent
    torch.set_num_threads(1)
    env, eval_env = make_env(task), make_env(task)
    agent = build_agent(task, config, seed, env)
    act = (lambda observation: agent.predict(observation, deterministic=True)[0])
    curve, done = [], 0
    while done < config.env_steps:
        chunk = min(config.eval_every, config.env_steps - done)
        agent.learn(chunk, reset_num_timesteps=False)
        done += chunk
        point = {"env_steps": done, **evaluate(eval_env, act, config.eval_episodes)}
        if config.hyper.algorithm == "sac":
            observations = torch.as_tensor(agent.replay_buffer.observations[:agent.replay_buffer.size()][-512:, 0])
            with torch.no_grad():
                mean, log_std, _ = agent.actor.get_action_dist_params(observations)
                _, log_prob = agent.actor.action_log_prob(observations)
            point.update(alpha=(float(agent.log_ent_coef.detach().exp()) if agent.log_ent_coef is not None
                                else float(agent.ent_coef_tensor)), entropy=float(-log_prob.mean()),
                         abs_mean=float(mean.abs().mean()), std=float(log_std.exp().mean()))
        curve.append(point)
        log(point)
    env.close()
    eval_env.close()
    return {"curve": curve, "updates": int(agent._n_updates)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--framework", choices=["ours", "sb3"], required=True)
    parser.add_argument("--task", default="husky_goal")
    parser.add_argument("--algorithm", default="sac")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env_steps", type=int, default=15000)
    parser.add_argument("--eval_every", type=int, default=2500)
    parser.add_argument("--eval_episodes", type=int, default=20)
    parser.add_argument("--study", default="", help="a study file whose tasks.TASK.hyper is the base (else Hyper())")
    parser.add_argument("--set", nargs="*", default=[], help="Hyper overrides, KEY=VALUE")
    parser.add_argument("--out", default="")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    if args.study:
        from tf_node.studies.rl.study import load_study
        hyper = load_study(args.study).tasks[args.task].hyper
    else:
        hyper = Hyper()
    hyper = dataclasses.replace(hyper, algorithm=args.algorithm, **_parse(args.set))
    config = TaskConfig(env_steps=args.env_steps, eval_every=args.eval_every, eval_episodes=args.eval_episodes,
                        algorithms=[args.algorithm], hyper=hyper)
    tag = f"{args.framework} {args.task} {args.algorithm} seed {args.seed} {' '.join(args.set)}"
    started = time.perf_counter()

    def log(point):
        print(f"{tag}: {point['env_steps']:6d} steps {time.perf_counter() - started:6.0f} s  success "
              f"{point['success_rate']:.2f}  return {point['mean_return']:6.2f}"
              + "".join(f"  {k} {point[k]:.3g}" for k in ("sampled_success_rate", "alpha", "entropy", "q", "abs_mean", "std")
                      if k in point),
              flush=True)

    run = (_ours if args.framework == "ours" else _sb3)(args.task, config, args.seed, log)
    run.update(framework=args.framework, task=args.task, seed=args.seed, hyper=dataclasses.asdict(hyper),
               wall_s=time.perf_counter() - started)
    if args.out:
        with open(args.out, "w") as stream:
            json.dump(run, stream, indent=1)


if __name__ == "__main__":
    main()
