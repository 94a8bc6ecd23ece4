"""``contactgym/Armchair-v0``: sit in an armchair behind the robot (Saab et al.,
experiment B). The agent picks the next sub-goal; the controller's options
execute it (gaze then grasp of an armrest from a point 10 cm above it, lowering
of the pelvis to the seat, whose contacts, under the thighs, are added when the
simulator detects them).
"""

from __future__ import annotations

import numpy as np

from contactgym.envs.geometry import PAD_ON_TOP, rot_z
from contactgym.envs.base import HANDS, ContactEnv
from contactgym.specs import Contact, LookAt, LowerPelvis, PoseTask, PostureTask

#: Height of the base (pelvis) frame above the seat when the thighs rest on it: the
#: hip joints are 0.11 m below the base and the thighs are cylinders of radius 0.055 m,
#: so on this robot the thighs, not the pelvis box (0.05 m below the base), touch the seat.
_BASE_ABOVE_THIGH_UNDERSIDE = 0.165
#: How far the pelvis target goes below the height at which the thighs touch (m), so the
#: thighs press on the seat and take weight.
_SEAT_PRESS = 0.02
#: The thigh links and their seat contacts.
THIGH_LINKS = {"left": "l_hip_pitch_link", "right": "r_hip_pitch_link"}
SEAT_CONTACTS = {"left": "seat_l", "right": "seat_r"}
#: Middle of the thigh (link frame): its axis runs along -z from the hip.
_THIGH_MID = 0.14
#: Generators of the seat contacts' friction pyramids: as many force multipliers as
#: a 4-vertex planar contact has (4 x 4), so that the controller's minimum-norm force
#: distribution weighs a thigh like a foot or a hand (with 4 the seat takes ~10 %).
_SEAT_GENERATORS = 16


