"""The multi-contact motions of Bouyarmane & Kheddar (Figs. 2-4) with the
eq. (37) controller."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from contactgym.envs.geometry import PAD_ON_TOP
from contactgym.report._common import _plt
from contactgym.robot import HANDS, humanoid_limbs
from contactgym.specs import Contact, PoseTask, Reach

MC_LIFT = 0.05  # swing-foot height, m
MC_SINK = 0.002  # how far below where it was lifted from a foot is lowered again, m
MC_CHUNK = 10  # ticks between reference updates (20 ms)
#: The hand stance: two supports (20 x 20 cm tops 0.64 m high, near edges 0.16 m ahead
#: of the soles) under the two grippers' contact points, 4 cm onto each top. Higher, the
#: wrist pitch reaches its limit (1.047 rad) with the pad flat. At 0.72 m the pads land
#: 1.5 cm from the near edge, the palm's rear overhanging it, and a lifted pad cannot
#: rise. At 0.68 m the limit makes the chest's task infeasible while the hands go onto
#: the tops, and the head yaw and grippers then chatter at their torque limits (see
#: `multicontact_lines`).
MC_TOP, MC_EDGE, MC_HAND_X, MC_HAND_Y, MC_APPROACH = 0.64, 0.16, 0.20, 0.25, 0.12
MC_SCENE = 'name = "multicontact"\n[floor]\nfriction = 0.8\n' + "".join(
    f"[[table]]\nx = {MC_EDGE + 0.1}\ny = {y}\nyaw = 0.0\nheight = {MC_TOP}\ndepth = 0.2\nwidth = 0.2\nthickness = 0.04\n"
    "friction = 0.7\n" for y in (0.3, -0.3)
)
MC_CHEST_PRIORITY = 25  # the chest-upright task's priority once the hands are raised (below theirs, 20)
#: Pad orientation on a horizontal top (pad z down, into the top; pad x forward).


def _smooth(s: float) -> float:
    """Smoothstep 3 s^2 - 2 s^3 on [0, 1]: zero velocity at both ends."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def _mc_limbs() -> dict[str, tuple[str, str]]:
    """The limbs the script lifts, from the robot profile: ``"left foot"`` ... ->
    (frame, contact name)."""
    limbs = humanoid_limbs()
    out = {}
    for k, side in enumerate(HANDS):
        out[f"{side} foot"] = (limbs.foot_frames[k], limbs.foot_contacts[k])
        out[f"{side} hand"] = (limbs.hand_frames[side], limbs.hand_contacts[side])
    return out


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


