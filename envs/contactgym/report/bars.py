"""Report section D, on the hands: the robot supported by its two hands with the feet
off the floor (parallel bars), with the eq. (37) controller of Bouyarmane & Kheddar
(Fig. 3's stances on the hands), and the attempt to lift one hand.

The supports are those of section D (:data:`~contactgym.report.multicontact.MC_SCENE`:
two 20 x 20 cm tops 0.64 m high, the pads 0.25 m either side of the midline). From the
stance on the feet and both hands the CoM moves over the hands' contact points, then
both feet leave the floor (contacts removed, pose tasks 5 cm up) and the hands carry
the weight. Lifting a hand needs the CoM over the other one, 0.25 m to the side; the
run ends with that move, and :func:`side_shift_evidence` says which limit stops it.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from contactgym.report._common import _plt
from contactgym.report.multicontact import MC_HAND_Y, MC_LIFT, MC_ON_TOP, MC_TOP, ScriptedStances, controller_forces, force_step, play

#: The stance held on the two hands, and the move that would free the right hand.
BARS_HOLD, BARS_SHIFT = "two hands, feet off the floor", "CoM toward the left hand"
#: Joints of this effort limit or less (N m) are left out of the evidence: the light
#: ones (on the humanoid the head, 20, and the grippers, 10), which the strict
#: hierarchy swings as reaction wheels (see section D), so their saturating is not
#: the support's limit.
BARS_LIGHT_EFFORT = 20.0
BARS_SATURATED = 0.99  # a torque at this fraction of its effort limit saturates it
BARS_AT_LIMIT = 2e-3  # rad: a joint this close to a position limit is at it


def _bars_plan() -> list:
    """The phases (label, duration s, action): the hands onto the supports as in
    section D, the CoM over them, the feet lifted, the hold, then the CoM toward the
    left hand (the move before lifting the right hand)."""
    return [
        ("double support", 0.5, ("hold",)),
        ("raise the hands above the supports", 3.0, ("raise",)),
        ("hands above the supports", 0.5, ("hold",)),
        ("both hands onto the supports", 1.5, ("reach", "left", "right")),
        ("feet + two hands", 1.0, ("hold",)),
        ("CoM over the hands", 2.0, ("com_to", "hands")),
        # On the hands the posture task holds the torso: the chest-upright task (priority
        # 25) kept there was infeasible (residual 4-5 rad/s^2) and the contact forces
        # stepped by up to 2.0 % of m g per tick (0.01 % without it).
        ("feet + two hands, CoM over them, chest task removed", 0.5, ("remove", "chest")),
        ("lift the feet", 1.0, ("lift", "left foot", "right foot")),
        (BARS_HOLD, 2.0, ("hold",)),
        (BARS_SHIFT, 3.0, ("com_to", "left hand")),
    ]


def run_bars() -> dict:
    """Plays :func:`_bars_plan` (control 2 ms, physics 1 ms, rapier). Returns the
    samples of :func:`~contactgym.report.multicontact.play` (``data``: t, CoM xyz,
    left/right foot and hand normal force, sole and pad heights), the phases, the
    joint positions and applied torques after every chunk (``q``, ``tau``), the
    controller's contact forces per tick, and the outcome."""
    mc = ScriptedStances()
    qs, taus = [], []

    def joints(m):
        qs.append(np.asarray(m.ep.q)[7:])
        taus.append(np.asarray(m.ep.applied_tau))

    wall = time.perf_counter()
    rows, phases = play(mc, _bars_plan(), on_chunk=joints)
    rec = mc.ep.records()
    forces, names = controller_forces(rec)
    lo, hi = mc.model.position_limits()
    return dict(
        data=np.array(rows), phases=phases, status=mc.ep.status, detail=mc.ep.status_detail,
        q=np.array(qs), tau=np.array(taus), joint_names=list(mc.model.joint_names),
        effort=np.asarray(mc.model.effort_limits()), lower=np.asarray(lo), upper=np.asarray(hi),
        ctrl_time=rec["time"], ctrl_forces=forces, ctrl_force_names=names, ctrl_status=rec["status"],
        weight=mc.model.mass * 9.81, wall_s=time.perf_counter() - wall,
    )


