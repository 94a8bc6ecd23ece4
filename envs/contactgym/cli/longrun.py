"""``contactgym longrun [--seconds S] [--physics NAME] [--seed N] [--json]``

The humanoid stands ``--seconds`` of simulated time (default 3600) on ``--physics``
(default ``rapier``; any name is passed to the library, which rejects an unknown
engine) under small random pushes every 3 to 5 s, and the CoM error, the foot slip
and the contact-force drift stay within their bounds (see :mod:`contactgym.longrun`).
Prints the worst value of each quantity beside its bound (``--json``: one JSON
object); an exceeded bound is an error naming the quantity and the time.
"""

from __future__ import annotations

import argparse
import json

from contactgym.cli._common import CliError


def add_parser(sub) -> None:
    lr = sub.add_parser("longrun", help="hours of simulated standing under small pushes; drift bounds asserted")
    lr.add_argument("--seconds", type=float, default=3600.0, help="simulated seconds (default 3600)")
    lr.add_argument("--physics", default="rapier", help="physics engine (default rapier)")
    lr.add_argument("--seed", type=int, default=0, help="seed of the pushes (default 0)")
    lr.add_argument("--json", action="store_true", help="print one JSON object")
    lr.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from contactgym.longrun import DriftError, long_run

    try:
        report = long_run(args.seconds, physics=args.physics, seed=args.seed).as_dict()
    except (DriftError, ValueError) as e:
        raise CliError(str(e)) from e
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{report['seconds']:g} s on {report['physics']}, {report['pushes']} pushes, {report['wall_s']} s of wall time")
    for k, bound in report["bounds"].items():
        print(f"  {k:<18} worst {report['worst'][k]:<10.3g} at t = {report['worst_at'][k]:<8} bound {bound}")
    return 0
