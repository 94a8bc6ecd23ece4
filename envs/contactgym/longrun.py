"""Long run (``contactgym longrun``): the humanoid stands for a long simulated time
under small random pushes, and nothing may drift.

The closed loop is a :class:`contactgym.Episode` on the flat floor at the
environments' rates (control 10 ms, physics 5 ms, self-collisions off, the
contact-force level first, the profile's armature). After ``settle`` s the CoM,
the soles' positions and the weight are the references. Then, every 3 to 5 s
(uniform), a push at the chest, horizontal in a uniform direction, of 20 to 60 N
for 0.1 s (an impulse of at most 6 N s, 0.1 m/s of CoM velocity on the 58 kg
robot). At the end of each interval, when the robot has had at least 2.9 s to
recover, the state "at rest" is averaged over its last 0.5 s.

Asserted bounds (:data:`BOUNDS`; a violation raises :class:`DriftError` naming the
quantity, the time and the value):

==========================  =======  ==================================================
quantity                    bound    what is measured
==========================  =======  ==================================================
``com_error_peak``          1 cm     largest CoM distance from its reference, any tick
``com_error_rest``          1 mm     CoM distance from its reference, at rest
``foot_slip``               1 cm     largest horizontal displacement of a sole frame
                                     from its reference, at rest
``force_error_rest``        1 %      simulated vertical force on the feet minus the
                                     weight, relative to the weight, at rest
``force_drift``             0.5 %    change of that force error since the first rest,
                                     relative to the weight
==========================  =======  ==================================================

Measured on rapier (seed 0): the peak CoM error is about 4 mm, the CoM at rest and
the feet's force within 1e-7 m and 1e-8 of the weight; the soles creep, about
1.5 mm per 1000 s of pushes (0.8 mm after 411 s), so the slip bound is the one an
hour comes near.

The episode must stay ``"running"`` throughout (no fall, divergence or controller failure).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from contactgym import _core
from contactgym.envs.geometry import GRAVITY
from contactgym.robot import humanoid_limbs, humanoid_model, humanoid_profile

#: The asserted bounds (see the module docstring): metres, or shares of the weight.
BOUNDS = {
    "com_error_peak": 0.01,
    "com_error_rest": 0.001,
    "foot_slip": 0.01,
    "force_error_rest": 0.01,
    "force_drift": 0.005,
}
#: Pushes: interval between onsets (s), force magnitude (N), duration (s), link.
PUSH_EVERY = (3.0, 5.0)
PUSH_FORCE = (20.0, 60.0)
PUSH_DURATION = 0.1
PUSH_LINK = "chest"
#: The span at the end of each interval over which the state at rest is averaged, s,
#: and the number of samples taken in it.
REST_SPAN = 0.5
REST_SAMPLES = 5


class DriftError(AssertionError):
    """A bound of :data:`BOUNDS` was exceeded, or the episode stopped running."""


@dataclass
class LongRunReport:
    """What a long run measured: the worst value of each bounded quantity, and when."""

    seconds: float
    physics: str
    pushes: int = 0
    worst: dict[str, float] = field(default_factory=lambda: {k: 0.0 for k in BOUNDS})
    worst_at: dict[str, float] = field(default_factory=lambda: {k: 0.0 for k in BOUNDS})
    wall_s: float = 0.0

    def as_dict(self) -> dict:
        """A JSON-ready summary, the bounds beside the worst values."""
        return dict(
            seconds=self.seconds, physics=self.physics, pushes=self.pushes, bounds=dict(BOUNDS),
            worst={k: float(f"{v:.3g}") for k, v in self.worst.items()},
            worst_at={k: round(v, 2) for k, v in self.worst_at.items()}, wall_s=round(self.wall_s, 1),
        )


class _LongRun:
    """One long run; see the module docstring."""

    def __init__(self, seconds: float, physics: str, seed: int, settle: float):
        self.model, self.profile, self.limbs = humanoid_model(), humanoid_profile(), humanoid_limbs()
        self.ep = _core.Episode(
            self.model, self.profile, control_dt=0.01, physics_dt=0.005, self_collisions=False, forces_first=True,
            armature=self.limbs.armature, record=True, robustness_every=1000, physics=physics,
        )
        self.rng = np.random.default_rng(seed)
        self.report = LongRunReport(seconds=seconds, physics=physics)
        self.weight = GRAVITY * self.model.mass
        self.run_for(settle)
        self.ep.clear_records()
        self.t0 = self.ep.time
        self.com0 = self.model.com(self.ep.q)
        self.soles0 = self.soles()
        self.force0: float | None = None

    def soles(self) -> np.ndarray:
        """Horizontal positions of the sole frames, ``(2, 2)``."""
        return np.array([self.model.frame_placement(self.ep.q, f)[1][:2] for f in self.limbs.foot_frames])

    def run_for(self, seconds: float) -> None:
        """Steps ``seconds`` of simulated time; the episode must keep running."""
        out = self.ep.step(int(round(seconds / self.ep.control_dt)))
        if out["status"] != "running":
            raise DriftError(f"t = {self.ep.time:.2f} s: the episode ended: {out['status']} ({out['status_detail']})")

    def record(self, key: str, value: float) -> None:
        """Keeps the worst ``value`` of ``key`` and checks it against its bound."""
        t = self.ep.time - self.t0
        if value > self.report.worst[key]:
            self.report.worst[key], self.report.worst_at[key] = value, t
        if value > BOUNDS[key]:
            raise DriftError(
                f"{self.report.physics}, t = {t:.2f} s after {self.report.pushes} pushes: {key} = {value:.4g} "
                f"exceeds its bound {BOUNDS[key]}"
            )

    def rest(self) -> None:
        """Runs the interval's last ``REST_SPAN`` s, sampling the state at rest."""
        com, force = [], []
        for _ in range(REST_SAMPLES):
            self.run_for(REST_SPAN / REST_SAMPLES)
            com.append(self.model.com(self.ep.q))
            forces = dict(self.ep.link_forces())
            force.append(sum(forces.get(link, 0.0) for link in self.limbs.foot_links))
        self.record("com_error_rest", float(np.linalg.norm(np.mean(com, axis=0) - self.com0)))
        self.record("foot_slip", float(np.max(np.linalg.norm(self.soles() - self.soles0, axis=1))))
        error = (float(np.mean(force)) - self.weight) / self.weight
        self.record("force_error_rest", abs(error))
        if self.force0 is None:
            self.force0 = error
        self.record("force_drift", abs(error - self.force0))

    def interval(self) -> None:
        """One push and the recovery until the next push."""
        gap = float(self.rng.uniform(*PUSH_EVERY))
        angle = float(self.rng.uniform(0.0, 2.0 * math.pi))
        magnitude = float(self.rng.uniform(*PUSH_FORCE))
        self.ep.push(PUSH_LINK, [magnitude * math.cos(angle), magnitude * math.sin(angle), 0.0], duration=PUSH_DURATION)
        self.report.pushes += 1
        self.run_for(gap - REST_SPAN)
        self.rest()
        com = self.ep.records()["com"]
        self.record("com_error_peak", float(np.max(np.linalg.norm(com - self.com0, axis=1))))
        self.ep.clear_records()

    def run(self) -> LongRunReport:
        t0 = time.perf_counter()
        while self.ep.time - self.t0 < self.report.seconds - 1e-9:
            self.interval()
        self.report.wall_s = time.perf_counter() - t0
        return self.report


def long_run(seconds: float = 3600.0, physics: str = "rapier", seed: int = 0, settle: float = 1.0) -> LongRunReport:
    """Stands ``seconds`` of simulated time (rounded up to whole push intervals)
    under random pushes on ``physics``; raises :class:`DriftError` when a bound of
    :data:`BOUNDS` is exceeded. An unknown ``physics`` is the library's ``ValueError``."""
    if not (math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"seconds must be > 0 (got {seconds})")
    return _LongRun(seconds, physics, seed, settle).run()