def _phase(res: dict, label: str) -> tuple[float, float, np.ndarray, list]:
    """Start, end, the sample indices and the controller's contacts at the end of the
    phase called ``label``."""
    t0, t1, contacts = [(a, b, c) for name, a, b, c in res["phases"] if name == label][0]
    t = res["data"][:, 0]
    return t0, t1, np.nonzero((t > t0 + 1e-9) & (t <= t1 + 1e-9))[0], contacts


def bars_checks(res: dict) -> dict:
    """The stance on the two hands (:data:`BARS_HOLD`), from the simulator over the
    whole stance: the feet's largest normal force and the soles' lowest height, the
    hands' mean share of the weight and each hand's lowest force, the pads' largest
    distance to their tops, the controller's contacts at its end and its largest
    per-tick contact-force step (fraction of m g). ``ok``: the feet carry nothing 4 cm
    or more above the floor, each pad stays on its top carrying 100 N or more, the
    hands carry the weight to 2 %."""
    t0, t1, idx, contacts = _phase(res, BARS_HOLD)
    d = res["data"][idx]
    e = dict(
        feet_force=float(d[:, 4:6].max()), sole_height=float(d[:, 8:10].min()),
        hands_share=float(d[:, 6:8].sum(axis=1).mean() / res["weight"]), hand_min=d[:, 6:8].min(axis=0).tolist(),
        pad_offset=float(np.abs(d[:, 10:12] - MC_TOP).max()), contacts=contacts, force_step=force_step(res, t0, t1),
        duration=t1 - t0,
    )
    e["ok"] = (e["feet_force"] == 0.0 and e["sole_height"] >= 0.8 * MC_LIFT and min(e["hand_min"]) >= 100.0
               and e["pad_offset"] <= MC_ON_TOP and abs(e["hands_share"] - 1.0) <= 0.02)
    return e


def side_shift_evidence(res: dict) -> dict:
    """What stops the CoM on its way over the left hand (:data:`BARS_SHIFT`), among
    the joints above :data:`BARS_LIGHT_EFFORT` (the limbs and the torso): the
    first to reach a position limit it was not at when the move started, and the
    first whose torque saturates, each with its time, the CoM's progress toward the
    hand then (a fraction of the 0.25 m) and ``held``, the share of the move's
    samples from then on where it is still at that limit; the CoM's largest
    progress, and how the run ended."""
    t0, t1, idx, _ = _phase(res, BARS_SHIFT)
    names, q, tau, eff = res["joint_names"], res["q"], res["tau"], res["effort"]
    limbs = eff > BARS_LIGHT_EFFORT
    gap = np.minimum(q - res["lower"], res["upper"] - q)
    fresh = limbs & (gap[idx[0] - 1] > BARS_AT_LIMIT)
    d = res["data"]
    progress = d[:, 2] / MC_HAND_Y
    out = dict(end=t1, status=res["status"], detail=res["detail"], largest_progress=float(progress[idx].max()))
    for key, hit in (("limit", (gap <= BARS_AT_LIMIT) & fresh), ("saturation", (np.abs(tau) / eff >= BARS_SATURATED) & limbs)):
        rows = [k for k in idx if hit[k].any()]
        if rows:
            k = rows[0]
            j = int(np.nonzero(hit[k])[0][0])
            after = [m for m in idx if m >= k]
            out[key] = dict(joint=names[j], at=float(d[k, 0]), progress=float(progress[k]), position=float(q[k, j]),
                            range=(float(res["lower"][j]), float(res["upper"][j])), torque=float(tau[k, j]), effort=float(eff[j]),
                            held=float(np.mean(hit[after, j])))
    return out


