"""``contactgym report``: the experiments of seed 002 (Saab et al., section VII)
as scripted runs of the controller options in the closed loop, with figures
(PNG, matplotlib) and one Markdown report giving our numbers beside the
paper's.

* **A, swing** (VII-B): the head tracks ``x_c + 5 cm sin(2 pi f t)`` (gain 250)
  on 4 cm support squares under the ankles (:class:`SwingEnv`, the paper's stack
  and its departures), cases 2pt-low (0.3 Hz), 2pt-medium (0.56 Hz), 3pt-medium
  and 3pt-high (0.56 / 0.9 Hz with the right-gripper contact on a table, made
  before the swing). Figures: the ZMP x of the feet's contact forces against
  time (paper Fig. 4) and the controller's computation time per tick (Fig. 6).
* **B, armchair** (VII-C): look left and grasp the left armrest from 10 cm
  above, the same on the right, then lower the pelvis to the seat. Figures:
  normalized joint positions, vertical forces, CoM, robustness (Figs. 9-12).
* **C, reach the wall** (VII-D): a forward push throws the chest forward; with
  and without both grippers reaching the wall 1 m ahead through a point along
  its normal. Figures: CoM x with the feet's support band, robustness, vertical
  and tangent forces (Figs. 16-18).
* **D, seed 000's multi-contact motions** (Bouyarmane & Kheddar, Figs. 2-4): with
  the eq. 37 controller (``Episode(formulation="gauss")``, control 2 ms, physics
  1 ms, not through an environment), single and double support on the feet, then
  stances on the feet and one or two hands on supports. Figure: CoM, vertical
  forces and sole heights against time with the stance phases.

Each experiment (A-C) runs through the same environments as the agents (control
10 ms, physics 5 ms; see :mod:`contactgym.envs.base`), so its numbers are the
ones an agent sees. ``quick=True`` shortens every run (for tests).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from contactgym.envs import ArmchairEnv, SwingEnv, WallReachEnv
from contactgym.envs.base import FOOT_LINKS, contact_slot

#: The paper's figures quoted beside ours (seed 002, section VII).
PAPER = {
    "tick_ms": 20.0,  # "around 20 ms per control cycle on a typical 30-DOF robot"
}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# ---------------------------------------------------------------- A: swing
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
    vertices, eq. (41) of seed 002. Without the hand contact it is the robot's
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
    from its touch to the end, m."""
    env = SwingEnv(decision_hz=SWING_SAMPLE_HZ, time_limit=SWING_LEAD + duration + 1.0)
    env.reset(seed=seed, options={"frequency": freq, "amplitude": 0.05, "swing_start": SWING_LEAD})
    q = env.episode.q
    centre = 0.5 * (env.model.frame_placement(q, "l_sole")[1][0] + env.model.frame_placement(q, "r_sole")[1][0])
    rows, fall, touch, pad0, info = [], None, None, None, {}
    for k in range(int(round((SWING_LEAD + duration) * env.decision_hz))):
        _, _, term, _, info = env.step(1 if (hand and k == 0) else 0)
        if hand and touch is None and "r_hand" in info["contacts"]:
            touch, pad0 = info["time"], _pad(env)
        z = feet_zmp(env.episode.last_control())
        rows.append((info["time"] - SWING_LEAD, np.nan if z is None else z[0] - centre, info["head_error"]))
        if term:
            fall = info["fall"]
            break
    t, zx, head_err = np.array(rows).T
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
        fall=fall, hand_contact_at=None if touch is None else touch - SWING_LEAD, half_support=half,
        hand_in_contact=bool(hand and "r_hand" in info.get("contacts", ())), hand_slip=slip,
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


# ---------------------------------------------------------------- C: wall
def run_wall(duration: float, push: float = 220.0, distance: float = 1.0) -> dict:
    """Experiment C: the same push with and without the two hands reaching at once;
    per decision the CoM, the robustness, the feet's and hands' vertical and
    tangent forces (controller), and the times the CoM leaves the feet's support
    and balance is restored."""
    out = {}
    for name, action in (("without hands", 0), ("with both hands", 3)):
        env = WallReachEnv(time_limit=duration + 1.0)
        env.reset(seed=0, options={"push_force": push, "wall_distance": distance, "wall_yaw": 0.0, "wall_height": 2.0})
        toe = max(env.model.frame_placement(env.episode.q, f"{s}_sole")[1][0] for s in "lr") + 0.1
        heel = toe - 0.22
        rows = []
        info: dict = {}
        for k in range(int(round(duration * env.decision_hz))):
            _, _, term, _, info = env.step(action if k == 0 else 0)
            ctrl = env.episode.last_control()
            forces = {"feet": [0.0, 0.0], "hands": [0.0, 0.0]}
            for n, w in zip(ctrl.contact_names, ctrl.contact_wrenches):
                slot = contact_slot(n)
                key = "feet" if slot in (0, 1) else "hands"
                forces[key][0] += w[2]
                forces[key][1] += math.hypot(w[0], w[1])
            com = env.model.com(env.episode.q)
            rows.append((info["time"], com[0], ctrl.robustness, *forces["feet"], *forces["hands"]))
            if term:
                break
        a = np.array(rows)
        leaves = next((r[0] for r in rows if r[1] > toe), None)
        out[name] = dict(
            data=a, toe=toe, heel=heel, success=bool(info.get("success")), fall=info.get("fall"),
            leaves_support=leaves, restored=info["time"] if info.get("success") else None,
            touches=sum(info.get("touches", {}).values()),
        )
        env.close()
    return out


