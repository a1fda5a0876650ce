"""The actor loop with and without the web page open and plotting (issue 17): ``make bench-web``.

The benchmark's key configuration (3 x 50, one process learner, config/bench.yaml, the world node in
another process; :func:`tf_node.bench.closed_loop.run_closed_loop`) is measured ``--repeats`` times without and
``--repeats`` times with the page, alternating (ABBA...) so that the machine's drift within the run falls on
both. "With" means: the web node (scripts/tf_node_web) subscribed to the node's topics and headless chromium
showing the page, its websocket connected and its charts redrawing with each stats message, for the whole
measured window. Writes results/web/bench.json: each measurement, the medians over them, the run-to-run
spread of the measurements without the page, and the ratios with/without.

    python -m tf_node.bench.web --out results/web            # about 3 minutes here
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import shutil
import socket
import subprocess
import sys
import time
from typing import Any, Dict, Iterator, List, Optional

import numpy as np

from tf_node.bench.closed_loop import PACKAGE_DIR, run_closed_loop, summarize_config
from tf_node.processes import stop_process
from tf_node.ros.master import PrivateMaster, free_port

WEB_NODE = os.path.join(PACKAGE_DIR, "scripts", "tf_node_web")
TOKEN = "bench-web"


def _wait_port(port: int, timeout: float, process: subprocess.Popen, log: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"the web node exited ({log})")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return
        time.sleep(0.1)
    raise RuntimeError(f"the web node did not listen on {port} within {timeout} s ({log})")


@contextlib.contextmanager
def page_open(core: PrivateMaster, workdir: str, node: str, record: Dict[str, Any]) -> Iterator[None]:
    """The web node for ``node`` and chromium on its page, for the length of the block; ``record`` gets how
    many points the page's actor-loop and learner charts drew (proof that it plotted)."""
    import rosparam

    from tf_node.web.browser import headless_chromium

    port = free_port()
    name = f"{node}_web"
    rosparam.upload_params(name, {"node": node, "port": port, "token": TOKEN})
    log_path = os.path.join(workdir, f"{name.strip('/')}.log")
    log = open(log_path, "w")
    web = subprocess.Popen([sys.executable, WEB_NODE, f"__name:={name}"], env=core.env, stdout=log,
                           stderr=subprocess.STDOUT)
    driver = None
    try:
        _wait_port(port, 30, web, log_path)
        driver = headless_chromium()
        driver.get(f"http://127.0.0.1:{port}/?token={TOKEN}")
        deadline = time.monotonic() + 20
        while not driver.execute_script("return !!(window.tfPage && tfPage.ready && tfPage.connected())"):
            if time.monotonic() > deadline:
                raise RuntimeError(f"the page did not connect ({log_path})")
            time.sleep(0.1)
        yield
        record["page_points"] = {chart: driver.execute_script(f"return tfPage.plottedPoints('{chart}')")
                                 for chart in ("loop", "updates_per_s", "replay_size")}
    finally:
        if driver is not None:
            driver.quit()
        stop_process(web, 15)
        log.close()


