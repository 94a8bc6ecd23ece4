"""Soak test of the environments (``contactgym soak``): many steps of random valid
actions through many episodes, asserting at every step what must always hold.

For each environment id, one environment (``render_mode="rgb_array"``) takes
``steps`` steps of random actions among those :meth:`action_masks` allows. Each
reset draws its options at random: every option (the scene's ranges and the
environment's settings) is left to the environment's own draw, or set to its
lower edge, its upper edge, or a uniform value in between. Before a third of the
resets an invalid option (below or above its range, NaN, inf, a string, an
unknown name) is passed first, and must raise ``ValueError`` naming the option.
The first episode and a share ``render_fraction`` of the others render every step.

Checked at every step (a violation raises :class:`SoakFailure`, naming the
environment, the reset seed and the step):

* observations of the space's shape and dtype, finite and within its bounds; the
  robot's ``q``, ``v`` and the controller's torques finite (the observation clips
  and replaces non-finite values, so the state is checked before it does);
* rewards finite; ``info``'s numbers finite but for the entries of
  :data:`MAY_BE_INFINITE`, and not NaN but for :data:`NAN_WHEN_ENDED`;
  ``info["params"]`` the options given;
* the simulation does not diverge or produce non-finite values (``episode_status``
  ``"diverged"`` / ``"non_finite"``);
* every episode ends with a status: ``terminated`` with ``success`` or a ``fall``
  reason, or ``truncated`` by the time limit;
* rendered frames are ``(H, W, 3)`` ``uint8``;
* resident memory (``VmRSS``, after a garbage collection) after the run is at most
  ``rss_tolerance`` (5 %) above its value after the first ``baseline_steps`` (1000)
  steps (less memory is no leak: allocators return pages).

A Rust panic reaching Python (pyo3's ``PanicException``, a ``BaseException``) is not
caught: it ends the soak.
"""

from __future__ import annotations

import gc
import math
import time
from collections import Counter
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

import contactgym  # noqa: F401  (registers the environment ids)
from contactgym.envs import ENV_IDS

#: Episode statuses that mean the simulation itself failed.
BAD_EPISODE_STATUSES = ("diverged", "non_finite")
#: ``info`` entries that may be infinite, with the sign they may have: the support
#: margins are ``-inf`` without a support polygon under the robot; the robustness
#: criterion is ``+inf`` when the contact wrench cone is the whole wrench space (no
#: facet to be near: a foot tipped over while the wall holds a hand).
MAY_BE_INFINITE = {"com_margin": -1.0, "capture_point_margin": -1.0, "robustness": 1.0}
#: The one ``info`` entry that may be NaN, and only on the step where the episode
#: ended (``episode_status`` not ``"running"``): the episode stops at the tick that
#: ends it, before the step's last tick, the one that computes the criterion
#: (``robustness_every``), so the last tick's criterion is not computed.
NAN_WHEN_ENDED = "robustness"


class SoakFailure(AssertionError):
    """An invariant of the soak did not hold; the message names the environment,
    the reset seed and the step."""


def rss_kib() -> int:
    """Resident memory of this process after a garbage collection, KiB (``VmRSS`` of
    ``/proc/self/status``)."""
    gc.collect()
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


@dataclass
class SoakReport:
    """What a soak of one environment did."""

    env_id: str
    steps: int = 0
    episodes: int = 0
    #: How the finished episodes ended: ``success``, ``fall``, ``truncated``.
    endings: Counter = field(default_factory=Counter)
    #: Invalid reset options tried (each raised ``ValueError`` naming the option).
    rejected_options: int = 0
    #: Resets with an option at an edge of its range.
    edge_resets: int = 0
    rendered_frames: int = 0
    rss_baseline_kib: int = 0
    rss_end_kib: int = 0
    wall_s: float = 0.0

    @property
    def rss_change(self) -> float:
        """Relative change of resident memory from the baseline to the end."""
        return (self.rss_end_kib - self.rss_baseline_kib) / self.rss_baseline_kib

    def as_dict(self) -> dict:
        """A JSON-ready summary."""
        return dict(
            env_id=self.env_id, steps=self.steps, episodes=self.episodes, endings=dict(self.endings),
            rejected_options=self.rejected_options, edge_resets=self.edge_resets, rendered_frames=self.rendered_frames,
            rss_baseline_kib=self.rss_baseline_kib, rss_end_kib=self.rss_end_kib, rss_change=round(self.rss_change, 4),
            wall_s=round(self.wall_s, 1),
        )