def plot_bars(res: dict, out_dir: Path) -> list[str]:
    plt = _plt()
    d, ev = res["data"], side_shift_evidence(res)
    t = d[:, 0]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for k, name in enumerate(("left foot", "right foot", "left hand", "right hand")):
        axes[0].plot(t, d[:, 4 + k], label=name)
    axes[0].axhline(res["weight"], color="k", lw=0.8, label="weight")
    axes[0].set_ylim(-20, 2 * res["weight"])  # rapier's spikes as the feet leave the floor go beyond
    axes[0].set_ylabel("vertical force (N)")
    axes[1].plot(t, 100 * d[:, 2], label="CoM y")
    axes[1].plot(t, 100 * d[:, 8], label="left sole height")
    axes[1].plot(t, 100 * d[:, 9], label="right sole height")
    axes[1].axhline(100 * MC_HAND_Y, color="k", ls=":", lw=0.8, label="left hand's contact point y")
    axes[1].set_ylim(-2, 30)
    axes[1].set_ylabel("cm")
    if "limit" in ev:
        lim = ev["limit"]
        j = res["joint_names"].index(lim["joint"])
        axes[2].plot(t, res["q"][:, j], label=f"{lim['joint']} position")
        for bound in lim["range"]:
            axes[2].axhline(bound, color="k", ls="--", lw=0.8)
        axes[2].set_ylim(lim["range"][0] - 0.1, lim["range"][0] + 0.3)
        axes[2].set_ylabel("rad")
    axes[2].set_xlabel("time (s)")
    for label, t0, t1, _ in res["phases"]:
        if label in (BARS_HOLD, BARS_SHIFT):
            for ax in axes:
                ax.axvspan(t0, t1, color="0.9" if label == BARS_HOLD else "0.8", lw=0)
            short = "on two hands" if label == BARS_HOLD else "CoM toward\nthe left hand"
            axes[0].text(0.5 * (t0 + t1), 1.9 * res["weight"], short, ha="center", va="top", fontsize=7)
    for ax in axes:
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out_dir / "d_bars.png", dpi=100)
    plt.close(fig)
    return ["d_bars.png"]


def bars_lines(res: dict) -> list[str]:
    """The report's text on the stance on the hands and the attempt to lift one."""
    c, ev = bars_checks(res), side_shift_evidence(res)
    lines = [
        "### D, on the hands: feet off the floor (parallel bars)",
        "",
        "The same supports and controller; from the stance on the feet and both hands the CoM moves over",
        f"the hands' contact points (2 s), both feet are lifted {100 * MC_LIFT:.0f} cm (contacts removed, pose tasks) and the",
        f"hands carry the robot for {c['duration']:.1f} s. Over that stance (simulator): the feet's largest force",
        f"{c['feet_force']:.1f} N, the soles at least {100 * c['sole_height']:.1f} cm above the floor, the hands carry",
        f"{100 * c['hands_share']:.1f} % of the weight on average (each at least {min(c['hand_min']):.0f} N), the pads within",
        f"{1000 * c['pad_offset']:.1f} mm of their tops; controller contacts {', '.join(c['contacts'])}; largest force step",
        f"{100 * c['force_step']:.2f} % of m g per tick. Achieved: {'yes' if c['ok'] else 'no'}.",
        "",
    ]
    lim, sat = ev.get("limit"), ev.get("saturation")
    lines += [
        "Lifting one hand needs the CoM over the other, 25 cm to the side: the CoM moves toward the left hand",
        f"(3 s, the lifted feet carried along). It gets at most {100 * ev['largest_progress']:.0f} % of the way; the run ends at {ev['end']:.2f} s:",
        f"{ev['status']} ({ev['detail']}).",
    ]
    for what, e in (("reach a position limit", lim), ("saturate its torque", sat)):
        if e is not None:
            value = f"{e['position']:+.3f} rad, its range [{e['range'][0]:+.3f}, {e['range'][1]:+.3f}]" if e is lim else f"{abs(e['torque']):.0f} N m"
            lines.append(f"The first joint to {what} is {e['joint']} ({value}), at {e['at']:.2f} s with the CoM {100 * e['progress']:.0f} % of the way;"
                         f" it stays there on {100 * e['held']:.0f} % of the move's later samples.")
    if lim is not None:
        lines.append(f"A stance on one hand is not reached on this robot: with {lim['joint']} of the supporting arm at its position"
                     f" limit, the controller's {ev['detail']} level becomes infeasible before the CoM is over the hand.")
    lines += ["", "![on the hands](d_bars.png)", ""]
    return lines

