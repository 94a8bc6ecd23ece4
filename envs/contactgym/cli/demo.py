"""``contactgym demo --env ID --policy BASELINE|MODEL.zip --video out.mp4|out.gif [--seed S] [--size WxH]``

Plays one episode headless with the renderer and writes the video (one frame
per decision). The policy is a baseline of :mod:`contactgym.baselines` or a
saved model, played as :class:`contactgym.evaluation.ModelPolicy` plays it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from contactgym import baselines, evaluation
from contactgym.cli._common import CliError


def add_parser(sub) -> None:
    demo = sub.add_parser("demo", help="play one episode headless and write a video (mp4, gif)")
    demo.add_argument("--env", default="contactgym/WallReach-v0")
    demo.add_argument("--policy", default="capture_point", help="a baseline name (contactgym.baselines) or a saved model (zip)")
    demo.add_argument("--algo", default=None, help="the model's algorithm (default: from its run's config.json)")
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--video", type=Path, required=True, help="output file: .mp4 (ffmpeg) or .gif")
    demo.add_argument("--size", default="640x480", help="frame size WxH (default 640x480)")
    demo.add_argument("--fps", type=float, default=None, help="video frame rate (default: the decision rate)")
    demo.add_argument("--reset-option", action="append", default=[], metavar="KEY=VALUE", help="a reset option (repeatable)")
    demo.set_defaults(func=run)


def _demo_policy(spec: str, algo: str | None, env_id: str):
    known = baselines.for_env(env_id)
    if spec in known:
        return baselines.make_baseline(spec, env_id)
    p = Path(spec)
    if not p.exists():
        raise CliError(f"--policy {spec!r} is neither a baseline of {env_id} ({', '.join(known) or 'none'}) nor a model file or RLlib checkpoint")
    return evaluation.load_policy(p, algo or evaluation.algo_of(p) or "ppo")


def run(args: argparse.Namespace) -> int:
    """Plays one episode with ``--policy`` and writes the rendered frames (one per decision)."""
    import gymnasium as gym
    import imageio.v2 as imageio

    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        raise CliError(f"--size must be WxH, e.g. 640x480 (got {args.size!r})") from None
    if args.video.suffix.lower() not in (".mp4", ".gif"):
        raise CliError(f"--video must end in .mp4 or .gif (got {args.video})")
    options = {}
    for kv in args.reset_option:
        k, _, v = kv.partition("=")
        try:
            options[k] = float(v)
        except ValueError:
            raise CliError(f"--reset-option {kv!r}: expected KEY=NUMBER") from None
    policy = _demo_policy(args.policy, args.algo, args.env)
    try:
        env = gym.make(args.env, render_mode="rgb_array", render_size=(w, h))
        obs, info = env.reset(seed=args.seed, options=options or None)
    except (ValueError, gym.error.Error) as e:
        raise CliError(str(e)) from None
    policy.reset()
    frames = [env.render()]
    total, outcome = 0.0, "time limit"
    while True:
        obs, r, terminated, truncated, info = env.step(policy(obs, env.unwrapped))
        total += r
        frames.append(env.render())
        if terminated or truncated:
            if info.get("success"):
                outcome = "success"
            elif info.get("fall"):
                outcome = f"fall ({info['fall']})"
            break
    env.close()
    fps = args.fps or env.unwrapped.decision_hz
    args.video.parent.mkdir(parents=True, exist_ok=True)
    if args.video.suffix.lower() == ".gif":
        imageio.mimsave(args.video, frames, duration=1000.0 / fps, loop=0)
    else:
        imageio.mimsave(args.video, frames, fps=fps, macro_block_size=1)
    print(f"{args.env} seed {args.seed}, policy {args.policy}: {len(frames) - 1} steps, return {total:.2f}, {outcome}; "
          f"{len(frames)} frames written to {args.video}")
    return 0
