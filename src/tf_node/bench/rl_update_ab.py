"""Each speed-up of the RL update (issue #29) against the update without it, in one run: the A/B behind
what ``src/tf_node/algorithms/`` keeps.

Variants, each one update on the same pre-sampled mini-batches, in interleaved rounds (:func:`tf_node.bench.
rl_floor.interleaved`), one torch thread:

``before``             ``src/tf_node/algorithms/`` at ``--baseline`` (two critic modules, the loop Adam)
``now``                this tree: stacked critics, fused Adam, policy losses through detached critic weights
``now-fused+loop``     this tree with the loop Adam (PyTorch's CPU default) for every optimizer
``now-fused+foreach``  this tree with the foreach Adam instead of the fused one
``now+foreach_polyak`` this tree with the Polyak update as two foreach kernels (dropped: not faster)
``now-detached``       this tree with the policy losses through the critics' weights with their gradients
``now+compile``        with ``--compile``: this tree with both stacked critics' forward under ``torch.compile``
                       (dropped: slower, and ~30 s of compiling in every learner process)
``two_critics``        ``before`` with the fused Adam: ``now-detached`` less the stacking, so that pair
                       isolates the stacked critics

python -m tf_node.bench.rl_update_ab --baseline e0fea65 --cases td3_husky_goal,sac_husky_goal
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import time
from typing import Callable, Dict, List, Optional

import torch

from tf_node.bench import rl_floor


def _foreach_polyak(target, source, tau):
    targets, sources = list(target.parameters()), list(source.parameters())
    with torch.no_grad():
        torch._foreach_mul_(targets, 1.0 - tau)
        torch._foreach_add_(targets, sources, alpha=tau)


@contextlib.contextmanager
def _patched(module, name: str, value):
    before = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, before)


def _reoptimized(optimizers, **options):
    return {name: type(o)([p for g in o.param_groups for p in g["params"]], lr=o.param_groups[0]["lr"], **options)
            for name, o in optimizers.items()}


def variants(case: rl_floor.Case, hyper, baseline, compile_: bool = False) -> Dict[str, Callable[[int], None]]:
    from tf_node.algorithms import td3 as td3_module
    from tf_node.models import build_model
    import tf_node.algorithms as algorithms

    config = rl_floor.node_config(case, hyper)
    batches = []

    def build(module):
        algorithm = module.build_algorithm(config, build_model(module.policy_model_config(config), config.seed))
        algorithm.train()
        return algorithm, algorithm.make_optimizers(config.learners)

    def runner(algorithm, optimizers, context=contextlib.nullcontext):
        generator, counter = torch.Generator().manual_seed(0), [0]

        def run(updates: int) -> None:
            with context():
                for _ in range(updates):
                    counter[0] += 1
                    algorithm.update(batches[counter[0] % len(batches)], optimizers, counter[0], generator)
        return run

    data = rl_floor._transitions(case, 4096, 0)
    columns = [torch.as_tensor(data[k]) for k in ("obs", "action", "reward", "next_obs", "terminal")]
    generator = torch.Generator().manual_seed(1)
    for _ in range(16):
        index = torch.randint(4096, (case.batch,), generator=generator)
        batches.append([c.index_select(0, index) for c in columns])

    result = {}
    algorithm, optimizers = build(baseline)
    result["before"] = runner(algorithm, optimizers)
    algorithm, optimizers = build(algorithms)
    result["now"] = runner(algorithm, optimizers)
    algorithm, optimizers = build(algorithms)
    result["now-fused+loop"] = runner(algorithm, _reoptimized(optimizers, foreach=False))
    algorithm, optimizers = build(algorithms)
    result["now-fused+foreach"] = runner(algorithm, _reoptimized(optimizers, foreach=True))
    algorithm, optimizers = build(algorithms)
    result["now+foreach_polyak"] = runner(algorithm, optimizers,
                                          lambda: _patched(td3_module, "soft_update", _foreach_polyak))
    algorithm, optimizers = build(algorithms)
    stacked = td3_module.StackedCritics
    forward, single = stacked.forward, stacked.single

    @contextlib.contextmanager
    def undetached():
        with _patched(stacked, "forward", lambda self, o, a, detached=False: forward(self, o, a)), \
                _patched(stacked, "single", lambda self, i, o, a, detached=False: single(self, i, o, a)):
            yield
    result["now-detached"] = runner(algorithm, optimizers, undetached)
    if compile_:
        algorithm, optimizers = build(algorithms)
        for critics in (algorithm.critics, algorithm.critics_target):
            critics.forward = torch.compile(critics.forward, dynamic=False)
        result["now+compile"] = runner(algorithm, optimizers)
    algorithm, optimizers = build(baseline)
    result["two_critics"] = runner(algorithm, _reoptimized(optimizers, fused=True))
    return result


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="the git revision before the speed-ups")
    parser.add_argument("--cases", default="td3_husky_goal,sac_husky_goal")
    parser.add_argument("--study", default=os.path.join(rl_floor.PACKAGE_DIR, "config", "rl_full.yaml"))
    parser.add_argument("--rounds", type=int, default=21)
    parser.add_argument("--per_round", type=int, default=50)
    parser.add_argument("--variants", default="", help="comma-separated variants (default: all)")
    parser.add_argument("--compile", action="store_true", help="add the torch.compile variant")
    parser.add_argument("--out", default="", help="a JSON file for the results")
    args = parser.parse_args(argv)
    from tqdm import tqdm
    from tf_node.studies.rl.study import load_study

    torch.set_num_threads(1)
    study = load_study(args.study)
    cases = rl_floor.study_cases(args.study)
    cases += rl_floor.sb3_default_cases(cases[0].observation, cases[0].action)
    cases = [case for case in cases if case.name in args.cases.split(",")]
    baseline = rl_floor.algorithms_at(args.baseline)
    result = {"command": "python -m tf_node.bench.rl_update_ab " + " ".join(argv if argv is not None else sys.argv[1:]),
              "torch_threads": torch.get_num_threads(), "baseline": args.baseline, "load_average_at_start": list(os.getloadavg()),
              "started": time.strftime("%Y-%m-%d %H:%M:%S"), "cases": {}}
    with tqdm(total=args.rounds * len(cases), desc="rl-update-ab", unit="round", file=sys.stdout) as bar:
        for case in cases:
            hyper = study.tasks[case.task].hyper if case.task else None
            if hyper is not None:
                hyper = dataclasses.replace(hyper, algorithm=case.algorithm)
            runners = variants(case, hyper, baseline, args.compile)
            if args.variants:
                runners = {name: run for name, run in runners.items() if name in args.variants.split(",")}
            samples = rl_floor.interleaved(runners, args.rounds, args.per_round, 20, bar)
            result["cases"][case.name] = {name: rl_floor.stats(values) for name, values in samples.items()}
    result["load_average_at_end"] = list(os.getloadavg())
    for name, ms in result["cases"].items():
        now = ms["now"]["median"]
        print(f"{name}: " + ", ".join(f"{v} {s['median']:.3f} ms ({s['median'] / now:.2f}x now)"
                                      for v, s in ms.items()))
    if args.out:
        with open(args.out, "w") as stream:
            json.dump(result, stream, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
