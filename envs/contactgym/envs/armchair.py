"""``contactgym/Armchair-v0``: sit in an armchair behind the robot (seed 002,
experiment B). The agent picks the next sub-goal; the controller's options
execute it (gaze then grasp of an armrest from a point 10 cm above it, lowering
of the pelvis to the seat, whose contact is added when the simulator detects it).
"""

from __future__ import annotations

import numpy as np

from contactgym.envs.geometry import rot_z
from contactgym.envs.base import FOOT_LINKS, HAND_CONTACTS, HAND_LINKS, HANDS, ContactEnv

#: Pad orientation on a horizontal top (pad z down; pad x forward), before the chair's yaw.
_PAD_ON_TOP = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
#: Height of the base (pelvis) frame above the bottom of its collision box when seated.
_PELVIS_ABOVE_SEAT = 0.12


class ArmchairEnv(ContactEnv):
    """Sit down in an armchair whose pose varies a little.

    The chair (seat top 0.45 m, armrests 0.22 m above it) stands behind the
    robot at ``chair_x`` (seat centre), ``chair_y``, ``chair_yaw``.

    **Actions** (``Discrete(4)``):

    ===  ==============================  =========================================
    id   sub-goal                        valid when
    ===  ==============================  =========================================
    0    wait                            always
    1    grasp the left armrest          left hand idle
    2    grasp the right armrest         right hand idle
    3    lower the pelvis to the seat    not lowering yet, at least one hand on
                                         an armrest
    ===  ==============================  =========================================

    A grasp starts a gaze at the armrest point (as in the paper) and a reach to
    it from 10 cm above. Lowering removes the CoM task, moves the pelvis down
    and back over the seat; when the simulator sees the pelvis on the seat a
    seat contact is added under it.

    **Observation**: see :class:`contactgym.envs.base.ContactEnv` (33 entries);
    the hand targets are the armrest points. The seat contact's force is not in
    the observation's contact block (it is in ``info["forces"]``).

    **Reward**: ``+10`` when seated safely (terminated: pelvis on the seat
    carrying at least 30 % of the weight, both hands on the armrests, feet
    down, the robustness criterion positive, no limit violated), ``-10`` on a
    fall, ``-0.01`` per step (time).
    **Truncated**: the time limit (8 s = 80 steps at 10 Hz).

    **Reset options**: ``chair_x`` (m), ``chair_y`` (m), ``chair_yaw`` (deg).
    """

    ACTIONS = ("wait", "grasp_left", "grasp_right", "lower_pelvis")
    RANGES = {"chair_x": (-0.40, -0.30), "chair_y": (-0.03, 0.03), "chair_yaw": (-5.0, 5.0)}
    allowed_links = ContactEnv.allowed_links + ("base_link", "l_hip_pitch_link", "r_hip_pitch_link")
    min_pelvis_height = 0.4
    seat_top = 0.45
    armrest_top = 0.67

    def __init__(self, time_limit: float = 8.0, **kwargs):
        super().__init__(time_limit=time_limit, **kwargs)

    def _scene(self, p: dict) -> str:
        return (
            'name = "armchair"\n[floor]\nfriction = 0.8\n[[armchair]]\n'
            f"x = {p['chair_x']!r}\ny = {p['chair_y']!r}\nyaw = {p['chair_yaw']!r}\n"
            "seat_height = 0.45\nseat_depth = 0.5\nseat_width = 0.62\nseat_thickness = 0.1\n"
            "armrest_height = 0.22\narmrest_width = 0.08\narmrest_thickness = 0.05\n"
            "seat_friction = 0.8\narmrest_friction = 0.9\n"
        )

    def _chair_point(self, local: np.ndarray) -> np.ndarray:
        r = rot_z(self.params["chair_yaw"])
        return r @ local + np.array([self.params["chair_x"], self.params["chair_y"], 0.0])

    def _armrest_target(self, hand: str) -> tuple[np.ndarray, np.ndarray]:
        y = 0.27 if hand == "left" else -0.27
        p = self._chair_point(np.array([0.2, y, self.armrest_top]))
        return p, rot_z(self.params["chair_yaw"]) @ _PAD_ON_TOP

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params = self._draw_params(options)
        self._start(self._scene(self.params), settle=0.3)
        for h in HANDS:
            self._hands[h]["target"] = self._armrest_target(h)[0]
        self._lowering = False
        self._seated = False
        self._gaze: int | None = None
        f = self._features()
        return self._observe(f), self._info(f, success=False, fall=None, seated=False, params=dict(self.params))

    def action_masks(self) -> np.ndarray:
        busy = {h: self._hand_busy(h) for h in HANDS}
        return np.array([True, not busy["left"], not busy["right"], (not self._lowering) and (busy["left"] or busy["right"])])

    def _grasp(self, hand: str) -> None:
        ep = self._episode
        p, r = self._armrest_target(hand)
        if self._gaze is not None:
            ep.cancel_option(self._gaze)
        self._gaze = ep.start_option("look_at", frame="head_camera", point=p, priority=25, timeout=2.0)
        self._reach(hand, p, r)

    def _lower(self) -> None:
        ep = self._episode
        if "com" in ep.task_names:
            ep.remove_task("com")
        seat = self._chair_point(np.array([0.0, 0.0, 0.0]))
        ep.add_task("pelvis_xy", "pose", priority=20, kp=20.0, frame="base_link", target=[seat[0], seat[1], 0.0], mask=[True, True, False, False, False, False])
        ep.start_option("lower_pelvis", frame="base_link", height=self.seat_top + _PELVIS_ABOVE_SEAT, priority=20, timeout=4.0)
        self._lowering = True

    def step(self, action):
        a = self._check_action(action)
        if not self.action_masks()[a]:
            a = 0  # masked: wait
        if a in (1, 2):
            self._grasp(HANDS[a - 1])
        elif a == 3:
            self._lower()
        self._run(self.ticks_per_decision)
        ep = self._episode
        forces = dict(ep.link_forces())
        if self._lowering and not self._seated and forces.get("base_link", 0.0) > 1.0:
            ep.add_contact("seat", frame="base_link", size=(0.12, 0.16), offset=[0.0, 0.0, -_PELVIS_ABOVE_SEAT], mu=0.8)
            self._seated = True
        f = self._features()
        fall = self._fall(f)
        hands_on = all(HAND_CONTACTS[h] in f["contact_force"] for h in HANDS)
        feet_down = all(link in f["touching"] for link in FOOT_LINKS)
        seat_share = forces.get("base_link", 0.0) / self.weight
        success = (
            fall is None and self._seated and hands_on and feet_down and seat_share >= 0.3
            and f["ctrl"].robustness > 0 and f["ctrl"].status == "ok"
        )
        reward = -0.01 + (10.0 if success else 0.0) - (10.0 if fall is not None else 0.0)
        terminated = success or fall is not None
        if terminated:
            self._needs_reset = True
        hand_links = HAND_LINKS["left"] + HAND_LINKS["right"]
        shares = {
            "feet": sum(forces.get(link, 0.0) for link in FOOT_LINKS) / self.weight,
            "armrests": sum(forces.get(link, 0.0) for link in hand_links) / self.weight,
            "seat": seat_share,
        }
        info = self._info(f, success=success, fall=fall, seated=self._seated, weight_shares=shares, params=dict(self.params))
        return self._observe(f), float(reward), terminated, False, info