class ScriptedStances:
    """The scripted run of section D on an ``Episode`` with the eq. 37 controller."""

    def __init__(self):
        from contactgym import _core
        from contactgym.robot import humanoid_model, humanoid_profile

        self.model = humanoid_model()
        self.limbs = humanoid_limbs()
        self.mc_limbs = _mc_limbs()
        self.ep = _core.Episode(
            self.model, humanoid_profile(), formulation="gauss", compare_tangent=True, armature=self.limbs.armature,
            self_collisions=False,
        )
        self.ep.reset(scene=MC_SCENE)
        q = self.ep.q
        self.pad = {s: self.model.frame_placement(q, self.limbs.hand_frames[s])[1] for s in HANDS}
        self.sole = {s: self.model.frame_placement(q, self.limbs.foot_frames[k]) for k, s in enumerate(HANDS)}
        self.com0 = np.array(self.model.com(q))
        self.com_from = self.com0.copy()
        self.com_goal = self.com0.copy()
        self.base: dict = {}  # limb -> its frame's placement when lifted
        self.carried: dict = {}  # lifted foot -> its reference when a CoM move starts

    def _com_point(self, where: str) -> np.ndarray:
        """The CoM target at its starting height: the start (``"centre"``), above the
        centre of a sole contact (``"left"``, ``"right"``), of the hands' contact points
        (``"hands"``) or of one of them (``"left hand"``, ``"right hand"``)."""
        if where == "centre":
            return self.com0.copy()
        if where.endswith("hand") or where == "hands":
            sides = HANDS if where == "hands" else (where.split()[0],)
            p = np.mean([self._hand_point(side) for side in sides], axis=0)
            return np.array([p[0], p[1], self.com0[2]])
        p = self.sole[where][1]
        return np.array([p[0] + self.limbs.foot_offset[0], p[1], self.com0[2]])

    def start(self, action: tuple) -> None:
        """Edits the stack at the start of a phase."""
        ctrl, kind, limbs = self.ep.controller, action[0], self.limbs
        if kind == "com_to":
            self.com_from, self.com_goal = self.com_goal, self._com_point(action[1])
            # Off the floor, the lifted feet move with the CoM.
            self.carried = {
                limb: (R, p + np.array([0.0, 0.0, MC_LIFT]))
                for limb, (R, p) in self.base.items() if f"{limb} swing" in ctrl.task_names and limb.endswith("foot")
            }
        elif kind == "lift":
            for limb in action[1:]:
                frame, contact = self.mc_limbs[limb]
                ctrl.remove_contact(contact)
                self.base[limb] = R, p = self.model.frame_placement(self.ep.q, frame)
                ctrl.add_task(PoseTask(f"{limb} swing", frame, p, rotation=R, priority=20, kp=100.0))
        elif kind == "remove":
            ctrl.remove_task(action[1])
        elif kind == "put_down":
            frame, contact = self.mc_limbs[action[1]]
            ctrl.remove_task(f"{action[1]} swing")
            # The standing stack's sole contact.
            ctrl.add_contact(Contact(contact, frame, size=limbs.foot_size, offset=limbs.foot_offset, mu=limbs.mu))
        elif kind == "raise":
            self._lower_chest()
            for side in HANDS:
                position = [True, True, True, False, False, False]
                ctrl.add_task(PoseTask(f"{side}_raise", limbs.hand_frames[side], self.pad[side], mask=position, priority=20, kp=60.0))
        elif kind == "reach":
            for side in action[1:]:
                # A lifted hand is put down through where it was lifted to, MC_LIFT above the
                # top (MC_APPROACH above it, the wrist pitch at its limit, is not always reached).
                lifted = f"{side} hand swing" in ctrl.task_names
                ctrl.remove_task(f"{side} hand swing" if lifted else f"{side}_raise")
                ctrl.start_option(Reach(
                    limbs.hand_frames[side], self._hand_point(side), rotation=PAD_ON_TOP,
                    approach=MC_LIFT if lifted else MC_APPROACH, priority=20, timeout=3.0, contact=limbs.hand_contacts[side],
                    size=limbs.hand_size[side], mu=0.7,
                ))

    def _lower_chest(self) -> None:
        """Moves the standing stack's chest-upright task (priority 15) below the hands'
        tasks (20): with the chest held upright above them, the reach cannot keep the pad
        flat at the support's height (the wrist pitch is at its limit) and the pad lands
        at the support's near edge; the lifted pad's task is not met either."""
        R, p = self.model.frame_placement(self.ep.q, "chest")
        ctrl = self.ep.controller
        ctrl.remove_task("chest")
        orientation = [False, False, False, True, True, True]
        ctrl.add_task(PoseTask("chest", "chest", p, rotation=R, mask=orientation, priority=MC_CHEST_PRIORITY, kp=50.0))

    @staticmethod
    def _hand_point(side: str) -> np.ndarray:
        return np.array([MC_HAND_X, MC_HAND_Y if side == "left" else -MC_HAND_Y, MC_TOP])

    def update(self, action: tuple, s: float) -> None:
        """References at the phase's progress ``s`` in [0, 1]."""
        kind = action[0]
        if kind == "com_to":
            shift = _smooth(s) * (self.com_goal - self.com_from)
            self.ep.controller.set_task_reference("com", target=self.com_from + shift)
            for limb, (R, p) in self.carried.items():
                self.ep.controller.set_task_reference(f"{limb} swing", target=p + shift, rotation=R)
        elif kind in ("lift", "lower"):
            # Lowered to MC_SINK below where it was lifted from, so that it touches before
            # its contact is put back (the pose task lags its reference).
            h = MC_LIFT * _smooth(s) if kind == "lift" else MC_LIFT - (MC_LIFT + MC_SINK) * _smooth(s)
            for limb in action[1:]:
                R, p = self.base[limb]
                self.ep.controller.set_task_reference(f"{limb} swing", target=p + np.array([0.0, 0.0, h]), rotation=R)
        elif kind == "raise":
            # Straight up to MC_APPROACH above the top, then forward over the contact point
            # (a straight line would catch the fingers on the support's near edge).
            up, fwd = _smooth(min(1.6 * s, 1.0)), _smooth(1.6 * s - 0.6)
            for side in HANDS:
                a = self.pad[side]
                above = np.array([a[0], a[1], MC_TOP + MC_APPROACH])
                goal = self._hand_point(side) + np.array([0.0, 0.0, MC_APPROACH])
                self.ep.controller.set_task_reference(f"{side}_raise", target=a + up * (above - a) + fwd * (goal - above))

    def sample(self) -> tuple:
        """Time, CoM, the simulator's normal force on each foot and each hand, the sole and
        pad heights."""
        q = self.ep.q
        limbs = self.limbs
        forces = dict(self.ep.link_forces())
        feet = [forces.get(link, 0.0) for link in limbs.foot_links]
        hands = [sum(forces.get(link, 0.0) for link in limbs.hand_links[s]) for s in HANDS]
        frames = list(limbs.foot_frames) + [limbs.hand_frames[s] for s in HANDS]
        heights = [self.model.frame_placement(q, f)[1][2] for f in frames]
        return (self.ep.time, *self.model.com(q), *feet, *hands, *heights)