def _spread(values: List[float]) -> Dict[str, float]:
    median = float(np.median(values))
    return {"median": median, "min": float(min(values)), "max": float(max(values)),
            "relative_range": (max(values) - min(values)) / median if median else float("nan")}


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/web")
    parser.add_argument("--repeats", type=int, default=4, help="measurements per variant")
    parser.add_argument("--warmup", type=int, default=2000)
    parser.add_argument("--steps", type=int, default=30000, help="measured steps per measurement")
    args = parser.parse_args(argv)
    out_dir = os.path.abspath(args.out)
    workdir = os.path.join(out_dir, "tmp")
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir, exist_ok=True)
    started = time.time()
    # ABBA...: without, with, with, without, ... so that a drift over the run weighs on both alike
    order = [bool((i + 1) // 2 % 2) for i in range(2 * args.repeats)]
    runs = []
    core = PrivateMaster(workdir)
    try:
        for index, with_page in enumerate(order, 1):
            record: Dict[str, Any] = {"page": with_page, "order": index}

            def beside(node: str, record=record):
                return page_open(core, workdir, f"/{node}", record)

            raw = run_closed_loop(core, workdir, index, [50] * 3, 1, 1, "process", args.warmup, args.steps,
                                  beside=beside if with_page else None)
            summary = summarize_config(raw)
            record.update({k: summary[k] for k in ("actor_loop_ms", "roundtrip_ms", "stages_ms", "steps_measured",
                                                   "actor_steps_per_s", "learner_updates_per_s", "scheduling")})
            if with_page and not all(record["page_points"].values()):
                raise RuntimeError(f"run {index}: the page drew no points ({record['page_points']}): "
                                   "it was open but not plotting")
            runs.append(record)
            print(f"run {index} {'with' if with_page else 'without'} the page: actor loop median "
                  f"{record['actor_loop_ms']['median']:.3f} ms, p99 {record['actor_loop_ms']['p99']:.3f} ms",
                  flush=True)
    finally:
        core.close()

    def figures(page: bool) -> Dict[str, Any]:
        chosen = [r for r in runs if r["page"] == page]
        return {"actor_loop_median_ms": _spread([r["actor_loop_ms"]["median"] for r in chosen]),
                "actor_loop_p99_ms": _spread([r["actor_loop_ms"]["p99"] for r in chosen]),
                "roundtrip_median_ms": _spread([r["roundtrip_ms"]["median"] for r in chosen]),
                "learner_updates_per_s": _spread([r["learner_updates_per_s"] for r in chosen])}

    without, with_page = figures(False), figures(True)
    ratios = {k: with_page[k]["median"] / without[k]["median"] for k in without}
    within = {k: with_page[k]["median"] <= without[k]["max"]
              for k in ("actor_loop_median_ms", "actor_loop_p99_ms")}
    result = {
        "benchmark": "tf_node actor loop with and without the web page open and plotting (issue 17)",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "load_average_at_start": list(os.getloadavg())},
        "settings": {"hidden": [50, 50, 50], "learners": "1 process", "base_config": "config/bench.yaml",
                     "warmup_steps": args.warmup, "measured_steps": args.steps, "repeats_per_variant": args.repeats,
                     "order": ["with" if p else "without" for p in order]},
        "definitions": {
            "with": "tf_node_web subscribed to the node's topics and headless chromium on the page (websocket "
                    "connected, charts redrawn on each stats message) for the whole measured window",
            "actor_loop_ms": "receive + compute + publish + save of one state (tf_node's timing log)",
            "median / min / max": "over the measurements of one variant, of each measurement's median or p99",
            "relative_range": "(max - min) / median over the measurements without the page: the run-to-run "
                              "spread",
            "ratios": "median over the measurements with the page / median over those without",
            "within_spread": "the with-page median of the figure is at most the largest without-page value"},
        "without_page": without, "with_page": with_page, "ratios": ratios, "within_spread": within,
        "runs": runs, "wall_s": time.time() - started}
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "bench.json")
    with open(path + ".tmp", "w") as stream:
        json.dump(result, stream, indent=1)
    os.replace(path + ".tmp", path)
    shutil.rmtree(workdir, ignore_errors=True)
    print(f"wrote {path} in {result['wall_s']:.0f} s")
    for key in ("actor_loop_median_ms", "actor_loop_p99_ms", "roundtrip_median_ms", "learner_updates_per_s"):
        print(f"  {key}: without {without[key]['median']:.3f} ({without[key]['min']:.3f}-{without[key]['max']:.3f}), "
              f"with {with_page[key]['median']:.3f} ({with_page[key]['min']:.3f}-{with_page[key]['max']:.3f}), "
              f"ratio {ratios[key]:.3f}" + (f", within the spread: {within[key]}" if key in within else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
