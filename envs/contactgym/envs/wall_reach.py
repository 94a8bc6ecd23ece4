"""``contactgym/WallReach-v0``: pushed forward, the humanoid may catch itself on a
wall with its hands (Saab et al., experiment C). The agent decides when, and with
which hand, to reach; the controller's ``reach`` option executes the decision
(pre-contact point 10 cm off the wall, along the normal, contact on touch).
"""

from __future__ import annotations

import numpy as np

from contactgym.envs.geometry import PAD_ON_WALL, rot_z
from contactgym.envs.base import HANDS, ContactEnv



class WallReachEnv(ContactEnv):
    """Balance after a forward push, with a wall ahead to lean on.

    Each episode the robot stands (0.3 s of settling, not part of the episode),
    then a push at the chest, forward, lasts ``push_duration``; its force is drawn
    in ``push_force`` so that the weaker pushes are absorbed by the standing
    controller and the stronger ones topple the robot unless a hand catches it.
    A wall stands ahead at ``wall_distance`` with ``wall_height`` and ``wall_yaw``.

    **Actions** (``Discrete(5)``); invalid ones are masked by :meth:`action_masks`:

    ===  ===========================  ========================================
    id   action                       valid when
    ===  ===========================  ========================================
    0    wait                         always
    1    reach with the left hand     the left hand is idle
    2    reach with the right hand    the right hand is idle
    3    reach with both hands        both hands are idle
    4    release both hands           a hand reaches or is in contact
    ===  ===========================  ========================================

    A reach goes to the wall point at the hand's lateral offset (+-0.25 m) and
    ``hand_height``, through a point 5 cm off the wall; the contact (5 x 5 cm,
    mu 0.7) is made when the simulator detects the touch. The first reach
    removes the CoM and chest tasks (the paper's experiment C does not control
    the CoM): from then on the robot leans on the wall or falls.

    The first decision comes ``reaction_delay`` (50 ms) into the push, when the
    CoM velocity already tells how strong it is (about 0.07 m/s after 120 N,
    0.15 m/s after 260 N); the push itself is not observed. A reach takes about
    0.5 s to the wall, so it must start at that first decision. Pushes below
    about 200 N are absorbed on the feet. After a stronger one the hands catch a
    wall up to about 1.3 m away (a few catches miss: the head hits first); after a
    weak one, reaching for a wall beyond about 1.3 m is a fall. On the 100
    held-out seeds of ``agents/evaluate.py``: reaching at once after the strong
    pushes only succeeds 94 times, reaching at once always 91, never reaching 57.

    **Observation**: see :class:`contactgym.envs.base.ContactEnv` (33 entries);
    the hand targets are the wall points above, set from the start of the
    episode, so the hand-to-target distances tell how far the wall is.

    **Reward**: ``+10`` on success, ``-10`` on a fall, ``-0.5`` per contact made,
    ``-0.01 * mean((tau / 100 N m)^2)`` per step (effort).

    **Success** (terminated): after the push, the CoM speed stays below 0.05 m/s
    for 0.5 s with both feet on the floor. **Fall** (terminated): the pelvis below
    0.25 m, a link other than the feet and hands touching, the simulation ending
    (diverged, non-finite torques) or the controller infeasible for 0.5 s.
    **Truncated**: the time limit (4 s = 40 steps at 10 Hz, by ``gymnasium.make``).

    **Reset options** fix the episode's parameters: ``push_force`` (N),
    ``wall_distance`` (m), ``wall_height`` (m), ``wall_yaw`` (deg).

    ``info``: ``success``, ``fall`` (reason or None), ``contacts_made``, and the
    diagnostics of :meth:`ContactEnv._info` (contacts, forces, robustness,
    option phases, controller time per tick, controller-simulator consistency).
    """

    ACTIONS = ("wait", "reach_left", "reach_right", "reach_both", "release")
    SCENE = "wall"
    SCENE_PARAMS = {
        "push_force": "episode.push_force",
        "wall_distance": "wall[0].distance",
        "wall_height": "wall[0].height",
        "wall_yaw": "wall[0].yaw",
    }
    push_duration = 0.2
    #: Time from the push's onset to the first decision, s: the agent decides on a
    #: push it has sensed (a decision before the push could only guess its strength).
    reaction_delay = 0.05
    hand_height = 1.15
    #: Reach gain: a constant kp = 300 (``(l0, linf, beta) = (300, 300, 0)`` in (49)).
    #: The paper's adaptive gain (450, 15, 100) is 15 far from the target, too slow
    #: for a hand to beat the fall to the wall (the head hit the wall first).
    reach_gain = (300.0, 300.0, 0.0)
    #: Rotor inertia factor (see :class:`ContactEnv`), higher than the default: it keeps
    #: the light head and wrist joints stable through the impacts of a catch.
    armature = 3e-3
    approach = 0.05
    #: A reach gives up balancing on the feet: as in the paper's experiment C the
    #: CoM is no longer controlled (and the chest no longer held upright), so the
    #: robot leans into the wall with its hands.
    released_tasks = ("com", "chest")
    min_pelvis_height = 0.25
    calm_speed = 0.05
    calm_time = 0.5

    # ------------------------------------------------------------ scene
    def _hand_target(self, hand: str) -> tuple[np.ndarray, np.ndarray]:
        r = rot_z(self.params["wall_yaw"])
        y = 0.25 if hand == "left" else -0.25
        p = r @ np.array([self.params["wall_distance"], y, 0.0]) + np.array([0.0, 0.0, self.hand_height])
        return p, r @ PAD_ON_WALL

    # ------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params = self._draw_params(options)
        self._start(settle=0.3)
        self._episode.controller.reach_gain = self.reach_gain
        for h in HANDS:
            self._hands[h]["target"] = self._hand_target(h)[0]
        self._episode.push("chest", [self.params["push_force"], 0.0, 0.0], duration=self.push_duration)
        # The first decision comes `reaction_delay` into the push (see the class docs).
        self._run(int(round(self.reaction_delay / self._episode.control_dt)))
        self._calm = 0.0
        self._contacts_made = 0
        f = self._features()
        return self._observe(f), self._info(f, success=False, fall=None, contacts_made=0, params=dict(self.params))

    def action_masks(self) -> np.ndarray:
        busy = {h: self._hand_busy(h) for h in HANDS}
        return np.array([True, not busy["left"], not busy["right"], not (busy["left"] or busy["right"]), busy["left"] or busy["right"]])

    def step(self, action):
        a = self._check_action(action)
        if not self.action_masks()[a]:
            # An invalid action (masked for MaskablePPO) is a wait: a reach while the
            # hand is busy or a release with nothing to release changes nothing.
            a = 0
        hands = {1: ("left",), 2: ("right",), 3: ("left", "right")}.get(a, ())
        ctrl = self._episode.controller
        for task in self.released_tasks if hands else ():
            if task in ctrl.task_names:
                ctrl.remove_task(task)
        for h in hands:
            p, r = self._hand_target(h)
            self._reach(h, p, r, approach=self.approach)
        if a == 4:
            for h in HANDS:
                self._release(h)
        made = self._run_decision()
        self._contacts_made += made

        f = self._features()
        fall = self._fall(f)
        feet_down = all(link in f["touching"] for link in self.limbs.foot_links)
        com_speed = self._max_com_speed()
        if self.time > self.push_duration and com_speed < self.calm_speed and feet_down:
            self._calm += 1.0 / self.decision_hz
        else:
            self._calm = 0.0
        success = fall is None and self._calm >= self.calm_time - 1e-9
        tau = np.asarray(f["ctrl"].tau)
        reward = -0.5 * made - 0.01 * float(np.mean((tau / 100.0) ** 2))
        if fall is not None:
            reward -= 10.0
        elif success:
            reward += 10.0
        terminated = fall is not None or success
        if terminated:
            self._needs_reset = True
        info = self._info(f, success=success, fall=fall, contacts_made=self._contacts_made, com_speed=com_speed, params=dict(self.params))
        return self._observe(f), float(reward), terminated, False, info

    def _max_com_speed(self) -> float:
        """Largest CoM speed over the last step's ticks (finite differences of the
        recorded CoM), m/s."""
        com = self._episode.records()["com"][-(self.ticks_per_decision + 1):]
        if len(com) < 2:
            return 0.0
        return float(np.max(np.linalg.norm(np.diff(com, axis=0), axis=1)) / self._episode.control_dt)
