"""Experiment A of Saab et al. (VII-B): the head swing on 4 cm squares, with and
without the right-gripper contact (paper Figs. 4 and 6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from contactgym.envs import SwingEnv
from contactgym.envs.base import contact_slot
from contactgym.report._common import _plt


SWING_CASES = (("2pt-low", 0.3, False), ("2pt-medium", 0.56, False), ("3pt-medium", 0.56, True), ("3pt-high", 0.9, True))
#: Experiment A: the hand contact is made during this lead before the swing starts (every case waits it).
SWING_LEAD = 3.0
#: The saturation share is measured from this long after the swing starts (the start transient excluded).
SWING_TRANSIENT = 1.5
#: Sampling rate of experiment A: one env step per chunk of the head reference (2 ticks of 10 ms).
SWING_SAMPLE_HZ = 50.0
#: A ZMP within this distance of the square's front or back edge is saturated, m.
SATURATION_TOL = 5e-4


def feet_zmp(ctrl) -> np.ndarray | None:
    """The ZMP of the feet's contact forces (controller): the centre of pressure
    ``sum_i f_i p_i / sum_i f_i`` of the normal forces at the feet's contact
    vertices, eq. (41) of Saab et al. Without the hand contact it is the robot's
    ZMP; with it, it is the point Fig. 4 of the paper tracks on the feet's
    squares while the hand carries the rest of the load. ``None`` when the feet
    carry no force."""
    p, f = np.zeros(3), 0.0
    for name, verts, forces in zip(ctrl.contact_names, ctrl.vertex_positions, ctrl.normal_forces):
        if contact_slot(name) in (0, 1):
            p += np.asarray(forces) @ np.asarray(verts)
            f += float(np.sum(forces))
    return p / f if f > 1e-6 else None


def saturation_share(zmp_x: np.ndarray, half: float, tol: float = SATURATION_TOL, side: int = 0) -> float:
    """Share of the samples with the ZMP (x, from the squares' centre) within
    ``tol`` of the front (``side`` 1), back (-1) or either (0) edge of a support
    of half-length ``half``: the contact constraint (38) of the feet is
    saturated there."""
    x = np.abs(zmp_x) if side == 0 else side * np.asarray(zmp_x)
    return float(np.mean(x >= half - tol))


def run_swing_case(freq: float, hand: bool, duration: float, seed: int = 0) -> dict:
    """One case of experiment A: ``SWING_LEAD`` s standing (the right gripper
    reaching the table and making contact if ``hand``), then ``duration`` s of
    head swing at ``freq`` Hz. Sampled every chunk of the head reference (20 ms):
    the feet's ZMP x from the squares' centre (:func:`feet_zmp`) and the head's
    tracking error (mean over the window is ``head_error``, m); per tick: the
    controller's tick time. ``hand_slip`` is the pad's horizontal displacement
    from its touch to the end, m. Per sample also the hand's normal force in the
    controller (``hand_force``, N) and the CoM's x from the squares' centre
    (``com_x``, m); ``fall_at`` is the time of a fall (since the swing started)."""
    env = SwingEnv(decision_hz=SWING_SAMPLE_HZ, time_limit=SWING_LEAD + duration + 1.0)
    env.reset(seed=seed, options={"frequency": freq, "amplitude": 0.05, "swing_start": SWING_LEAD})
    q = env.episode.q
    centre = 0.5 * (env.model.frame_placement(q, "l_sole")[1][0] + env.model.frame_placement(q, "r_sole")[1][0])
    rows, fall, touch, pad0, info = [], None, None, None, {}
    for k in range(int(round((SWING_LEAD + duration) * env.decision_hz))):
        _, _, term, _, info = env.step(1 if (hand and k == 0) else 0)
        if hand and touch is None and "r_hand" in info["contacts"]:
            touch, pad0 = info["time"], _pad(env)
        ctrl = env.episode.last_control()
        z = feet_zmp(ctrl)
        hand_force = sum(float(np.sum(f)) for n, f in zip(ctrl.contact_names, ctrl.normal_forces) if contact_slot(n) not in (0, 1))
        com_x = env.model.com(env.episode.q)[0] - centre
        rows.append((info["time"] - SWING_LEAD, np.nan if z is None else z[0] - centre, info["head_error"], hand_force, com_x))
        if term:
            fall = info["fall"]
            break
    t, zx, head_err, hand_force, com_x = np.array(rows).T
    half = 0.5 * env.support_size
    window = (t >= SWING_TRANSIENT) & np.isfinite(zx)
    rec = env.episode.records()
    slip = None if pad0 is None else float(np.linalg.norm((_pad(env) - pad0)[:2]))
    env.close()
    return dict(
        frequency=freq, hand=hand, t=t, zmp_x=zx, saturation=saturation_share(zx[window], half) if window.any() else float("nan"),
        head_error=float(np.mean(head_err[window])) if window.any() else float("nan"),
        saturation_front=saturation_share(zx[window], half, side=1) if window.any() else float("nan"),
        tick_t=rec["time"] - rec["time"][0] - SWING_LEAD, tick_us=rec["tick_time_us"].copy(), window_start=SWING_TRANSIENT,
        fall=fall, fall_at=float(t[-1]) if fall else None, hand_force=hand_force, com_x=com_x,
        hand_contact_at=None if touch is None else touch - SWING_LEAD, half_support=half,
        hand_in_contact=bool(hand and "r_hand" in info.get("contacts", ())), hand_slip=slip,
    )


def back_saturation_evidence(r: dict) -> dict:
    """Why a case with the hand falls backwards, from its samples after the swing
    starts: when the feet's ZMP first reaches the squares' back edge (``first_back``,
    s), the share of the back-saturated samples on which the hand carries under 1 N
    in the controller (``hand_idle``: the table ahead can only push, which does not
    hold a backward fall), the CoM's x from the squares' centre at the start and one
    second before the end (m, ``com_before_end``: the drift, not the fall itself),
    and the time of the fall."""
    swing = r["t"] >= 0
    back = swing & (r["zmp_x"] <= -(r["half_support"] - SATURATION_TOL))
    before = swing & (r["t"] <= r["t"][-1] - 1.0)
    return dict(
        first_back=float(r["t"][back][0]) if back.any() else None,
        hand_idle=float(np.mean(r["hand_force"][back] < 1.0)) if back.any() else float("nan"),
        com_start=float(r["com_x"][swing][0]), com_before_end=float(r["com_x"][before][-1]) if before.any() else float("nan"),
        fall_at=r["fall_at"],
    )


def _pad(env) -> np.ndarray:
    """The right gripper pad's position (world)."""
    return env.model.frame_placement(env.episode.q, "r_gripper_pad")[1]


def run_swing(duration: float, seed: int = 0) -> dict:
    """Experiment A, its four cases (:data:`SWING_CASES`, :func:`run_swing_case`)."""
    return {name: run_swing_case(freq, hand, duration, seed) for name, freq, hand in SWING_CASES}


def plot_swing(res: dict, out_dir: Path) -> list[str]:
    plt = _plt()
    fig, axes = plt.subplots(len(res), 1, figsize=(8, 2.2 * len(res)), sharex=True)
    for ax, (name, r) in zip(axes, res.items()):
        swing = r["t"] >= 0
        ax.plot(r["t"][swing], 100 * r["zmp_x"][swing], lw=1)
        for s in (-1, 1):
            ax.axhline(100 * s * r["half_support"], color="k", ls="--", lw=0.8)
        ax.axvline(r["window_start"], color="0.6", lw=0.8)
        ax.set_ylabel("feet ZMP x (cm)")
        ax.set_title(f"{name}: {r['frequency']} Hz, saturated {100 * r['saturation']:.1f} % of samples", fontsize=9)
    axes[-1].set_xlabel("time since the swing started (s)")
    fig.tight_layout()
    fig.savefig(out_dir / "a_zmp.png", dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 2.8))
    for name, r in res.items():
        swing = r["tick_t"] >= 0
        ax.plot(r["tick_t"][swing], r["tick_us"][swing] / 1000.0, lw=0.6, label=name)
    ax.set_yscale("log")
    ax.set_xlabel("time since the swing started (s)")
    ax.set_ylabel("controller tick (ms)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "a_tick_time.png", dpi=100)
    plt.close(fig)
    return ["a_zmp.png", "a_tick_time.png"]
