"""The benchmark's result drawn: ``table.md`` (the README's tables are copied from it) and the figures
(``fig7_width.png``, ``fig8_depth.png``, ``scaling.png``), from the result of a run or, with ``--report``,
from an ``actor_loop.json`` written before.
"""
from __future__ import annotations

import os
from typing import Any, Dict, Optional

import numpy as np

from tf_node.bench.closed_loop import STAGES
from tf_node.bench.targets import THESIS, key_of, target_of


def _f(value: Optional[float], digits: int = 3) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def _long(config: Dict[str, Any]) -> str:
    long = config.get("long_steps") or {}
    if "count" not in long:
        return "–"
    return f"{long['count']:,} ({long['preempted']:,} / {long['waited']:,})" if "preempted" in long else f"{long['count']:,}"


def write_table(result: Dict[str, Any], out_dir: str) -> str:
    """``table.md``: every configuration's figures (the README's tables are copied from it)."""
    lines = ["| config | learner | params | loop median / p99 / max [ms] | receive / compute / publish / save "
             "median [ms] | round trip median / p99 [ms] | rospy floor / placed / forward echo [ms] | forward floor "
             "[ms] | ratio / placed / forward echo | learner upd/s | bare upd/s | steps > 1 ms (preempted / waited) |", "|" + "---|" * 12]
    for c in result["configs"] + result.get("key_repeats", []):
        loop, st, rt = c["actor_loop_ms"], c["stages_ms"], c["roundtrip_ms"]
        variant = c.get("variant", "default")
        learner = c["learner_mode"] + ("" if variant == "default" else ", " + ", ".join(variant.split("+")))
        repeat = [s for s in c["sweeps"] if s.startswith("key_repeat")]
        if repeat:
            learner += f" (repeat {repeat[0][len('key_repeat'):]})"
        lines.append(
            f"| {c['depth']}×{c['width']} | {learner} | {c['params']:,} | {_f(loop['median'])} / {_f(loop['p99'])} / "
            f"{_f(loop['max'], 2)} | {' / '.join(_f(st[s]['median']) for s in STAGES[:4])} | {_f(rt['median'])} / "
            f"{_f(rt['p99'], 2)} | {_f(c['floor_rospy_roundtrip_ms']['median'])} / "
            f"{_f(c.get('floor_rospy_placed_roundtrip_ms', {}).get('median'))} / "
            f"{_f(c.get('floor_forward_echo_roundtrip_ms', {}).get('median'))} | "
            f"{_f(c['floor_forward_ms']['median'])} | {_f(c['roundtrip_ratio'], 2)} / "
            f"{_f(c.get('roundtrip_ratio_placed'), 2)} / {_f(c.get('roundtrip_ratio_forward_echo'), 2)} | "
            f"{c['learner_updates_per_s']:,.0f} | {c['bare_learner_updates_per_s']:,.0f} | {_long(c)} |")
    checks = result.get("key_config", {}).get("checks", {})
    if "measurements" in checks:
        lines += ["", f"Key configuration (3×50, process learner), {result['key_config']['verdict']}, "
                      f"{checks['measurements']} measurements:", "",
                  "| check | value | target | |", "|---|---|---|---|"]
        for name, (value, ok) in ((k, v) for k, v in checks.items() if k != "measurements"):
            target = target_of(name, result["targets"])
            lines.append(f"| {name} | {_f(value, 3)} | {'≥' if name == 'learner_fraction' else '≤'} {target} | "
                         f"{'met' if ok else '**not met**'} |")
        schedules = sorted({c.get("scheduling", "") for c in [key_of(result)] + result.get("key_repeats", [])} - {""})
        if schedules:
            lines += ["", f"The key configuration's actor ran at: {'; '.join(schedules)}."]
        echo_placed = result["key_config"].get("forward_echo_ratio_placed")
        if echo_placed is not None:
            lines += ["", f"The forward echo (an echo in the actor's place that answers with the same model's output "
                          f"and runs nothing else of tf_node) has a placed ratio of {_f(echo_placed, 2)} itself "
                          f"(median over the key configuration's measurements; reported, not a check)."]
        fastest = result["key_config"].get("roundtrip_ratio_vs_fastest_floor")
        if fastest:
            lines += ["", f"Against the fastest rospy floor of the whole run ({_f(fastest['fastest_rospy_floor_ms'])} "
                          f"ms), the key configuration's round trip ({_f(fastest['roundtrip_median_ms'])} ms) gives a "
                          f"ratio of {_f(fastest['ratio'], 2)} (reported, not the check)."]
    lines += ["", "| actors m | learners n | actor steps/s (all) | learner updates/s (all) | loop median [ms] | "
              "round trip median [ms] |", "|---|---|---|---|---|---|"]
    for s in result["scaling"]:
        lines.append(f"| {s['actors']} | {s['learners']} | {s['actor_steps_per_s']:,.0f} | "
                     f"{s['learner_updates_per_s']:,.0f} | {_f(s['actor_loop_ms']['median'])} | "
                     f"{_f(s['roundtrip_ms']['median'])} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out_dir, "table.md"), "w") as stream:
        stream.write(text)
    return text


def plot(result: Dict[str, Any], out_dir: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"receive": "#4c72b0", "compute": "#dd8452", "publish": "#55a868", "save": "#c44e52",
              "others": "#cccccc"}
    for sweep, key, label, filename in (("width", "width", "hidden width (3 hidden layers)", "fig7_width.png"),
                                        ("depth", "depth", "hidden layers (width 50)", "fig8_depth.png")):
        rows = sorted((c for c in result["configs"] if sweep in c["sweeps"] and c.get("variant", "default") == "default"),
                      key=lambda c: c[key])
        rows = [c for i, c in enumerate(rows) if i == 0 or c[key] != rows[i - 1][key]]  # one bar per size
        if not rows:
            continue
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
        x = np.arange(len(rows))
        bottom = np.zeros(len(rows))
        for stage in STAGES:
            values = np.array([c["stages_ms"][stage]["median"] for c in rows])
            ax.bar(x, values, 0.6, bottom=bottom, label=stage, color=colors[stage])
            bottom += values
        ax.plot(x, [c["roundtrip_ms"]["median"] for c in rows], "k^", label="round trip (world)")
        ax.plot(x, [c["floor_rospy_roundtrip_ms"]["median"] + c["floor_forward_ms"]["median"] for c in rows],
                "kx", label="floor: rospy + forward")
        ax.plot(x, [c["floor_forward_echo_roundtrip_ms"]["median"] if "floor_forward_echo_roundtrip_ms" in c
                    else np.nan for c in rows], "k+", ms=9, label="floor: forward echo (placed)")
        ax.set_xticks(x, [str(c[key]) for c in rows])
        ax.set_xlabel(label)
        ax.set_ylabel("median per step [ms]")
        ax.set_title("actor loop stages (medians), 1 actor + 1 learner")
        # room above the bars for the legend, so that it covers none of them
        tops = [c["roundtrip_ms"]["median"] for c in rows] + list(bottom)
        ax.set_ylim(0, 1.45 * max(tops))
        ax.legend(fontsize=7, ncol=3, loc="upper left")
        ax2.plot(x, [c["actor_loop_ms"]["median"] for c in rows], "o-", label="actor loop median")
        ax2.plot(x, [c["actor_loop_ms"]["p99"] for c in rows], "s-", label="actor loop p99")
        ax2.plot(x, [c["actor_loop_ms"]["max"] for c in rows], "v-", label="actor loop max")
        ax2.plot(x, [c["floor_forward_ms"]["median"] for c in rows], "k--", label="bare forward median")
        ax2.axhline(THESIS["actor_loop_ms"]["mean"], color="gray", ls=":", label="thesis mean (TITAN GPU)")
        ax2.axhline(THESIS["actor_loop_ms"]["max"], color="gray", ls="-.", label="thesis max")
        ax2.set_yscale("log")
        ax2.set_xticks(x, [str(c[key]) for c in rows])
        ax2.set_xlabel(label)
        ax2.set_ylabel("ms")
        ax2.set_title("actor loop (receive+compute+publish+save)")
        ax2.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, filename), dpi=110)
        plt.close(fig)
    if result["scaling"]:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
        for n in sorted({s["learners"] for s in result["scaling"]}):
            rows = sorted((s for s in result["scaling"] if s["learners"] == n), key=lambda s: s["actors"])
            ax.plot([s["actors"] for s in rows], [s["actor_steps_per_s"] for s in rows], "o-", label=f"n = {n}")
            ax2.plot([s["actors"] for s in rows], [s["learner_updates_per_s"] for s in rows], "o-", label=f"n = {n}")
        ax.set_xlabel("actors m (each with its own world node)")
        ax.set_ylabel("actor steps/s (all actors)")
        ax2.set_xlabel("actors m")
        ax2.set_ylabel("learner updates/s (all learners)")
        for a in (ax, ax2):
            a.legend()
            a.grid(alpha=0.3)
        fig.suptitle("scaling, 3x50 MLP, process learners, 2-core CPU")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "scaling.png"), dpi=110)
        plt.close(fig)