class ArmchairEnv(ContactEnv):
    """Sit down in an armchair whose pose varies a little.

    The chair (seat top 0.38 m, armrests 0.22 m above it, 0.5 m deep) stands
    behind the robot at ``chair_x`` (seat centre), ``chair_y``, ``chair_yaw``;
    its front edge is 3 to 7 cm behind the ankles, so the armrests' front ends
    are within reach of the hanging arms and the seat is under the thighs once
    the pelvis moves back and down.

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
    it from 10 cm above, and holds the other arm's joints while that arm is idle;
    once the hand holds, the gaze goes back to a point in front of the robot.
    Lowering removes the CoM and chest tasks (the paper's stack has neither),
    moves the pelvis down (upright, in ``lower_duration``) and back over the seat;
    when the simulator sees a thigh on the seat, a point contact is added under
    that thigh (this robot's thighs reach the seat before its pelvis box does;
    a planar contact on each thigh would lock each leg between two rigid
    contacts and make the non-motion level (22) infeasible).

    **Observation**: see :class:`contactgym.envs.base.ContactEnv` (33 entries);
    the hand targets are the armrest points. The seat contacts' forces are not in
    the observation's contact block (they are in ``info["forces"]``).

    **Reward**: ``+10`` when seated safely (terminated: both seat contacts and
    both hand contacts made, the simulator seeing feet, hands and thighs
    touching, each group carrying at least its ``min_shares`` of the weight
    (seat 25 %, feet and armrests 10 %; ``info["weight_shares"]``, from the
    controller's contact forces) and together the weight within
    ``rest_tolerance`` (at rest), the robustness criterion positive, the
    controller's tick feasible),
    ``-10`` on a fall, ``-0.01`` per step (time).
    **Truncated**: the time limit (8 s = 80 steps at 10 Hz).

    **Reset options**: ``chair_x`` (m), ``chair_y`` (m), ``chair_yaw`` (deg).
    """

    ACTIONS = ("wait", "grasp_left", "grasp_right", "lower_pelvis")
    SCENE = "armchair"
    SCENE_PARAMS = {"chair_x": "armchair[0].x", "chair_y": "armchair[0].y", "chair_yaw": "armchair[0].yaw"}
    extra_touch_links = ("base_link",) + tuple(THIGH_LINKS.values())
    min_pelvis_height = 0.4
    #: The armrest point grasped, chair frame (x forward from the seat centre), m.
    grasp_x = 0.20
    #: Pelvis target when lowering, chair frame: 10 cm behind the seat's front edge.
    pelvis_x = 0.15
    #: Time the pelvis takes down (s, minimum-jerk height profile): a step target
    #: asked for ~5 m/s^2 downwards and unloaded the contacts (robustness 0).
    lower_duration = 1.5
    #: How long a thigh must touch the seat without a break before its contact is made (s).
    seat_settle = 0.05
    #: The gaze's "virtual point in front of the robot" after a grasp (world).
    gaze_front = (1.5, 0.0, 1.2)
    #: Shares of the weight the seat, the feet and the armrests must each carry
    #: for "seated safely".
    min_shares = {"seat": 0.25, "feet": 0.1, "armrests": 0.1}
    #: "At rest": the contacts' vertical forces sum to the weight within this share.
    rest_tolerance = 0.1

    def __init__(self, time_limit: float = 8.0, **kwargs):
        super().__init__(time_limit=time_limit, **kwargs)

    @property
    def seat_top(self) -> float:
        """Height of the seat's top (the scene file's), m."""
        return float(self.scene.value("armchair[0].seat_height"))

    @property
    def armrest_top(self) -> float:
        """Height of the armrests' tops, m."""
        return self.seat_top + float(self.scene.value("armchair[0].armrest_height"))

    @property
    def seat_depth(self) -> float:
        return float(self.scene.value("armchair[0].seat_depth"))

    def _chair_point(self, local: np.ndarray) -> np.ndarray:
        r = rot_z(self.params["chair_yaw"])
        return r @ local + np.array([self.params["chair_x"], self.params["chair_y"], 0.0])

    def _armrest_target(self, hand: str) -> tuple[np.ndarray, np.ndarray]:
        y = 0.27 if hand == "left" else -0.27
        p = self._chair_point(np.array([self.grasp_x, y, self.armrest_top]))
        return p, rot_z(self.params["chair_yaw"]) @ PAD_ON_TOP

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params = self._draw_params(options)
        self._start(settle=0.3)
        for h in HANDS:
            self._hands[h]["target"] = self._armrest_target(h)[0]
        self._lowering = False
        self._thigh_since: dict[str, float | None] = {side: None for side in THIGH_LINKS}
        self._gaze: int | None = None
        self._gaze_hand: str | None = None
        f = self._features()
        return self._observe(f), self._info(f, success=False, fall=None, seated=False, params=dict(self.params))

    @property
    def _seated(self) -> bool:
        return all(c in self._episode.controller.contact_names for c in SEAT_CONTACTS.values())

    def action_masks(self) -> np.ndarray:
        busy = {h: self._hand_busy(h) for h in HANDS}
        return np.array([True, not busy["left"], not busy["right"], (not self._lowering) and (busy["left"] or busy["right"])])

    def _look(self, point) -> None:
        ctrl = self._episode.controller
        if self._gaze is not None:
            ctrl.cancel_option(self._gaze)
        self._gaze = ctrl.start_option(LookAt(self.limbs.camera, np.asarray(point, float), priority=25, timeout=self.time_limit))

    def _hold_idle_arm(self, hand: str) -> None:
        """Holds the joints of the arm other than ``hand``'s where they are (posture
        task, priority 19, just above the reach) while that arm is idle; a new grasp
        replaces the hold. Without it, when the reaching hand's task saturates at the
        arm's limits, the CoM task (priority 10) swings the idle arm as a counterweight
        into the chair."""
        ep = self._episode
        if "hold_arm" in ep.controller.task_names:
            ep.controller.remove_task("hold_arm")
        other = HANDS[1 - HANDS.index(hand)]
        if self._hand_busy(other):
            return
        prefixes = tuple(f"{other[0]}_{part}" for part in ("shoulder", "elbow", "wrist"))
        mask = [name.startswith(prefixes) for name in self.model.joint_names]
        ep.controller.add_task(PostureTask("hold_arm", np.asarray(ep.q[7:]), mask=mask, priority=19, kp=25.0))

    def _grasp(self, hand: str) -> None:
        p, r = self._armrest_target(hand)
        self._look(p)
        self._gaze_hand = hand
        self._hold_idle_arm(hand)
        self._reach(hand, p, r)

    def _lower(self) -> None:
        ctrl = self._episode.controller
        for task in ("com", "chest"):
            if task in ctrl.task_names:
                ctrl.remove_task(task)
        target = self._chair_point(np.array([self.pelvis_x, 0.0, 0.0]))
        xy = [True, True, False, False, False, False]
        ctrl.add_task(PoseTask("pelvis_xy", "base_link", [target[0], target[1], 0.0], mask=xy, priority=20, kp=20.0))
        height = self.seat_top + _BASE_ABOVE_THIGH_UNDERSIDE - _SEAT_PRESS
        ctrl.start_option(LowerPelvis("base_link", height, duration=self.lower_duration, priority=20, timeout=self.time_limit))
        self._lowering = True

    def _seat_contact(self, side: str) -> None:
        """Adds the seat contact under the thigh ``side``: a point contact (21)-(29) on
        the seat's top, under the thigh's middle (or under the seat's front edge,
        whichever is further back), its frame's z axis up (the seat's reaction) and its
        x axis along the thigh's ground projection."""
        link = THIGH_LINKS[side]
        rot, pos = self.model.frame_placement(self._episode.q, link)
        axis = -rot[:, 2]
        mid = pos + _THIGH_MID * axis
        front = self._chair_point(np.array([0.5 * self.seat_depth, 0.0, 0.0]))
        yaw = rot_z(self.params["chair_yaw"])
        ahead = float(yaw[:, 0] @ (mid - front))
        if ahead > 0 and abs(yaw[:, 0] @ axis) > 1e-6:
            mid = mid - axis * ahead / float(yaw[:, 0] @ axis)
        centre = np.array([mid[0], mid[1], self.seat_top])
        x = np.array([axis[0], axis[1], 0.0])
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-6 else yaw[:, 0]
        frame = np.column_stack([x, np.cross([0.0, 0.0, 1.0], x), [0.0, 0.0, 1.0]])
        self._episode.controller.add_contact(Contact(
            SEAT_CONTACTS[side], link, offset=rot.T @ (centre - pos), offset_rotation=rot.T @ frame, mu=0.8,
            generators=_SEAT_GENERATORS,
        ))

    def _land_thighs(self, forces: dict) -> None:
        """Seat contacts for the thighs that have touched the seat without a break for
        ``seat_settle`` (a bounce must not make a contact)."""
        for side, link in THIGH_LINKS.items():
            if forces.get(link, 0.0) <= 1.0:
                self._thigh_since[side] = None
            elif self._thigh_since[side] is None:
                self._thigh_since[side] = self.time
            since = self._thigh_since[side]
            if since is not None and self.time - since >= self.seat_settle and SEAT_CONTACTS[side] not in self._episode.controller.contact_names:
                self._seat_contact(side)

    def _update_contacts(self, forces: dict) -> None:
        """Seat contacts while lowering (``_land_thighs``); the gaze goes back to the
        front once the gazed hand holds its armrest."""
        if self._lowering:
            self._land_thighs(forces)
        if self._gaze_hand is not None and self.limbs.hand_contacts[self._gaze_hand] in self._episode.controller.contact_names:
            self._look(self.gaze_front)
            self._gaze_hand = None

    def _shares(self, f: dict) -> dict[str, float]:
        """Share of the weight on feet, armrests and seat: the controller's normal
        contact forces, vertical here since every surface touched is horizontal."""
        groups = {
            "feet": self.limbs.foot_contacts,
            "armrests": tuple(self.limbs.hand_contacts[h] for h in HANDS),
            "seat": tuple(SEAT_CONTACTS.values()),
        }
        return {k: sum(f["contact_force"].get(c, 0.0) for c in names) / self.weight for k, names in groups.items()}

    def weight_shares(self) -> dict[str, float]:
        """The current shares of the weight on feet, armrests and seat (see ``_shares``)."""
        return self._shares(self._features())

    def _all_touching(self, f: dict) -> bool:
        """The simulator sees both feet, both hands and both thighs touching."""
        hands = all(any(link in f["touching"] for link in self.limbs.hand_links[h]) for h in HANDS)
        return hands and all(link in f["touching"] for link in self.limbs.foot_links + tuple(THIGH_LINKS.values()))

    def step(self, action):
        a = self._check_action(action)
        if not self.action_masks()[a]:
            a = 0  # masked: wait
        if a in (1, 2):
            self._grasp(HANDS[a - 1])
        elif a == 3:
            self._lower()
        self._run(self.ticks_per_decision)
        self._update_contacts(dict(self._episode.link_forces()))
        f = self._features()
        fall = self._fall(f)
        hands_on = all(self.limbs.hand_contacts[h] in f["contact_force"] for h in HANDS)
        shares = self._shares(f)
        success = (
            fall is None and self._seated and hands_on and self._all_touching(f)
            and all(shares[k] >= v for k, v in self.min_shares.items())
            and abs(sum(shares.values()) - 1.0) <= self.rest_tolerance
            and f["ctrl"].robustness > 0 and f["ctrl"].status == "ok"
        )
        reward = -0.01 + (10.0 if success else 0.0) - (10.0 if fall is not None else 0.0)
        terminated = success or fall is not None
        if terminated:
            self._needs_reset = True
        info = self._info(f, success=success, fall=fall, seated=self._seated, weight_shares=shares, params=dict(self.params))
        return self._observe(f), float(reward), terminated, False, info