def play(mc: ScriptedStances, plan: list, on_chunk=None) -> tuple[list, list]:
    """Plays ``plan`` ((label, duration s, action) phases) on ``mc``'s episode until
    it ends or the episode stops running: references updated every MC_CHUNK ticks,
    ``mc.sample()`` taken after each chunk (and ``on_chunk(mc)`` called). Returns the
    samples and the phases played, (label, start, end, the controller's contacts at
    the end)."""
    rows, phases = [], []
    for label, duration, action in plan:
        t0 = mc.ep.time
        mc.start(action)
        n = int(round(duration / mc.ep.control_dt))
        for k in range(0, n, MC_CHUNK):
            mc.update(action, (k + MC_CHUNK) / n)
            mc.ep.step(min(MC_CHUNK, n - k))
            rows.append(mc.sample())
            if on_chunk is not None:
                on_chunk(mc)
            if mc.ep.status != "running":
                break
        phases.append((label, t0, mc.ep.time, sorted(mc.ep.controller.contact_names)))
        if mc.ep.status != "running":
            break
    return rows, phases


def run_multicontact(quick: bool = False) -> dict:
    """Section D: the stances of :func:`_mc_plan` with the eq. 37 controller
    (Bouyarmane & Kheddar, quaternion chart; ``Episode(formulation="gauss")``),
    control 2 ms / physics 1 ms. Every MC_CHUNK ticks: time, CoM, the simulator's
    normal force on each foot and hand, the sole heights (``data`` columns); the
    phases with the controller's contacts at their end; per tick the
    largest torque / acceleration difference to the tangent controller solved on
    the same state, and the eq. 37 tick times."""
    mc = ScriptedStances()
    wall = time.perf_counter()
    rows, phases = play(mc, _mc_plan(quick))
    rec = mc.ep.records()
    forces, names = controller_forces(rec)
    return dict(
        data=np.array(rows), phases=phases, status=mc.ep.status, detail=mc.ep.status_detail,
        ctrl_time=rec["time"], ctrl_forces=forces, ctrl_force_names=names,
        tau_gap=rec["tau_gap"], qdd_gap=rec["qdd_gap"], tick_us=rec["tick_time_us"], ctrl_status=rec["status"],
        weight=mc.model.mass * 9.81, wall_s=time.perf_counter() - wall,
        soles={s: mc.sole[s][1] + np.array([mc.limbs.foot_offset[0], 0.0, 0.0]) for s in mc.sole},
        half=tuple(0.5 * x for x in mc.limbs.foot_size), top=MC_TOP,
    )


def controller_forces(rec: dict) -> tuple[np.ndarray, list[str]]:
    """Each contact's normal force in the controller's solution (the sum over its
    vertices, what the environments observe), per recorded tick: a ticks x contacts
    array, NaN on the ticks a contact is not in the stack; and the contacts' names."""
    names = list(rec["contact_names"])
    forces = np.full((len(rec["time"]), len(names)), np.nan)
    forces[rec["contact_tick"], rec["contact_id"]] = rec["normal_force_pred"]
    return forces, names


#: A stance's first ticks (contacts just made or removed, forces ramping) are left
#: out of its force steps, s.
MC_FORCE_SETTLE = 0.1


def force_step(res: dict, t0: float, t1: float) -> float:
    """The largest change of a contact's controller normal force from one tick to the
    next over ``(t0 + MC_FORCE_SETTLE, t1]``, as a fraction of the weight (contacts
    present on both ticks)."""
    t, f = res["ctrl_time"], res["ctrl_forces"]
    idx = np.nonzero((t > t0 + MC_FORCE_SETTLE) & (t <= t1 + 1e-9))[0]
    if idx.size < 2:
        return float("nan")
    d = np.abs(np.diff(f[idx], axis=0))
    return float(np.nanmax(d) / res["weight"]) if np.isfinite(d).any() else float("nan")


