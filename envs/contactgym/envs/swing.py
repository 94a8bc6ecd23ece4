"""``contactgym/Swing-v0``: the head tracks a forward sinusoid on a small support
(Saab et al., experiment A); a table edge is within reach of the right gripper,
and a hand contact on it widens the support when the ZMP saturates.
"""

from __future__ import annotations

import math

import numpy as np

from contactgym.envs.base import ContactEnv
from contactgym.envs.geometry import PAD_ON_TOP
from contactgym.specs import Contact, PostureTask, PoseTask

#: Reward at the time limit reached without a fall (the success).
SUCCESS_BONUS = 10.0



class SwingEnv(ContactEnv):
    """Head swing on a 4 cm support square under each ankle, with an optional hand contact.

    The stack follows Saab et al., experiment A (VII-B), whose SOT is
    (39) < (22) < (38) < (51) < (52) < e_head < (40):

    * the controller's feet are 4 x 4 cm squares centred under the ankles
      (``l_foot_square``, ``r_foot_square``, replacing the standing stack's
      full-sole contacts at reset); the simulated soles are larger, so a
      saturated ZMP does not tip the robot over its soles;
    * e_head, eq. (47) with the constant gain ``lambda_p`` = 250, on the x
      translation of the ``head`` frame (the head link's origin, on the neck's
      pitch axis, above the ankles), tracking ``x_c + A sin(2 pi f t)`` with
      ``x_c`` 2 cm ahead of the head's standing position;
    * the levels (39), (22), (38), (51), (52) and (40) are the controller's own
      (with every environment's ``forces_first``: (38) above (22)).

    Departures, each needed on this robot in this closed loop (10 ms control):

    * the standing stack's CoM and chest tasks are removed (the paper has none),
      but two posture tasks stay below the head: the legs' joints (hips, knees,
      ankles) held at kp 25 right below it (priority 6), and the standing
      stack's whole-body posture (kp 25, priority 30). Without the legs' task the
      head's swing is made by leaning from the ankles: the CoM follows the head
      beyond the 2 cm half-square and, with no task holding it, never comes
      back (the robot falls within 2 s at 0.3 Hz); with it the head swings from
      the chest and the CoM moves about 1.7 cm peak to peak;
    * before the head task starts, the standing stack's CoM task moves the CoM
      above the ankles' midpoint for 1 s (the standing configuration has it
      0.9 cm ahead: without this the ZMP sits on the squares' front edge for
      57 % of the 0.3 Hz swing);
    * the hand contact's friction coefficient in the controller is 0.1, the
      paper's value at the gripper (it uses K = 0.1 for the robustness
      criterion; its solver contact is slidingless). With 0.7 (the other
      environments' value, above the table's 0.6) the controller asks for
      tangential forces the table cannot give: the pad slides back off the
      table's near edge and the robot falls; with 0.5 it still slides 7 cm in 11 s.

    A table top (at ``table_height``, centred at ``table_x``) is ahead on the
    robot's right, a little above and ahead of the hanging right gripper, which
    can put its pad on it (5 cm from its near edge).

    **Actions** (``Discrete(3)``): 0 no change; 1 add the right-hand contact (a
    reach to the table top, 5 cm behind the edge, valid when the hand is idle);
    2 release it (valid when the hand reaches or is in contact).

    **Observation**: see :class:`contactgym.envs.base.ContactEnv` (33 entries);
    the right hand's target is the table point.

    **Reward** per step: ``-20 * mean |head error|`` (m, sampled every 20 ms),
    ``-0.05`` while the hand is in contact, ``-10`` on a fall (terminated), ``+10``
    at the time limit without a fall (the success). Without that bonus a fall cost
    less than it saved (the head-error terms of the steps it cut off), so that
    waiting, which falls more often than a well-timed contact, had the higher return.
    **Truncated**: the time limit (8 s = 80 steps at 10 Hz). ``info["success"]``:
    the time limit reached without a fall.

    **Reset options**: ``frequency`` (Hz), ``amplitude`` (m), ``table_x`` (m),
    ``table_height`` (m), and ``swing_start`` (s, default 0: the head holds ``x_c``
    until then, e.g. to make the hand contact first).
    """

    ACTIONS = ("none", "add_hand_contact", "release")
    SCENE = "swing"
    SCENE_PARAMS = {
        "frequency": "episode.frequency",
        "amplitude": "episode.amplitude",
        "table_x": "table[0].x",
        "table_height": "table[0].height",
    }
    SETTINGS = {"swing_start": ((0.0, 10.0), 0.0)}
    support_size = 0.04
    head_gain = 250.0
    chunk_ticks = 2
    #: The head operational point, and the swing's centre ``x_c`` from its standing x (m).
    head_frame = "head"
    head_centre = 0.02
    #: Gain of the legs' posture task below the head task.
    legs_gain = 25.0
    #: Time the CoM task has to centre the CoM above the ankles before the swing stack, s.
    centre_time = 1.0
    #: Friction coefficient of the hand contact in the controller.
    hand_mu = 0.1

    def __init__(self, time_limit: float = 8.0, **kwargs):
        super().__init__(time_limit=time_limit, **kwargs)

    def _table_point(self) -> np.ndarray:
        """The right pad's contact point: on the top, 5 cm from its near edge."""
        return np.array([self.params["table_x"] - 0.15, -0.25, self.params["table_height"]])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params = self._draw_params(options)
        self._start(settle=0.0)
        ep = self._episode
        for name, frame in zip(self.limbs.foot_contacts, self.limbs.foot_frames):
            ep.controller.remove_contact(name)
            ep.controller.add_contact(Contact(name + "_square", frame, size=(self.support_size, self.support_size), mu=0.8))
        self._centre_com()
        self._swing_stack()
        ep.step(int(round(0.3 / ep.control_dt)))
        ep.clear_records()
        self._t0 = ep.time
        self._hands["right"]["target"] = self._table_point()
        self._errors: list[float] = []
        f = self._features()
        return self._observe(f), self._info(f, head_error=0.0, fall=None, success=False, params=dict(self.params))

    def _centre_com(self) -> None:
        """Moves the CoM above the ankles' midpoint (the squares' centre) with the
        standing stack's CoM task."""
        ep = self._episode
        q = np.asarray(ep.q)
        ankles = np.mean([self.model.frame_placement(q, s)[1] for s in self.limbs.foot_frames], axis=0)
        ep.controller.set_task_reference("com", target=[ankles[0], ankles[1], self.model.com(q)[2]])
        out = ep.step(int(round(self.centre_time / ep.control_dt)))
        if out["status"] != "running":
            raise RuntimeError(f"the robot did not settle: {out['status']} ({out['status_detail']})")

    def _swing_stack(self) -> None:
        """Replaces the standing stack's CoM and chest tasks by the head task (its
        target, ``x_c``, set from the first step on) and the legs' posture at the
        current configuration (see the class docstring)."""
        ep = self._episode
        q = np.asarray(ep.q)
        for name in ("com", "chest"):
            ep.controller.remove_task(name)
        _, head = self.model.frame_placement(q, self.head_frame)
        self._head0 = float(head[0]) + self.head_centre
        mask = [True, False, False, False, False, False]
        ep.controller.add_task(PoseTask("head", self.head_frame, head, mask=mask, priority=5, kp=self.head_gain))
        legs = [n.split("_", 1)[1].startswith(("hip", "knee", "ankle")) for n in self.model.joint_names]
        ep.controller.add_task(PostureTask("legs", q[7:], mask=legs, priority=6, kp=self.legs_gain))

    def _reference(self, t: float) -> tuple[float, float, float]:
        """Head x reference, velocity, acceleration: ``x_c`` until ``swing_start``,
        then the sinusoid."""
        t = t - self.params["swing_start"]
        if t < 0:
            return self._head0, 0.0, 0.0
        w = 2.0 * math.pi * self.params["frequency"]
        a = self.params["amplitude"]
        return self._head0 + a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t)

    def _track(self, t: float) -> None:
        ep = self._episode
        _, head = self.model.frame_placement(ep.q, self.head_frame)
        x, xd, xdd = self._reference(t)
        self._errors.append(abs(float(head[0]) - self._reference(t)[0]))
        target = np.array([x, head[1], head[2]])
        ep.controller.set_task_reference("head", target=target, velocity=[xd, 0, 0, 0, 0, 0], acceleration=[xdd, 0, 0, 0, 0, 0])

    def action_masks(self) -> np.ndarray:
        busy = self._hand_busy("right")
        return np.array([True, not busy, busy])

    def step(self, action):
        a = self._check_action(action)
        if not self.action_masks()[a]:
            a = 0  # masked: no change
        if a == 1:
            self._reach("right", self._table_point(), PAD_ON_TOP, mu=self.hand_mu)
        elif a == 2:
            self._release("right")
        self._errors = []
        self._run(self.ticks_per_decision, chunk=self.chunk_ticks, before_chunk=self._track)
        f = self._features()
        fall = self._fall(f)
        err = float(np.mean(self._errors)) if self._errors else 0.0
        in_contact = self.limbs.hand_contacts["right"] in f["contact_force"]
        reward = -20.0 * err - (0.05 if in_contact else 0.0)
        if fall is not None:
            reward -= 10.0
            self._needs_reset = True
        success = fall is None and self.time >= self.time_limit - 1e-9
        if success:
            reward += SUCCESS_BONUS
        info = self._info(f, head_error=err, fall=fall, success=success, params=dict(self.params))
        return self._observe(f), float(reward), fall is not None, False, info