def option_ranges(env) -> dict[str, tuple[float, float]]:
    """Every reset option of ``env`` (its scene's ranges and its settings) with its range."""
    return {**env.RANGES, **{k: rng for k, (rng, _) in env.SETTINGS.items()}}


def draw_options(rng: np.random.Generator, ranges: dict[str, tuple[float, float]]) -> dict[str, float]:
    """Random reset options: each left out (the environment draws it), at its lower
    edge, at its upper edge, or uniform inside, with equal chances."""
    options = {}
    for name, (lo, hi) in ranges.items():
        pick = rng.integers(4)
        if pick == 1:
            options[name] = lo
        elif pick == 2:
            options[name] = hi
        elif pick == 3:
            options[name] = float(rng.uniform(lo, hi))
    return options


def invalid_option(rng: np.random.Generator, ranges: dict[str, tuple[float, float]]) -> tuple[str, object]:
    """An invalid reset option ``(name, value)``: out of its range (just or far),
    non-finite, not a number, or an unknown name."""
    names = sorted(ranges)
    name = names[rng.integers(len(names))]
    lo, hi = ranges[name]
    width = hi - lo
    kind = rng.integers(7)
    if kind == 0:
        return name, lo - max(1e-9 * abs(lo), 1e-12) - width * float(rng.uniform(0, 2))
    if kind == 1:
        return name, hi + max(1e-9 * abs(hi), 1e-12) + width * float(rng.uniform(0, 2))
    if kind == 2:
        return name, float(rng.choice([1e300, -1e300]))
    if kind == 3:
        return name, float(rng.choice([math.nan, math.inf, -math.inf]))
    if kind == 4:
        return name, str(rng.choice(["", "fast", "1.0.0"]))
    if kind == 5:
        return name, None
    return f"{name}_typo", 0.5 * (lo + hi)