def plot_wall(res: dict, out_dir: Path) -> list[str]:
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for name, r in res.items():
        d = r["data"]
        axes[0].plot(d[:, 0], d[:, 1], label=name)
        axes[1].plot(d[:, 0], d[:, 2], label=name)
        if name == "with both hands":
            axes[2].plot(d[:, 0], d[:, 3], label="feet vertical")
            axes[2].plot(d[:, 0], d[:, 4], label="feet horizontal (tangent)")
            axes[2].plot(d[:, 0], d[:, 5], label="hands vertical (tangent to the wall)")
            axes[2].plot(d[:, 0], d[:, 6], label="hands horizontal (mostly the wall normal)")
    r = next(iter(res.values()))
    axes[0].axhspan(r["heel"], r["toe"], color="0.85", label="feet support")
    axes[0].set_ylabel("CoM x (m)")
    axes[1].set_ylabel("robustness (VI-C)")
    axes[2].set_ylabel("force (N)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_dir / "c_wall.png", dpi=100)
    plt.close(fig)
    return ["c_wall.png"]


# ---------------------------------------------------------------- B: armchair
#: Seed 002, VII-C: grasp times and seating time of Fig. 7 (s); after the left grasp
#: "nearly half of the weight is then supported by the arm"; at the end the weight is
#: shared "on the four contacts equally" (feet and grippers; no seat force is given).
PAPER_ARMCHAIR = {"left_grasp": 7.0, "right_grasp": 15.0, "seated": 19.0, "left_arm_share": 0.5, "final": "feet 50 %, armrests 50 %"}
#: The scripted sequence: decision time (s) -> ArmchairEnv action.
ARMCHAIR_PLAN = {0.0: 1, 2.0: 2, 4.0: 3}


def _armchair_row(env, info: dict) -> tuple:
    """One tick's numbers: time, the vertical (controller) forces on the feet, the
    armrests and the seat, the CoM and the robustness criterion."""
    shares = info["weight_shares"]
    com = env.model.com(env.episode.q)
    return (info["time"], *(env.weight * shares[k] for k in ("feet", "armrests", "seat")), *com, info["robustness"])


def _first(times: list, key) -> float | None:
    return next((t for t, v in times if key(v)), None)


def _limit_margins(env, lo: np.ndarray, hi: np.ndarray, effort: np.ndarray) -> tuple[float, float]:
    """The last tick's largest joint-limit overrun (rad, negative inside) and largest
    ``|tau| / tau_max`` of the applied torques."""
    q = np.asarray(env.episode.q[7:])
    overrun = max(float(np.max(lo - q)), float(np.max(q - hi)))
    return overrun, float(np.max(np.abs(env.episode.applied_tau) / effort))


def _failed_levels(ctrl) -> set[str]:
    """The constraint levels with a nonzero slack at an infeasible tick."""
    if ctrl.status == "ok":
        return set()
    return {n for n, s in zip(ctrl.level_names, ctrl.slacks) if s > 1e-6 and not n.startswith(("tasks", "damping"))}


def run_armchair(duration: float) -> dict:
    """Experiment B: grasp left (gaze first), grasp right, lower the pelvis
    (``ARMCHAIR_PLAN``), until seated or ``duration``, one decision per control
    tick (10 ms) so that every tick is checked. Per tick: the joint positions
    normalized by their limits (0 lower, 1 upper: Fig. 9), the vertical forces on
    feet, armrests and seat (Fig. 10), the CoM (Fig. 11), the robustness
    (Fig. 12); over the run, the largest joint-limit overrun (rad), the largest
    ``|tau| / tau_max``, the infeasible ticks and their levels; the times each
    hand holds and the robot sits, the left arm's weight share just before the
    right grasp; then 1 s more of the closed loop (``_armchair_after``)."""
    env = ArmchairEnv(time_limit=duration + 1.0, decision_hz=100.0)
    env.reset(seed=0, options={"chair_x": -0.30, "chair_y": 0.0, "chair_yaw": 0.0})
    lo, hi = env.model.position_limits()
    effort = env.model.effort_limits()
    plan = {int(round(t * env.decision_hz)): a for t, a in ARMCHAIR_PLAN.items()}
    rows, qs, events, margins, failed = [], [], [], [], []
    right_step = plan_step(plan, 2)
    left_share = None
    info: dict = {}
    for k in range(int(round(duration * env.decision_hz))):
        if k == right_step:
            left_share = info.get("forces", {}).get("l_hand", 0.0) / env.weight
        _, _, term, _, info = env.step(plan.get(k, 0))
        margins.append(_limit_margins(env, lo, hi, effort))
        failed.append(_failed_levels(env.episode.last_control()))
        rows.append(_armchair_row(env, info))
        qs.append((np.asarray(env.episode.q[7:]) - lo) / (hi - lo))
        events.append((info["time"], info))
        if term:
            break
    after = _armchair_after(env, ARMCHAIR_AFTER) if info.get("success") else None
    env.close()
    m = np.array(margins)
    return dict(
        data=np.array(rows), q=np.array(qs), joint_names=list(env.model.joint_names), success=bool(info.get("success")),
        after=after, fall=info.get("fall"), shares=info.get("weight_shares", {}), seated=info.get("seated", False),
        limit_overrun=float(m[:, 0].max()), torque_ratio=float(m[:, 1].max()), left_arm_share=left_share,
        infeasible_ticks=sum(1 for f in failed if f), infeasible_levels=sorted(set().union(*failed)), ticks=len(failed),
        left_grasp=_first(events, lambda i: "l_hand" in i["contacts"]),
        right_grasp=_first(events, lambda i: "r_hand" in i["contacts"]),
        seated_at=_first(events, lambda i: i["success"]),
        transitions=sorted(ARMCHAIR_PLAN),
    )


#: How long the closed loop keeps running once seated (s).
ARMCHAIR_AFTER = 1.0


def _armchair_after(env, duration: float) -> dict:
    """Runs the closed loop ``duration`` s past the seated step (the environment has
    terminated): the episode status, the weight shares and how far the pelvis sank."""
    z0 = float(env.episode.q[2])
    out = env.episode.step(int(round(duration / env.episode.control_dt)))
    return dict(duration=duration, status=out["status"], shares=env.weight_shares(), pelvis_drop=z0 - float(env.episode.q[2]))


def plan_step(plan: dict, action: int) -> int | None:
    """The decision index at which ``plan`` takes ``action``."""
    return next((k for k, a in plan.items() if a == action), None)


#: Joints of Fig. 9 (hips, ankles, chest, neck).
ARMCHAIR_JOINTS = ("l_hip_pitch", "r_hip_pitch", "l_ankle_pitch", "r_ankle_pitch", "chest_pitch", "chest_yaw", "head_yaw", "head_pitch", "l_shoulder_pitch", "l_elbow")


def plot_armchair(res: dict, out_dir: Path) -> list[str]:
    plt = _plt()
    d = res["data"]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for name in ARMCHAIR_JOINTS:
        axes[0].plot(d[:, 0], res["q"][:, res["joint_names"].index(name)], lw=0.8, label=name)
    axes[0].set_ylabel("joint (0 lower, 1 upper limit)")
    axes[0].legend(fontsize=6, ncol=5)
    for k, label in ((1, "feet"), (2, "armrests"), (3, "seat (thighs)")):
        axes[1].plot(d[:, 0], d[:, k], label=label)
    axes[1].set_ylabel("vertical force (N)")
    axes[1].legend(fontsize=7)
    for k, label in ((4, "x"), (5, "y"), (6, "z")):
        axes[2].plot(d[:, 0], d[:, k], label=label)
    axes[2].set_ylabel("CoM (m)")
    axes[2].legend(fontsize=7)
    axes[3].plot(d[:, 0], d[:, 7])
    axes[3].set_ylabel("robustness (VI-C)")
    axes[3].set_xlabel("time (s)")
    for ax in axes:
        for t in res["transitions"]:
            ax.axvline(t, color="0.6", lw=0.6)
    fig.tight_layout()
    fig.savefig(out_dir / "b_armchair.png", dpi=100)
    plt.close(fig)
    return ["b_armchair.png"]


def armchair_lines(chair: dict) -> list[str]:
    """Section B of the report: the outcome and our numbers beside the paper's."""
    p = PAPER_ARMCHAIR
    shares = ", ".join(f"{k} {100 * v:.0f} %" for k, v in chair["shares"].items())
    left = "n/a" if chair["left_arm_share"] is None else f"{100 * chair['left_arm_share']:.0f} %"
    a = chair["after"]
    d = chair["data"]
    lowering = d[:, 0] > max(ARMCHAIR_PLAN)
    rob = (d[~lowering, 7].min(), d[lowering, 7].min() if lowering.any() else float("nan"), d[-1, 7])
    after_label = f"{ARMCHAIR_AFTER:.0f} s later" if a is None else f"{a['duration']:.0f} s later ({a['status']})"
    after = "n/a" if a is None else ", ".join(f"{k} {100 * v:.0f} %" for k, v in a["shares"].items())
    return [
        f"Outcome: {'seated' if chair['success'] else 'not seated'}; fall: {chair['fall'] or 'no'}; "
        f"over {chair['ticks']} ticks, largest joint-limit overrun {1000 * chair['limit_overrun']:.1f} mrad, "
        f"largest |tau| / tau_max {chair['torque_ratio']:.3f}; {chair['infeasible_ticks']} infeasible ticks "
        f"({', '.join(chair['infeasible_levels']) or 'none'}).",
        "",
        "| | ours | the paper (HRP-2) |",
        "|---|---|---|",
        f"| left armrest held at | {_fmt(chair['left_grasp'])} | {p['left_grasp']:.0f} s |",
        f"| right armrest held at | {_fmt(chair['right_grasp'])} | {p['right_grasp']:.0f} s |",
        f"| seated at | {_fmt(chair['seated_at'])} | {p['seated']:.0f} s |",
        f"| left arm's share before the right grasp | {left} | nearly half |",
        f"| weight shares when seated | {shares} | {p['final']} (no seat force given) |",
        f"| {after_label} | {after} | |",
        f"| robustness (VI-C): smallest before / while lowering, at the end | {rob[0]:.1f} / {rob[1]:.1f}, {rob[2]:.1f} N "
        "| the least robust phase is the waist moving down |",
        "",
        "Shares: the controller's contact forces over m g (vertical: every surface touched is",
        "horizontal), the simulator confirming each contact touches. Departures from the paper:",
        "the seat contacts are under the thighs (on this robot they reach the seat before the",
        "pelvis box), point contacts with 16-generator cones; the standing stack's CoM task stays",
        "until the lowering (the paper has none; without it the robot falls while reaching), and",
        "the idle arm is held while the other reaches; the chest task is dropped when lowering,",
        "and the pelvis height follows a 1.5 s minimum-jerk profile (a step target unloaded the",
        "contacts: robustness 0); the sequence is about 3.5 times faster than the paper's.",
    ]


# ---------------------------------------------------------------- the report
def _fmt(x, unit="s", nd=2):
    return "never" if x is None else f"{x:.{nd}f} {unit}"


def run_report(out_dir: Path, quick: bool = False) -> dict:
    """Runs the three experiments, writes the figures and ``report.md`` into
    ``out_dir``; returns the numbers."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    swing = run_swing(4.0 if quick else 10.0)
    wall = run_wall(2.0 if quick else 4.0)
    chair = run_armchair(6.0 if quick else 8.0)
    multi = run_multicontact(quick)
    figs = plot_swing(swing, out_dir) + plot_wall(wall, out_dir) + plot_armchair(chair, out_dir)
    ticks = np.concatenate([r["tick_us"] for r in swing.values()])
    lines = [
        "# contactgym: the experiments of Saab et al. (seed 002, section VII)",
        "",
        "Generated by `contactgym report` (control 10 ms, physics 5 ms, rapier; the same",
        f"closed loop as the environments). Wall time {time.perf_counter() - t0:.0f} s.",
        "",
        "## A. Swing (Figs. 4 and 6)",
        "",
        "| case | frequency | hand contact at | feet ZMP saturated (share of samples) | head error (mean) | hand slip | tick (median) | fall |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in swing.items():
        sat = "n/a" if math.isnan(r["saturation"]) else f"{100 * r['saturation']:.1f} % ({100 * r['saturation_front']:.1f} % front)"
        slip = "-" if r["hand_slip"] is None else f"{100 * r['hand_slip']:.1f} cm"
        lines.append(
            f"| {name} | {r['frequency']} Hz | {_fmt(r['hand_contact_at'])} | {sat} | {1000 * r['head_error']:.1f} mm "
            f"| {slip} | {np.median(r['tick_us'][r['tick_t'] >= 0]) / 1000:.3f} ms | {r['fall'] or 'no'} |"
        )
    lines += [
        "",
        "The paper: no saturation at 0.3 Hz, saturation at 0.56 Hz, removed by the third contact.",
        "The stack is the paper's (contacts, forces, limits, head x at gain 250, damping) with the legs",
        "held by a posture task below the head (see `SwingEnv`); the hand contact (times from the swing's",
        f"start) is made during the {SWING_LEAD:.0f} s before it. The ZMP is that of the feet's contact forces",
        "(the robot's ZMP without the hand), relative to the ankles' midpoint; saturated = within",
        f"{1000 * SATURATION_TOL:.1f} mm of the 4 cm squares' front or back edge, from {SWING_TRANSIENT} s after",
        "the swing starts. Hand slip: the pad's horizontal displacement from its touch to the end.",
        "The paper's Fig. 3 has the 2pt-medium ZMP saturate at the front and at the back.",
        "Its Fig. 6: the tick's cost rises with the saturation (2pt-medium over 2pt-low) and with the third",
        "contact; compare the tick column.",
    ]
    if swing["3pt-high"]["fall"]:
        lines += [
            "",
            "3pt-high falls backwards here (the paper reports no fall): the ZMP saturates at the back edge, the CoM",
            "drifts behind the squares over a few periods while the hand, which the table can only push, carries",
            "no force; a hand friction of 0.2 to 0.4 in the controller (instead of 0.1) does not prevent it.",
        ]
    lines += [
        "",
        f"Controller time per tick over these runs: median {np.median(ticks) / 1000:.3f} ms, "
        f"mean {np.mean(ticks) / 1000:.3f} ms, p99 {np.percentile(ticks, 99) / 1000:.2f} ms "
        f"(the paper: about {PAPER['tick_ms']:.0f} ms).",
        "",
        "![ZMP](a_zmp.png)",
        "![tick time](a_tick_time.png)",
        "",
        "## B. Armchair (Figs. 9-12)",
        "",
        *armchair_lines(chair),
        "",
        "![armchair](b_armchair.png)",
        "",
        "## C. Reach the wall (Figs. 16-18)",
        "",
        "| run | CoM leaves the feet's support | balance restored | hand touches | fall |",
        "|---|---|---|---|---|",
    ]
    for name, r in wall.items():
        lines.append(f"| {name} | {_fmt(r['leaves_support'])} | {_fmt(r['restored'])} | {r['touches']} | {r['fall'] or 'no'} |")
    lines += ["", "![wall](c_wall.png)", ""]
    lines += multicontact_lines(multi)
    figs += plot_multicontact(multi, out_dir)
    (out_dir / "report.md").write_text("\n".join(lines))
    return dict(swing=swing, wall=wall, armchair=chair, multicontact=multi, figures=figs)


# ---------------------------------------------------------------- D: seed 000's multi-contact motions
MC_FOOT = dict(size=(0.22, 0.13), offset=[0.015, 0.0, 0.0], mu=0.7)  # the standing stack's sole contact
MC_LIFT = 0.05  # swing-foot height, m
MC_SINK = 0.002  # how far below where it was lifted from a foot is lowered again, m
MC_CHUNK = 10  # ticks between reference updates (20 ms)
#: The hand stance: two supports (20 x 20 cm tops 0.68 m high, near edges 0.16 m ahead
#: of the soles) under the two grippers' contact points, 4 cm onto each top. (At 0.72 m,
#: with the pad flat, the wrist pitch sits at its limit (1.047 rad): the pads land 1.5 cm
#: from the near edge, the palm's rear overhanging it, and a lifted pad cannot rise.)
MC_TOP, MC_EDGE, MC_HAND_X, MC_HAND_Y, MC_APPROACH = 0.68, 0.16, 0.20, 0.25, 0.12
MC_SCENE = 'name = "multicontact"\n[floor]\nfriction = 0.8\n' + "".join(
    f"[[table]]\nx = {MC_EDGE + 0.1}\ny = {y}\nyaw = 0.0\nheight = {MC_TOP}\ndepth = 0.2\nwidth = 0.2\nthickness = 0.04\n"
    "friction = 0.7\n" for y in (0.3, -0.3)
)
MC_CHEST_PRIORITY = 25  # the chest-upright task's priority once the hands are raised (below theirs, 20)
#: Pad orientation on a horizontal top (pad z down, into the top; pad x forward).
MC_PAD_ON_TOP = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def _smooth(s: float) -> float:
    """Smoothstep 3 s^2 - 2 s^3 on [0, 1]: zero velocity at both ends."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


#: The limbs the script lifts: (frame, contact name).
MC_LIMBS = {
    f"{side} {limb}": (f"{side[0]}_{frame}", f"{side[0]}_{limb}")
    for side in ("left", "right")
    for limb, frame in (("foot", "sole"), ("hand", "gripper_pad"))
}


def _mc_cycle(limb: str, stance: str, scale: float) -> list:
    """One limb's cycle: take its contact off and lift it by MC_LIFT, hold (``stance``
    carries the robot), then a foot is lowered and its contact put back, a hand reaches
    its support again (through MC_APPROACH above it; its contact made at the touch)."""
    side = limb.split()[0]
    back = [(f"lower the {limb}", 0.8 * scale, ("lower", limb)), (f"{limb} down", 0.5 * scale, ("put_down", limb))]
    if limb.endswith("hand"):
        back = [(f"{limb} down", 1.5, ("reach", side))]
    return [(f"lift the {limb}", 0.8 * scale, ("lift", limb)), (stance, 1.0 * scale, ("hold",))] + back


def _mc_plan(quick: bool) -> list:
    """The scripted stances, (label, duration s, action): double support, a
    single-support cycle on each foot (the CoM moved over the stance foot first), the
    CoM back to the centre; then both hands raised above two supports and put on them
    (feet and two hands), and a cycle of each hand (feet and one hand)."""
    k = 0.6 if quick else 1.0
    plan = [("double support", 0.5, ("hold",))]
    for side, other in (("right", "left"), ("left", "right")):
        plan.append((f"CoM over the {other} foot", 1.5 * k, ("com_to", other)))
        plan += _mc_cycle(f"{side} foot", f"single support on the {other} foot", k)
    plan += [
        ("CoM back to the centre", 1.0 * k, ("com_to", "centre")),
        ("raise the hands above the supports", 3.0, ("raise",)),
        ("hands above the supports", 0.5, ("hold",)),
        ("both hands onto the supports", 1.5, ("reach", "left", "right")),
        ("feet + two hands", 1.0 * k, ("hold",)),
    ]
    plan += _mc_cycle("left hand", "feet + right hand", k) + _mc_cycle("right hand", "feet + left hand", k)
    plan.append(("feet + two hands again", 1.0 * k, ("hold",)))
    return plan


class _MultiContact:
    """The scripted run of section D on an ``Episode`` with the eq. 37 controller."""

    def __init__(self):
        from contactgym import _core
        from contactgym.paths import humanoid_urdf

        self.model = _core.Model.from_urdf(str(humanoid_urdf()))
        self.ep = _core.Episode(self.model, formulation="gauss", compare_tangent=True, armature=1e-3, self_collisions=False)
        self.ep.reset(scene=MC_SCENE)
        q = self.ep.q
        self.pad = {s: self.model.frame_placement(q, f"{s[0]}_gripper_pad")[1] for s in ("left", "right")}
        self.sole = {s: self.model.frame_placement(q, f"{s[0]}_sole") for s in ("left", "right")}
        self.com0 = np.array(self.model.com(q))
        self.com_from = self.com0.copy()
        self.com_goal = self.com0.copy()
        self.base: dict = {}  # limb -> its frame's placement when lifted

    def _com_point(self, where: str) -> np.ndarray:
        """The CoM target: the start, or above the centre of a sole contact."""
        if where == "centre":
            return self.com0.copy()
        p = self.sole[where][1]
        return np.array([p[0] + MC_FOOT["offset"][0], p[1], self.com0[2]])

    def start(self, action: tuple) -> None:
        """Edits the stack at the start of a phase."""
        ep, kind = self.ep, action[0]
        if kind == "com_to":
            self.com_from, self.com_goal = self.com_goal, self._com_point(action[1])
        elif kind == "lift":
            frame, contact = MC_LIMBS[action[1]]
            ep.remove_contact(contact)
            self.base[action[1]] = R, p = self.model.frame_placement(ep.q, frame)
            ep.add_task(f"{action[1]} swing", "pose", priority=20, kp=100.0, frame=frame, target=p, rotation=R)
        elif kind == "put_down":
            frame, contact = MC_LIMBS[action[1]]
            ep.remove_task(f"{action[1]} swing")
            ep.add_contact(contact, frame, size=MC_FOOT["size"], offset=MC_FOOT["offset"], mu=MC_FOOT["mu"])
        elif kind == "raise":
            self._lower_chest()
            for side in ("left", "right"):
                ep.add_task(f"{side}_raise", "pose", priority=20, kp=60.0, frame=f"{side[0]}_gripper_pad",
                            target=self.pad[side], mask=[True, True, True, False, False, False])
        elif kind == "reach":
            for side in action[1:]:
                # A lifted hand is put down through where it was lifted to, MC_LIFT above the
                # top (MC_APPROACH above it, the wrist pitch at its limit, is not always reached).
                lifted = f"{side} hand swing" in ep.task_names
                ep.remove_task(f"{side} hand swing" if lifted else f"{side}_raise")
                ep.start_option("reach", frame=f"{side[0]}_gripper_pad", target=self._hand_point(side), rotation=MC_PAD_ON_TOP,
                                approach=MC_LIFT if lifted else MC_APPROACH, priority=20, timeout=3.0, contact=f"{side[0]}_hand",
                                size=(0.05, 0.05), mu=0.7)

    def _lower_chest(self) -> None:
        """Moves the standing stack's chest-upright task (priority 15) below the hands'
        tasks (20): with the chest held upright above them, the reach cannot keep the pad
        flat at the support's height (the wrist pitch is at its limit) and the pad lands
        at the support's near edge; the lifted pad's task is not met either."""
        R, p = self.model.frame_placement(self.ep.q, "chest")
        self.ep.remove_task("chest")
        self.ep.add_task("chest", "pose", priority=MC_CHEST_PRIORITY, kp=50.0, frame="chest", target=p, rotation=R,
                         mask=[False, False, False, True, True, True])

    @staticmethod
    def _hand_point(side: str) -> np.ndarray:
        return np.array([MC_HAND_X, MC_HAND_Y if side == "left" else -MC_HAND_Y, MC_TOP])

    def update(self, action: tuple, s: float) -> None:
        """References at the phase's progress ``s`` in [0, 1]."""
        kind = action[0]
        if kind == "com_to":
            self.ep.set_task_reference("com", target=self.com_from + _smooth(s) * (self.com_goal - self.com_from))
        elif kind in ("lift", "lower"):
            R, p = self.base[action[1]]
            # Lowered to MC_SINK below where it was lifted from, so that it touches before
            # its contact is put back (the pose task lags its reference).
            h = MC_LIFT * _smooth(s) if kind == "lift" else MC_LIFT - (MC_LIFT + MC_SINK) * _smooth(s)
            self.ep.set_task_reference(f"{action[1]} swing", target=p + np.array([0.0, 0.0, h]), rotation=R)
        elif kind == "raise":
            # Straight up to MC_APPROACH above the top, then forward over the contact point
            # (a straight line would catch the fingers on the support's near edge).
            up, fwd = _smooth(min(1.6 * s, 1.0)), _smooth(1.6 * s - 0.6)
            for side in ("left", "right"):
                a = self.pad[side]
                above = np.array([a[0], a[1], MC_TOP + MC_APPROACH])
                goal = self._hand_point(side) + np.array([0.0, 0.0, MC_APPROACH])
                self.ep.set_task_reference(f"{side}_raise", target=a + up * (above - a) + fwd * (goal - above))

    def sample(self) -> tuple:
        """Time, CoM, the simulator's normal force on each foot and each hand, the sole and
        pad heights."""
        from contactgym.envs.base import HAND_LINKS

        q = self.ep.q
        forces = dict(self.ep.link_forces())
        feet = [forces.get(link, 0.0) for link in FOOT_LINKS]
        hands = [sum(forces.get(link, 0.0) for link in HAND_LINKS[s]) for s in ("left", "right")]
        heights = [self.model.frame_placement(q, f"{s}_{f}")[1][2] for f in ("sole", "gripper_pad") for s in "lr"]
        return (self.ep.time, *self.model.com(q), *feet, *hands, *heights)


def run_multicontact(quick: bool = False) -> dict:
    """Section D: the stances of :func:`_mc_plan` with the eq. 37 controller
    (Bouyarmane & Kheddar, quaternion chart; ``Episode(formulation="gauss")``),
    control 2 ms / physics 1 ms. Every MC_CHUNK ticks: time, CoM, the simulator's
    normal force on each foot and hand, the sole heights (``data`` columns); the
    phases with the controller's contacts at their end; per tick the
    largest torque / acceleration difference to the tangent controller solved on
    the same state, and the eq. 37 tick times."""
    mc = _MultiContact()
    rows, phases = [], []
    wall = time.perf_counter()
    for label, duration, action in _mc_plan(quick):
        t0 = mc.ep.time
        mc.start(action)
        n = int(round(duration / mc.ep.control_dt))
        for k in range(0, n, MC_CHUNK):
            mc.update(action, (k + MC_CHUNK) / n)
            mc.ep.step(min(MC_CHUNK, n - k))
            rows.append(mc.sample())
            if mc.ep.status != "running":
                break
        phases.append((label, t0, mc.ep.time, sorted(mc.ep.contact_names)))
        if mc.ep.status != "running":
            break
    rec = mc.ep.records()
    return dict(
        data=np.array(rows), phases=phases, status=mc.ep.status, detail=mc.ep.status_detail,
        tau_gap=rec["tau_gap"], qdd_gap=rec["qdd_gap"], tick_us=rec["tick_time_us"], ctrl_status=rec["status"],
        weight=mc.model.mass * 9.81, wall_s=time.perf_counter() - wall,
        soles={s: mc.sole[s][1] + np.array([MC_FOOT["offset"][0], 0.0, 0.0]) for s in mc.sole}, half=(0.11, 0.065), top=MC_TOP,
    )


MC_AGREE_TAU = 1e-6  # N m: a tick's eq. 37 and tangent torques "agree" within this


MC_ON_TOP = 0.01  # m: a pad within this of its support's top is on it
MC_OFF = 0.03  # m: a lifted pad this far above its top is off it


def multicontact_checks(res: dict) -> list:
    """What each stance achieved, from the simulator (``data`` columns: t, CoM xyz,
    left/right foot and left/right hand normal force, left/right sole and pad height):
    single support: the lifted foot's largest force, its sole height at the end, the
    stance foot's share of the weight, the CoM over the stance sole; a limb put down:
    its force at the end (and a hand's pad on its top); a stance on the hands, at its
    end: the controller's contacts, each hand's force, whether the supporting pads are
    on their tops and, with one hand, how high the free pad is above its top. Each
    entry's ``ok`` says whether the stance was achieved."""
    d = res["data"]
    out = []
    for label, t0, t1, contacts in res["phases"]:
        rows = d[(d[:, 0] > t0 + 1e-9) & (d[:, 0] <= t1 + 1e-9)]
        pads = rows[-1, 10:12] - res["top"]
        if label.startswith("single support"):
            k = 0 if label.endswith("left foot") else 1
            c, (hx, hy), s = rows[-1, 1:3], res["half"], res["soles"]["left" if k == 0 else "right"]
            e = dict(label=label, lifted_force=float(rows[:, 5 - k].max()), lifted_height=float(rows[-1, 9 - k]),
                     stance_share=float(rows[-1, 4 + k] / res["weight"]),
                     com_inside=bool(abs(c[0] - s[0]) <= hx and abs(c[1] - s[1]) <= hy))
            e["ok"] = e["lifted_force"] == 0.0 and e["com_inside"]
        elif label.endswith(" down"):
            limb = label[: -len(" down")]
            col = {"left foot": 4, "right foot": 5, "left hand": 6, "right hand": 7}[limb]
            e = dict(label=label, down_force=float(rows[-1, col]))
            e["ok"] = e["down_force"] >= 10.0 and (limb.endswith("foot") or abs(pads[col - 6]) <= MC_ON_TOP)
        elif label.startswith("feet + "):
            support = [i for i, s in enumerate(("left", "right")) if "two" in label or s in label]
            e = dict(label=label, contacts=contacts, hand_forces=rows[-1, 6:8].tolist(), pads_above_top=pads.tolist())
            e["ok"] = all(abs(pads[i]) <= MC_ON_TOP and rows[-1, 6 + i] > 0.0 for i in support)
            if len(support) == 1:
                e["ok"] = e["ok"] and pads[1 - support[0]] >= MC_OFF and rows[-1, 7 - support[0]] == 0.0
        else:
            continue
        out.append(e)
    return out


def plot_multicontact(res: dict, out_dir: Path) -> list[str]:
    plt = _plt()
    d = res["data"]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(d[:, 0], d[:, 1], label="CoM x")
    axes[0].plot(d[:, 0], d[:, 2], label="CoM y")
    for s, ls in (("left", "--"), ("right", ":")):
        axes[0].axhline(res["soles"][s][1], color="k", ls=ls, lw=0.8, label=f"{s} sole centre y")
    axes[0].set_ylabel("CoM (m)")
    axes[1].plot(d[:, 0], d[:, 4], label="left foot")
    axes[1].plot(d[:, 0], d[:, 5], label="right foot")
    axes[1].plot(d[:, 0], d[:, 6], label="left hand")
    axes[1].plot(d[:, 0], d[:, 7], label="right hand")
    axes[1].axhline(res["weight"], color="k", lw=0.8, label="weight")
    axes[1].set_ylabel("vertical force (N)")
    axes[2].plot(d[:, 0], 100 * d[:, 8], label="left sole")
    axes[2].plot(d[:, 0], 100 * d[:, 9], label="right sole")
    for k, side in ((10, "left"), (11, "right")):
        axes[2].plot(d[:, 0], 100 * (d[:, k] - res["top"]), ls="--", label=f"{side} pad - support top")
    axes[2].set_ylim(-5, 15)
    axes[2].set_ylabel("height (cm)")
    axes[2].set_xlabel("time (s)")
    for i, (label, t0, t1, _) in enumerate(res["phases"]):
        for ax in axes:
            if label.startswith(("lift", "lower", "single support")) or (label.startswith("feet + ") and "two" not in label):
                ax.axvspan(t0, t1, color="0.9", lw=0)
        axes[0].text(0.5 * (t0 + t1), axes[0].get_ylim()[1], str(i + 1), ha="center", va="top", fontsize=7)
    for ax in axes:
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out_dir / "d_multicontact.png", dpi=100)
    plt.close(fig)
    return ["d_multicontact.png"]