MC_AGREE_TAU = 1e-6  # N m: a tick's eq. 37 and tangent torques "agree" within this


MC_ON_TOP = 0.01  # m: a pad within this of its support's top is on it
MC_OFF = 0.03  # m: a lifted pad this far above its top is off it
MC_HOLD_WINDOW = 0.3  # s: the end of a stance on the hands over which its forces are read


def multicontact_checks(res: dict) -> list:
    """What each stance achieved, from the simulator (``data`` columns: t, CoM xyz,
    left/right foot and left/right hand normal force, left/right sole and pad height):
    single support: the lifted foot's largest force, its sole height at the end, the
    stance foot's share of the weight, the CoM over the stance sole; a limb put down:
    its force at the end (and a hand's pad on its top); a stance on the hands: the
    controller's contacts at its end, each hand's mean force (and its range) over its
    last MC_HOLD_WINDOW s, whether the supporting pads are on their tops and, with one
    hand, how high the free pad is above its top (at its end). A stance (single support,
    on the hands) also has ``force_step``, the largest per-tick change of a controller
    contact force over it (:func:`force_step`, fraction of m g). Each entry's ``ok`` says
    whether the stance was achieved: supporting hands carry 10 N or more on average,
    a free hand carries nothing over the window."""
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
            e["force_step"] = force_step(res, t0, t1)
        elif label.endswith(" down"):
            limb = label[: -len(" down")]
            col = {"left foot": 4, "right foot": 5, "left hand": 6, "right hand": 7}[limb]
            e = dict(label=label, down_force=float(rows[-1, col]))
            e["ok"] = e["down_force"] >= 10.0 and (limb.endswith("foot") or abs(pads[col - 6]) <= MC_ON_TOP)
        elif label.startswith("feet + "):
            # Forces over the stance's last MC_HOLD_WINDOW s (their mean, and their range:
            # a chattering contact shows there).
            support = [i for i, s in enumerate(("left", "right")) if "two" in label or s in label]
            end = rows[rows[:, 0] > t1 - MC_HOLD_WINDOW]
            e = dict(label=label, contacts=contacts, hand_forces=end[:, 6:8].mean(axis=0).tolist(), force_step=force_step(res, t0, t1),
                     hand_force_range=[[float(end[:, 6 + i].min()), float(end[:, 6 + i].max())] for i in range(2)],
                     pads_above_top=pads.tolist())
            e["ok"] = all(abs(pads[i]) <= MC_ON_TOP and e["hand_forces"][i] >= 10.0 for i in support)
            if len(support) == 1:
                e["ok"] = e["ok"] and pads[1 - support[0]] >= MC_OFF and end[:, 7 - support[0]].max() == 0.0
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
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for k, name in enumerate(res["ctrl_force_names"]):
        ax.plot(res["ctrl_time"], res["ctrl_forces"][:, k], lw=0.8, label=name)
    for label, t0, t1, _ in res["phases"]:
        if label.startswith(("single support", "feet + ")):
            ax.axvspan(t0, t1, color="0.9", lw=0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("controller normal force (N)")
    ax.set_title("contact forces of the controller's solution, every tick (stances shaded)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out_dir / "d_forces.png", dpi=100)
    plt.close(fig)
    return ["d_multicontact.png", "d_forces.png"]


def multicontact_lines(res: dict) -> list[str]:
    """Section D of the report."""
    tau, qdd, tick = res["tau_gap"], res["qdd_gap"], res["tick_us"]
    lines = [
        "## D. The multi-contact motions of Bouyarmane & Kheddar (Figs. 2-4)",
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
    lines += ["", f"| stance on the hands | controller contacts (at its end) | left hand (mean over its last {MC_HOLD_WINDOW:g} s; range) "
              "| right hand | pads above their tops (l, r; at its end) | achieved |",
              "|---|---|---|---|---|---|"]
    for c in checks:
        if "hand_forces" in c:
            z = ", ".join(f"{100 * x:+.1f} cm" for x in c["pads_above_top"])
            f = [f"{c['hand_forces'][i]:.0f} N ({c['hand_force_range'][i][0]:.0f}-{c['hand_force_range'][i][1]:.0f})" for i in range(2)]
            lines.append(f"| {c['label']} | {', '.join(c['contacts'])} | {f[0]} | {f[1]} | {z} | {'yes' if c['ok'] else 'no'} |")
    lines += [
        "",
        "Put down again (normal force at the end of the phase): "
        + ", ".join(f"{c['label'][: -len(' down')]} {c['down_force']:.0f} N" for c in checks if "down_force" in c) + ".",
        "",
        f"eq. 37 against the tangent controller on the same states (its stack solved again every tick): "
        f"torques within {MC_AGREE_TAU:g} N m on {100 * np.mean(tau <= MC_AGREE_TAU):.1f} % of {len(tau)} ticks "
        f"(median {np.median(tau):.1e} N m), largest difference {tau.max():.1f} N m; accelerations: median "
        f"{np.median(qdd):.1e}, within 1e-6 on {100 * np.mean(qdd <= 1e-6):.2f} % of the ticks, largest {qdd.max():.1e}.",
        *([] if tau.max() <= MC_AGREE_TAU else [
            "The large torque differences come in bursts on the ticks where the native active-set solver changes many",
            "active constraints (100-200 changes in one solve): the two solvers (one per formulation, each warm-started",
            "on its own history) then return different contact forces.",
        ]),
        "",
        f"eq. 37 controller tick: median {np.median(tick) / 1000:.3f} ms, p99 {np.percentile(tick, 99) / 1000:.2f} ms "
        "(the paper: about 7 ms per 1 ms step on a 3 GHz Pentium IV; ours allocates nothing in the tick,",
        "`rust/control/tests/no_alloc_gauss.rs`; its p99 comes from the ticks with many active-set changes).",
        "",
        "The hands: the paper's handstand is not attempted (getting onto the hands takes a kick-up these",
        "scripted tasks do not do). The stances below are taken with the feet down, the grippers",
        f"on two supports {MC_TOP:.2f} m high ahead of the hands (the closest multi-contact stance with hands). The hands",
        "are first raised above the supports by a position task (a straight reach catches the fingers on the",
        "supports' edge), then put on them by reach options (contact at the touch); each hand is then lifted",
        "5 cm (its contact removed, a pose task) and put back by a reach. Once the hands are raised the chest's",
        f"upright task goes below the hands' tasks (priority {MC_CHEST_PRIORITY}, under 20), so the torso may lean: held",
        "upright above them, with the supports 0.72 m high, the wrist pitch sat at its limit with the pad flat,",
        "the pads landed 1.5 cm from the supports' near edge (the palm's rear overhanging it) and a lifted pad",
        "pressed on or slid off its top instead of rising. The supports are lower than 0.68 m for the same",
        "reason (see the continuity of the forces below).",
        "",
        "Not achieved: " + (", ".join(c["label"] for c in checks if not c["ok"]) or "none") + ". (A stance on the",
        f"hands is achieved when each supporting pad is within {100 * MC_ON_TOP:.0f} cm of its top and carries 10 N or more",
        f"on average over the stance's last {MC_HOLD_WINDOW:g} s, and a free pad is {100 * MC_OFF:.0f} cm above its top carrying none;",
        "a put-down when the limb carries 10 N or more, a hand's pad on its top.) The stance on the hands alone,",
        "feet off the floor, is the next subsection.",
        "",
        "![multi-contact](d_multicontact.png)",
        "",
        f"Continuity of the contact forces (issue 17): the largest change of a contact's normal force in the",
        f"controller's solution from one 2 ms tick to the next over each stance (its first {MC_FORCE_SETTLE:g} s left out), in % of m g:",
        "",
        "| stance | largest force step |",
        "|---|---|",
    ]
    lines += [f"| {c['label']} | {100 * c['force_step']:.2f} % |" for c in checks if "force_step" in c]
    lines += [
        "",
        "The split of the forces is the hierarchy's unique optimum: the clarabel cascade finds the same forces",
        "(`Controller.hierarchy()` solved again), and the damping level (40) leaves no acceleration free, so the",
        "final least-norm level picks the one split of least |lambda|. The steps come from the motion instead.",
        "With the supports at 0.68 m (the previous version of this report) the stances on the hands stepped by",
        "up to 7.8 % of m g per tick. There the wrist pitch sits at its limit with the pad flat, so the joint-limit",
        "level (52) makes the chest's upright task infeasible (measured on the tangent stack of those states: its",
        "residual is 20 rad/s^2, and 0 without the joint limits). The strict hierarchy then lowers that residual",
        "by 0.6 % by swinging the light joints",
        "that no task above holds, the head yaw and the grippers, at their torque limits (20 and 10 N m,",
        "hundreds of rad/s^2), as reaction wheels. Their reaction moved the hands' shares of the load by tens",
        "of newtons from tick to tick, and rapier's pad contacts chattered from 0 to 300 N. At 0.64 m no task",
        "is infeasible and the forces are steady.",
        "",
        "![contact forces](d_forces.png)",
        "",
    ]
    return lines