class _Soak:
    """One environment's soak; see the module docstring."""

    def __init__(self, env_id, steps, seed, render_fraction, baseline_steps, rss_tolerance, physics, max_episode_steps):
        self.env = gym.make(env_id, render_mode="rgb_array", physics=physics, max_episode_steps=max_episode_steps)
        self.base = self.env.unwrapped
        self.ranges = option_ranges(self.base)
        self.rng = np.random.default_rng(seed)
        self.steps, self.render_fraction = steps, render_fraction
        self.baseline_steps, self.rss_tolerance = min(baseline_steps, steps), rss_tolerance
        self.report = SoakReport(env_id)
        self.where = env_id

    def fail(self, what: str) -> None:
        raise SoakFailure(f"{self.where}: {what}")

    def reset(self) -> None:
        """A reset, after an invalid option a third of the time."""
        if self.rng.integers(3) == 0:
            name, value = invalid_option(self.rng, self.ranges)
            try:
                self.env.reset(seed=int(self.rng.integers(2**31)), options={name: value})
            except ValueError as e:
                if repr(name) not in str(e):
                    self.fail(f"the ValueError for reset option {name!r} = {value!r} does not name it: {e}")
            else:
                self.fail(f"reset option {name!r} = {value!r} was accepted")
            self.report.rejected_options += 1
        seed = int(self.rng.integers(2**31))
        options = draw_options(self.rng, self.ranges)
        self.where = f"{self.report.env_id}, reset(seed={seed}, options={options})"
        obs, info = self.env.reset(seed=seed, options=options)
        if any(options[k] in self.ranges[k] for k in options):
            self.report.edge_resets += 1
        for k, v in options.items():
            if info["params"][k] != v:
                self.fail(f"info['params'][{k!r}] = {info['params'][k]} but the option was {v}")
        self.rendering = self.report.episodes == 0 or self.rng.random() < self.render_fraction
        self.check(obs, 0.0, info)

    def check(self, obs, reward, info) -> None:
        """The per-step invariants of the module docstring."""
        space = self.env.observation_space
        if obs.shape != space.shape or obs.dtype != space.dtype:
            self.fail(f"observation of shape {obs.shape} and dtype {obs.dtype}, not {space.shape} {space.dtype}")
        if not (np.all(np.isfinite(obs)) and space.contains(obs)):
            self.fail(f"observation outside the space or not finite: {obs}")
        ep = self.base.episode
        for name, x in (("q", ep.q), ("v", ep.v), ("tau", ep.last_control().tau)):
            if not np.all(np.isfinite(x)):
                self.fail(f"non-finite {name}: {np.asarray(x)}")
        if not math.isfinite(reward):
            self.fail(f"reward {reward}")
        ended = info["episode_status"] != "running"
        for key, x in _numbers(info):
            if math.isnan(x) and ended and key == NAN_WHEN_ENDED:
                continue
            if math.isnan(x) or (math.isinf(x) and MAY_BE_INFINITE.get(key) != math.copysign(1.0, x)):
                self.fail(f"info[{key!r}] = {x}")
        if info["episode_status"] in BAD_EPISODE_STATUSES:
            self.fail(f"the simulation ended with {info['episode_status']!r}")
        if self.rendering:
            frame = self.env.render()
            h, w = self.base.render_size[1], self.base.render_size[0]
            if frame.shape != (h, w, 3) or frame.dtype != np.uint8:
                self.fail(f"frame of shape {frame.shape}, dtype {frame.dtype}")
            self.report.rendered_frames += 1

    def ending(self, terminated: bool, truncated: bool, info: dict) -> str:
        """The status an ended episode ends with (see the module docstring)."""
        if terminated:
            if info.get("success"):
                return "success"
            if isinstance(info.get("fall"), str) and info["fall"]:
                return "fall"
            self.fail(f"terminated without success or fall reason: {info}")
        return "truncated"

    def run(self) -> SoakReport:
        t0 = time.perf_counter()
        self.reset()
        for step in range(self.steps):
            masks = np.asarray(self.base.action_masks(), bool)
            if masks.shape != (self.env.action_space.n,) or not masks.any():
                self.fail(f"step {step}: action masks {masks}")
            action = int(self.rng.choice(np.flatnonzero(masks)))
            obs, reward, terminated, truncated, info = self.env.step(action)
            self.report.steps += 1
            self.check(obs, reward, info)
            if step + 1 == self.baseline_steps:
                self.report.rss_baseline_kib = rss_kib()
            if terminated or truncated:
                self.report.endings[self.ending(terminated, truncated, info)] += 1
                self.report.episodes += 1
                if step + 1 < self.steps:
                    self.reset()
        self.env.close()
        self.report.rss_end_kib = rss_kib()
        self.report.wall_s = time.perf_counter() - t0
        if self.report.rss_change > self.rss_tolerance:
            self.fail(
                f"resident memory {self.report.rss_end_kib} KiB after {self.steps} steps, "
                f"{100 * self.report.rss_change:+.1f} % from {self.report.rss_baseline_kib} KiB after "
                f"{self.baseline_steps} (tolerance {100 * self.rss_tolerance:.0f} %)"
            )
        return self.report


def _numbers(info: dict, prefix: str = ""):
    """``(dotted key, value)`` of every float in ``info`` (nested dicts included)."""
    for k, v in info.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _numbers(v, key + ".")
        elif isinstance(v, float):
            yield key, v


def soak(
    env_id: str,
    steps: int = 20_000,
    seed: int = 0,
    render_fraction: float = 0.1,
    baseline_steps: int = 1000,
    rss_tolerance: float = 0.05,
    physics: str = "rapier",
    max_episode_steps: int | None = None,
) -> SoakReport:
    """Soaks ``env_id`` for ``steps`` steps (see the module docstring); raises
    :class:`SoakFailure` on the first violated invariant. ``max_episode_steps``
    truncates the episodes earlier than the registered time limit (``None``: that limit)."""
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown environment {env_id!r}; expected one of {sorted(ENV_IDS)}")
    if steps < 1 or baseline_steps < 1:
        raise ValueError(f"steps ({steps}) and baseline_steps ({baseline_steps}) must be >= 1")
    return _Soak(env_id, steps, seed, render_fraction, baseline_steps, rss_tolerance, physics, max_episode_steps).run()
