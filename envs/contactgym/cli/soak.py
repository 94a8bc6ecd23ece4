"""``contactgym soak [--steps N] [--envs ID,ID] [--seed S] [--render-fraction F] [--physics NAME] [--json]``

Soaks each environment: ``--steps`` steps of random valid actions (default 20 000
per environment) through episodes whose reset options are drawn at random, edges
included, with invalid options tried and rejected, rendering on for a share of the
episodes, and every step's invariants and the resident memory checked (see
:mod:`contactgym.soak`). Prints one line per environment (``--json``: one JSON
object); a violated invariant is an error naming the environment, the reset and
what failed.
"""

from __future__ import annotations

import argparse
import json

from contactgym.cli._common import CliError
from contactgym.envs import ENV_IDS


def add_parser(sub) -> None:
    so = sub.add_parser("soak", help="random valid actions and reset options on every environment; invariants asserted")
    so.add_argument("--steps", type=int, default=20_000, help="steps per environment (default 20000)")
    so.add_argument("--envs", default=",".join(ENV_IDS), help="comma-separated environment ids (default: all)")
    so.add_argument("--seed", type=int, default=0, help="seed of the actions and reset draws (default 0)")
    so.add_argument("--render-fraction", type=float, default=0.1,
                    help="share of the episodes rendered at every step, besides the first (default 0.1)")
    so.add_argument("--baseline-steps", type=int, default=1000,
                    help="steps after which the resident memory is read as the baseline (default 1000)")
    so.add_argument("--physics", default="rapier", help="physics engine of the environments (default rapier)")
    so.add_argument("--json", action="store_true", help="print one JSON object instead of lines")
    so.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from contactgym.soak import SoakFailure, soak

    reports = []
    for env_id in [e for e in args.envs.split(",") if e]:
        try:
            r = soak(env_id, steps=args.steps, seed=args.seed, render_fraction=args.render_fraction,
                     baseline_steps=args.baseline_steps, physics=args.physics)
        except (SoakFailure, ValueError) as e:
            raise CliError(str(e)) from e
        reports.append(r.as_dict())
        if not args.json:
            d = reports[-1]
            print(f"{env_id}: {d['steps']} steps, {d['episodes']} episodes {d['endings']}, "
                  f"{d['rejected_options']} invalid options rejected, {d['edge_resets']} resets at a range edge, "
                  f"{d['rendered_frames']} frames; RSS {d['rss_baseline_kib']} -> {d['rss_end_kib']} KiB "
                  f"({100 * d['rss_change']:+.1f} %); {d['wall_s']} s", flush=True)
    if args.json:
        print(json.dumps({"soak": reports}))
    return 0