def multicontact_lines(res: dict) -> list[str]:
    """Section D of the report."""
    tau, qdd, tick = res["tau_gap"], res["qdd_gap"], res["tick_us"]
    lines = [
        "## D. Seed 000's multi-contact motions (Bouyarmane & Kheddar, Figs. 2-4)",
        "",
        "The controller's stack solved every tick on the paper's coordinates (eq. 37, unit-quaternion",
        "chart, equation of motion (35) and chart constraint (30) as the first level:",
        '`Episode(formulation="gauss")`), its torques played by rapier (control 2 ms, physics 1 ms,',
        f"armature 1e-3 x effort, no self-collisions as in the environments). Outcome: {res['status']}.",
        "Phases (shaded in the figure: a foot or a hand lifted):",
        "",
        "| # | phase | from | to | controller contacts at the end |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| {i + 1} | {label} | {t0:.2f} s | {t1:.2f} s | {', '.join(c)} |" for i, (label, t0, t1, c) in enumerate(res["phases"])]
    lines += ["", "| single support | lifted foot's largest normal force | lifted sole height | stance foot's share of the weight | CoM over the stance sole |",
              "|---|---|---|---|---|"]
    for c in multicontact_checks(res):
        if "lifted_force" in c:
            lines.append(f"| {c['label']} | {c['lifted_force']:.1f} N | {100 * c['lifted_height']:.1f} cm | "
                         f"{100 * c['stance_share']:.1f} % | {'yes' if c['com_inside'] else 'no'} |")
    checks = multicontact_checks(res)
    lines += ["", "| stance on the hands (at its end) | controller contacts | left hand | right hand | pads above their tops (l, r) | achieved |",
              "|---|---|---|---|---|---|"]
    for c in checks:
        if "hand_forces" in c:
            z = ", ".join(f"{100 * x:+.1f} cm" for x in c["pads_above_top"])
            lines.append(f"| {c['label']} | {', '.join(c['contacts'])} | {c['hand_forces'][0]:.0f} N | {c['hand_forces'][1]:.0f} N | "
                         f"{z} | {'yes' if c['ok'] else 'no'} |")
    lines += [
        "",
        "Put down again (normal force at the end of the phase): "
        + ", ".join(f"{c['label'][: -len(' down')]} {c['down_force']:.0f} N" for c in checks if "down_force" in c) + ".",
        "",
        f"eq. 37 against the tangent controller on the same states (its stack solved again every tick): "
        f"torques within {MC_AGREE_TAU:g} N m on {100 * np.mean(tau <= MC_AGREE_TAU):.1f} % of {len(tau)} ticks "
        f"(median {np.median(tau):.1e} N m), largest difference {tau.max():.1f} N m; accelerations: median "
        f"{np.median(qdd):.1e}, within 1e-6 on {100 * np.mean(qdd <= 1e-6):.2f} % of the ticks, largest {qdd.max():.1e}. "
        "The large torque differences come in bursts on the ticks where",
        "the native active-set solver changes many active constraints (100-200 changes in one solve): the two solvers",
        "(one per formulation, each warm-started on its own history) then return different contact forces.",
        "",
        f"eq. 37 controller tick: median {np.median(tick) / 1000:.3f} ms, p99 {np.percentile(tick, 99) / 1000:.2f} ms "
        "(the paper: about 7 ms per 1 ms step on a 3 GHz Pentium IV; ours allocates its matrices every tick;",
        "its p99 comes from the ticks with many active-set changes).",
        "",
        "The hands: the paper's handstand is not attempted (getting onto the hands takes a kick-up these",
        "scripted tasks do not do; whether this humanoid's limits, 30 N m wrists and 80 N m elbows for 58 kg,",
        "would hold one was not checked). The stances on the hands are taken with the feet down, the grippers",
        f"on two supports {MC_TOP:.2f} m high ahead of the hands (the closest multi-contact stance with hands). The hands",
        "are first raised above the supports by a position task (a straight reach catches the fingers on the",
        "supports' edge), then put on them by reach options (contact at the touch); each hand is then lifted",
        "5 cm (its contact removed, a pose task) and put back by a reach. Once the hands are raised the chest's",
        f"upright task goes below the hands' tasks (priority {MC_CHEST_PRIORITY}, under 20), so the torso may lean: held",
        "upright above them, with the supports 0.72 m high, the wrist pitch sat at its limit with the pad flat,",
        "the pads landed 1.5 cm from the supports' near edge (the palm's rear overhanging it) and a lifted pad",
        "pressed on or slid off its top instead of rising.",
        "",
        "Not achieved: " + (", ".join(c["label"] for c in checks if not c["ok"]) or "none") + ". (A stance on the",
        f"hands is achieved when each supporting pad is within {100 * MC_ON_TOP:.0f} cm of its top and carries force and a",
        f"free pad is {100 * MC_OFF:.0f} cm above its top carrying none; a put-down when the limb carries 10 N or more, a",
        "hand's pad on its top.)",
        "",
        "![multi-contact](d_multicontact.png)",
        "",
    ]
    return lines
