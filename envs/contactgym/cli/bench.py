"""``contactgym bench [--json] [--seconds S] [--models humanoid,talos_reduced] [--suites dynamics,hqp,controller,closed_loop,envs,ticks] [--episodes N]``

Times the Rust algorithms (GIL released, per-call wall clock) and prints a
table, or with ``--json`` exactly one JSON object on stdout::

    {"machine": {...}, "results": [{"name": "dynamics.rnea", "model": "humanoid",
     "size": {"nq": 37, "nv": 36, ...}, "mean_us": ..., "median_us": ...,
     "p99_us": ..., "n": ...}, ...]}

The ``dynamics`` suite runs on each model; the ``hqp`` suite runs on the
stored corpus of controller-shaped hierarchies (``rust/hqp/benches/data`` in
the repository, or ``$CONTACTGYM_HQP_CORPUS``); the ``controller`` suite times
the whole control tick (``controller.tick``) on the reference stacks (a)
(humanoid) and (b) (talos_reduced) and the robustness criterion VI-C with four
planar contacts (``control.robustness``, facets afresh on every call, and
``control.robustness.reference``, the reference facet enumeration); ``closed_loop`` the standing robot under
the controller (``closed_loop.standing``, with ``rtf``, the real-time factor)
and ``envs`` one agent step of each environment (``env.step``, with ``per_s``,
agent steps per second on one core, and ``rtf``), both on each physics engine
side by side (``size.physics``: rapier, mujoco); ``ticks`` (not run by
default: minutes) every controller tick of ``--episodes`` WallReach episodes
with the capture-point policy (``controller.episode_ticks``, with ``max_us``); see
:mod:`contactgym.bench_envs`.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

import contactgym
from contactgym import _core
from contactgym.robot import profile_file
from contactgym.cli._common import KNOWN_MODELS, CliError, humanoid_urdf, resolve_model, talos_urdf

#: Benchmark suites of ``contactgym bench``.
SUITES = ("dynamics", "hqp", "controller", "closed_loop", "envs", "ticks")
#: The suites run when ``--suites`` is not given (``ticks`` plays whole episodes: minutes).
DEFAULT_SUITES = SUITES[:-1]


def hqp_corpus_dir() -> Path:
    """Directory of the HQP benchmark corpus (``*.json`` hierarchies).

    ``$CONTACTGYM_HQP_CORPUS`` when set, else ``rust/hqp/benches/data`` in the
    source tree next to the package.
    """
    if os.environ.get("CONTACTGYM_HQP_CORPUS"):
        p = Path(os.environ["CONTACTGYM_HQP_CORPUS"])
    else:
        p = Path(__file__).resolve().parents[3] / "rust" / "hqp" / "benches" / "data"
    if not p.is_dir():
        raise CliError(
            f"HQP benchmark corpus not found at {p}; run from a source checkout, "
            "set CONTACTGYM_HQP_CORPUS, or leave hqp out of --suites"
        )
    return p


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _rustc_version() -> str | None:
    try:
        out = subprocess.run(["rustc", "--version"], capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def machine_info() -> dict:
    """Description of the machine the benchmark ran on."""
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "rustc": _rustc_version(),
        "contactgym": contactgym.__version__,
    }


def run_bench(
    models: Sequence[str], seconds: float, note: Callable[[str], None], suites: Sequence[str] = DEFAULT_SUITES,
    episodes: int = 20,
) -> dict:
    """Runs the benchmark ``suites`` (the dynamics one on every model); returns
    the DESIGN.md JSON object.

    ``note`` receives human-readable remarks (skipped models); they never go to
    the JSON output. Raises CliError for an unknown model, a bad URDF or an
    unreadable corpus.
    """
    results: list[dict] = []
    try:
        if "dynamics" in suites:
            for spec in models:
                if spec == "talos_reduced" and talos_urdf() is None:
                    note("skipping talos_reduced: the example-robot-data package is not installed")
                    continue
                label, path = resolve_model(spec)
                results.extend(_core.bench_dynamics(str(path), label, seconds))
        if "hqp" in suites:
            corpus = hqp_corpus_dir()
            found = _core.bench_hqp(str(corpus), seconds)
            if not found:
                note(f"the HQP corpus {corpus} holds no *.json problem")
            results.extend(found)
        if "controller" in suites:
            results.extend(_core.bench_controller(str(humanoid_urdf()), str(profile_file("humanoid")), "humanoid", "a", seconds))
            talos = talos_urdf()
            if talos is None:
                note("skipping controller stack (b): the example-robot-data package is not installed")
            else:
                profile = profile_file("talos_reduced")
                results.extend(_core.bench_controller(str(talos), str(profile), "talos_reduced", "b", seconds))
            results.extend(_core.bench_robustness(seconds))
        if "closed_loop" in suites:
            from contactgym.bench_envs import bench_closed_loop

            results.extend(bench_closed_loop(seconds))
        if "envs" in suites:
            from contactgym.bench_envs import bench_envs

            results.extend(bench_envs(seconds))
        if "ticks" in suites:
            from contactgym.bench_envs import bench_ticks

            results.extend(bench_ticks(episodes))
    except (ValueError, RuntimeError) as e:
        raise CliError(str(e)) from e
    return {"machine": machine_info(), "results": results}


def _size_str(size: dict) -> str:
    return " ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in size.items())


def format_table(report: dict) -> str:
    """The benchmark report as an aligned text table."""
    m = report["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['usable_cores']}/{m['cores']} cores, Python {m['python']}, "
        f"{m['rustc'] or 'rustc unknown'}, contactgym {m['contactgym']}",
        "",
    ]
    rows = [("name", "model", "size", "mean µs", "median µs", "p99 µs", "max µs", "n", "per_s", "rtf")]
    for r in report["results"]:
        rows.append(
            (
                r["name"],
                r["model"],
                _size_str(r["size"]),
                f"{r['mean_us']:.2f}",
                f"{r['median_us']:.2f}",
                f"{r['p99_us']:.2f}",
                f"{r['max_us']:.2f}" if "max_us" in r else "",
                str(r["n"]),
                f"{r['per_s']:.1f}" if "per_s" in r else "",
                f"{r['rtf']:.2f}" if "rtf" in r else "",
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    for k, row in enumerate(rows):
        cells = [c.ljust(w) if i < 3 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))]
        lines.append("  ".join(cells).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def add_parser(sub) -> None:
    bench = sub.add_parser("bench", help="time the Rust algorithms and the HQP solvers (µs per call)")
    bench.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    bench.add_argument(
        "--seconds", type=float, default=1.0, help="minimum timed duration of each benchmark (default: 1.0)"
    )
    bench.add_argument(
        "--models",
        default=",".join(KNOWN_MODELS),
        help="comma-separated model names or URDF paths for the dynamics suite (default: "
        "humanoid,talos_reduced; talos_reduced is skipped with a note if example-robot-data is not installed)",
    )
    bench.add_argument(
        "--suites",
        default=",".join(DEFAULT_SUITES),
        help="comma-separated benchmark suites: dynamics (per model), hqp (the stored corpus), "
        "controller (the whole tick on stacks (a) and (b)), closed_loop (standing, on each engine), "
        "envs (one agent step of each environment), ticks (every controller tick of --episodes "
        "WallReach episodes, capture-point policy, on each engine); default: all but ticks",
    )
    bench.add_argument(
        "--episodes", type=int, default=20, help="WallReach episodes per engine of the ticks suite (default: 20)"
    )
    bench.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    suites = [x.strip() for x in args.suites.split(",") if x.strip()]
    unknown = [x for x in suites if x not in SUITES]
    if unknown or not suites:
        raise CliError(f"--suites takes a comma-separated subset of {','.join(SUITES)}, got {args.suites!r}")
    if "dynamics" in suites and not models:
        raise CliError("--models needs at least one model")
    if not (args.seconds > 0 and np.isfinite(args.seconds)):
        raise CliError(f"--seconds must be positive, got {args.seconds}")
    if args.episodes < 1:
        raise CliError(f"--episodes must be at least 1, got {args.episodes}")
    # Resolve every explicitly named model first so a typo fails before timing.
    if "dynamics" in suites:
        for spec in models:
            if spec != "talos_reduced":
                resolve_model(spec)
    if "hqp" in suites:
        hqp_corpus_dir()
    report = run_bench(
        models, args.seconds, note=lambda s: print(f"note: {s}", file=sys.stderr), suites=suites, episodes=args.episodes
    )
    if not report["results"]:
        raise CliError("no benchmark ran (every requested model was skipped)")
    if args.json:
        json.dump(report, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(format_table(report))
    return 0
