"""``contactgym/Brace-v0``: pushed again and again from varying directions, the
humanoid may brace itself on the walls around it with its hands,
and should let go and stand free again once it is stable. The agent decides when,
where and with which hand to make and break contacts; the controller's options
execute the decisions (``reach``, ``release``, and ``recover``: the CoM pushed back
over the feet, then the hands released).
"""

from __future__ import annotations

import math

import numpy as np

from contactgym.envs.base import HANDS, ContactEnv
from contactgym.envs.geometry import PAD_ON_WALL, rot_z
from contactgym.envs.wall_reach import WallReachEnv
from contactgym.specs import Recover

#: The surface slots (walls) and their entries in ``models/scenes/brace.toml``.
SURFACES = ("wall_ahead", "wall_left", "wall_right")
_ENTRIES = ("wall[0]", "wall[1]", "wall[2]")
#: Observation entries per surface slot, after the 33 of :class:`ContactEnv`.
SLOT_SIZE = 6
#: Reach sides: the hands an action moves.
_SIDES = {"left": ("left",), "right": ("right",), "both": ("left", "right")}


def _actions() -> tuple[str, ...]:
    reaches = tuple(f"reach_{side}_{s}" for s in SURFACES for side in _SIDES)
    return ("wait",) + reaches + ("release_left", "release_right", "recover")


class BraceEnv(ContactEnv):
    """Stand through 3-5 pushes, bracing on the walls around when a push is too
    strong for the feet, with the hands free whenever possible.

    **Scene** (``models/scenes/brace.toml``, drawn each episode): a wall ahead, 0.7-1.0 m
    away, always stands, with one or both of the walls to the left and to the right,
    0.9-1.2 m away, chosen at random (``surfaces``, 2 or 3, counts them all); each is
    turned by up to 10 degrees. Pushes at the chest: ``pushes`` (3-5) of them, the
    first at ``first_push`` (0.5-1.5 s), the next ones 2-3.2 s apart, each in its own
    direction (toward one of the standing walls, turned by up to 20 degrees) and of its
    own duration (0.15-0.3 s); a push toward the wall ahead has 25-50 N s, one toward a
    side wall 15-45 N s. Onsets fall on the decision grid, so a push starts with the
    step it is due in (the agent sees it one decision later). On the feet alone the
    robot takes about 40 N s forward (less for the shorter pushes) and every sideways
    push of the range; a reach of both hands to the wall ahead at the first decision
    after a stronger forward push catches it in most cases, and ``recover`` then brings
    it back to standing. (Session 18's redesign: with the side walls 0.5-0.8 m away
    and 15-60 N s in every direction, the head met a side wall on sideways pushes the
    feet took, one-hand catches on a side wall turned the body about the hand, and a
    probe that knew every push stood 0.57 of the episodes against never-reach's 0.49.)
    A table at hip height ahead was tried as a fourth surface and left out: falling
    forward, the chest lands on it before the hands.

    **Status**: open. On the 100 held-out seeds (MuJoCo) never reaching stands 0.57
    of the episodes, brace-and-hold 0.22 and the capture-point rule 0.28: they reach
    late (the capture point leaves the support some 0.3 s after the push) and give
    up the CoM task on the way. A probe outside the package that knew each push
    (both hands to the wall ahead at the first decision after a forward push above
    40 N s, ``recover`` 1 s later) stands 0.77. MaskablePPO (60 000 steps, three
    training seeds) learns to wait: 0.56, 0.57, 0.57, the outcomes of never-reach
    (README, "Brace-v0, where it stands").

    **Actions** (``Discrete(13)``); invalid ones are masked by :meth:`action_masks`
    (and are a wait). One id per (wall, hands) pair rather than a ``MultiDiscrete``
    (verb, wall, hands): the mask then says exactly which reaches are possible, where
    independent masks per component would still let the agent sample invalid
    combinations (a release with a wall, a reach to a wall that does not stand).

    =======  =====================================  ===================================
    id       action                                 valid when
    =======  =====================================  ===================================
    0        wait                                   always
    1-9      reach wall ``s`` (0 ahead, 1 left,     the wall stands, the hand(s) idle;
             2 right) with the left (k = 0), right  id ``1 + 3 s + k``
             (1) or both (2) hands
    10, 11   release the left, the right hand       that hand reaches or holds
    12       recover                                leaning (no CoM task), no recover
                                                    running
    =======  =====================================  ===================================

    A reach goes to the point of the wall in front of the chest at 1.15 m height,
    shifted by 0.25 m to the hand's side, through a point 5 cm off it, and makes the
    contact (5 x 5 cm, mu 0.7) on the touch. It gives up balancing on the feet, as
    in WallReach: the CoM and chest tasks are removed (and a running recover is
    cancelled). ``recover`` brings them back (the ``Recover`` option): the CoM moves
    to the standing CoM above the feet's centre along a 0.5 s minimum-jerk path, the
    chest upright, pushing the body off the wall; when the capture point comes
    within 7 cm of that centre the hands are released (if the hands cannot push it
    that far they hold on, and the recover gives up after 5 s). Not recovering
    costs the hands' time in contact.

    **Observation** (51 entries): the 33 of :class:`ContactEnv` (the hand targets
    of entries 28-29 are those of the hands' last reaches), then per wall ``s``
    (entries ``33 + 6 s`` on): whether it stands (1 or 0), the horizontal unit
    vector from the CoM to the wall's nearest point (world x, y), the CoM's
    horizontal distance to it (m), and the distances of the left and right hand
    (pads) to the points a reach of that hand would go to (m); zeros for a wall
    that does not stand. The pushes are not observed.

    **Reward**: ``-0.2`` per second and hand in contact, ``-0.5`` per contact made,
    ``-10`` on a fall, ``+10`` at the end of the episode when the robot stands on its
    feet with both hands free (success).

    **Termination**: a fall (the pelvis below 0.25 m, a link other than the feet
    and hands touching, the simulation ending or the controller infeasible for
    0.5 s); the end of the episode (``time_limit``, 15 s = 150 steps at 10 Hz), where
    ``success`` is decided.

    **Reset options** fix the episode's parameters: ``surfaces``, ``pushes``,
    ``first_push``, and the scene's ``wall_ahead_distance``, ``wall_ahead_yaw``,
    ``wall_left_distance``, ``wall_left_yaw``, ``wall_right_distance``,
    ``wall_right_yaw``; the per-push draws and the choice of walls come from the seed.

    ``info``: ``success``, ``fall``, ``contacts_made``, ``hand_seconds``,
    ``standing`` (the walls of the episode), ``pushes`` (onset s, angle deg,
    force N, duration s), and the diagnostics of :meth:`ContactEnv._info`.
    """

    ACTIONS = _actions()
    SCENE = "brace"
    SCENE_PARAMS = {
        "wall_ahead_distance": "wall[0].distance",
        "wall_ahead_yaw": "wall[0].yaw",
        "wall_left_distance": "wall[1].distance",
        "wall_left_yaw": "wall[1].yaw",
        "wall_right_distance": "wall[2].distance",
        "wall_right_yaw": "wall[2].yaw",
        "surfaces": "episode.surfaces",
        "pushes": "episode.pushes",
        "first_push": "episode.first_push",
    }
    #: Per-push draws: name -> the range's key in the scene file.
    PUSH_RANGES = {"gap": "episode.push_gap", "jitter": "episode.push_jitter", "impulse_ahead": "episode.push_impulse_ahead",
                   "impulse_side": "episode.push_impulse_side", "duration": "episode.push_duration"}
    #: Directions of the pushes (deg from +x, the direction of the force), one per
    #: surface slot: ahead, to the left, to the right. Each push is drawn toward one of
    #: the standing walls, then turned by its ``jitter``.
    PUSH_SECTORS = (0.0, 90.0, -90.0)
    OBS_SIZE = 33 + SLOT_SIZE * len(SURFACES)
    # A catch on a wall as in WallReach (see there): the reach's height, gain, approach,
    # the tasks a reach removes, the armature, and the pelvis height of a fall.
    hand_height = WallReachEnv.hand_height
    reach_gain = WallReachEnv.reach_gain
    approach = WallReachEnv.approach
    released_tasks = WallReachEnv.released_tasks
    armature = WallReachEnv.armature
    min_pelvis_height = WallReachEnv.min_pelvis_height
    #: Lateral offset of a hand's target from the point in front of the chest (m).
    hand_offset = 0.25
    #: Duration of the recover's CoM path (s).
    recover_duration = 0.5
    hand_cost = 0.2
    contact_cost = 0.5

    def __init__(self, time_limit: float = 15.0, **kwargs):
        super().__init__(time_limit=time_limit, **kwargs)
        self._push_ranges = {k: self.scene.ranges()[key] for k, key in self.PUSH_RANGES.items()}
        self.pushes: list[dict] = []
        self.standing: tuple[str, ...] = ()

    # ------------------------------------------------------------ scene
    def _omitted(self) -> tuple[str, ...]:
        return tuple(e for s, e in zip(SURFACES, _ENTRIES) if s not in self.standing)

    def _draw_episode(self) -> None:
        """The surfaces that stand and the pushes, from the episode's generator."""
        rng = self.np_random
        sides = int(self.params["surfaces"]) - 1
        self.standing = (SURFACES[0],) + tuple(SURFACES[1 + i] for i in sorted(rng.permutation(len(SURFACES) - 1)[:sides]))
        self.pushes = []
        onset = self.params["first_push"]
        for k in range(int(self.params["pushes"])):
            draw = {name: float(rng.uniform(*r)) for name, r in self._push_ranges.items()}
            slot = SURFACES.index(self.standing[int(rng.integers(len(self.standing)))])
            angle = self.PUSH_SECTORS[slot] + draw["jitter"]
            impulse = draw["impulse_ahead"] if slot == 0 else draw["impulse_side"]
            if k > 0:
                onset += draw["gap"]
            t = round(onset * self.decision_hz) / self.decision_hz
            if t + draw["duration"] < self.time_limit:
                self.pushes.append({"onset": t, "angle": angle, "force": impulse / draw["duration"], "duration": draw["duration"]})

    def _target(self, slot: int, hand: str, q=None) -> tuple[np.ndarray, np.ndarray]:
        """The pad pose a reach of ``hand`` to surface ``slot`` goes to, from the
        chest's position at ``q`` (default: now)."""
        q = self._episode.q if q is None else q
        _, chest = self.model.frame_placement(q, "chest")
        side = 1.0 if hand == "left" else -1.0
        name = SURFACES[slot]
        r = rot_z(self.params[f"{name}_yaw"])
        inward, tangent = r[:, 0], r[:, 1]
        depth = self.params[f"{name}_distance"] - float(chest[:2] @ inward[:2])
        p = chest + depth * inward + side * self.hand_offset * tangent
        p[2] = self.hand_height
        return p, r @ PAD_ON_WALL

    def _nearest(self, slot: int, com: np.ndarray) -> np.ndarray:
        """The wall's nearest point to the CoM, horizontally (x, y)."""
        name = SURFACES[slot]
        r = rot_z(self.params[f"{name}_yaw"])
        inward = r[:2, 0]
        depth = self.params[f"{name}_distance"] - float(com[:2] @ inward)
        return com[:2] + depth * inward

    # ------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.params = self._draw_params(options)
        self._draw_episode()
        self._start(settle=0.3)
        self._episode.controller.reach_gain = self.reach_gain
        self._stand_com = np.asarray(self.model.com(self._episode.q), float)
        self._next_push = 0
        self._contacts_made = 0
        self._hand_seconds = 0.0
        self._recover_id = None
        f = self._features()
        return self._observe(f), self._info(f, success=False, fall=None, contacts_made=0, hand_seconds=0.0)

    def _leaning(self) -> bool:
        return "com" not in self._episode.controller.task_names

    def _recovering(self) -> bool:
        if self._recover_id is None:
            return False
        return self._episode.controller.option_status(self._recover_id) in ("approach", "normal")

    def action_masks(self) -> np.ndarray:
        idle = {h: not self._hand_busy(h) for h in HANDS}
        mask = np.zeros(len(self.ACTIONS), dtype=bool)
        mask[0] = True
        for slot, name in enumerate(SURFACES):
            if name in self.standing:
                for k, hands in enumerate(_SIDES.values()):
                    mask[1 + 3 * slot + k] = all(idle[h] for h in hands)
        n = 1 + 3 * len(SURFACES)
        mask[n] = not idle["left"]
        mask[n + 1] = not idle["right"]
        mask[n + 2] = self._leaning() and not self._recovering()
        return mask

    def _lean(self) -> None:
        """Gives up balancing on the feet (removes the CoM and chest tasks, cancels a recover)."""
        ctrl = self._episode.controller
        if self._recover_id is not None:
            ctrl.cancel_option(self._recover_id)
            self._recover_id = None
        for task in self.released_tasks:
            if task in ctrl.task_names:
                ctrl.remove_task(task)

    def _recover(self, f: dict) -> None:
        """Starts the ``Recover`` option: back to the standing CoM above the feet's
        centre, then the hands in contact released; pending reaches are cancelled."""
        ctrl = self._episode.controller
        for h in HANDS:
            if self._hand_phase(h) in ("approach", "normal"):
                ctrl.cancel_option(self._hands[h]["option"])
                self._hands[h]["option"] = None
        contacts = [self.limbs.hand_contacts[h] for h in HANDS if self.limbs.hand_contacts[h] in ctrl.contact_names]
        target = [float(f["centre"][0]), float(f["centre"][1]), float(self._stand_com[2])]
        self._recover_id = ctrl.start_option(Recover(
            target, duration=self.recover_duration, upright="chest", release=tuple(contacts), priority=10, timeout=5.0,
        ))

    def step(self, action):
        a = self._check_action(action)
        if not self.action_masks()[a]:
            a = 0
        name = self.ACTIONS[a]
        if name.startswith("reach_"):
            _, side, surface = name.split("_", 2)
            slot = SURFACES.index(surface)
            self._lean()
            for h in _SIDES[side]:
                p, r = self._target(slot, h)
                self._reach(h, p, r, approach=self.approach)
        elif name.startswith("release_"):
            self._release(name.split("_", 1)[1])
        elif name == "recover":
            self._recover(self._features())
        while self._next_push < len(self.pushes) and self.pushes[self._next_push]["onset"] <= self.time + 1e-9:
            p = self.pushes[self._next_push]
            ang = math.radians(p["angle"])
            self._episode.push("chest", [p["force"] * math.cos(ang), p["force"] * math.sin(ang), 0.0], duration=p["duration"])
            self._next_push += 1
        made = self._run_decision()
        self._contacts_made += made

        f = self._features()
        fall = self._fall(f)
        in_contact = sum(self.limbs.hand_contacts[h] in f["contact_force"] for h in HANDS)
        dt = 1.0 / self.decision_hz
        self._hand_seconds += in_contact * dt
        ended = fall is None and self.time >= self.time_limit - 1e-9
        feet_down = all(link in f["touching"] for link in self.limbs.foot_links)
        success = ended and in_contact == 0 and feet_down and not self._leaning()
        reward = -self.hand_cost * in_contact * dt - self.contact_cost * made
        if fall is not None:
            reward -= 10.0
        elif success:
            reward += 10.0
        terminated = fall is not None or ended
        if terminated:
            self._needs_reset = True
        info = self._info(f, success=success, fall=fall, contacts_made=self._contacts_made, hand_seconds=self._hand_seconds)
        return self._observe(f), float(reward), terminated, False, info

    # ------------------------------------------------------------ observation, info
    def _observe(self, f: dict) -> np.ndarray:
        o = super()._observe(f)
        q, com = f["q"], f["com"]
        pads = {h: self.model.frame_placement(q, self.limbs.hand_frames[h])[1] for h in HANDS}
        for slot, name in enumerate(SURFACES):
            if name not in self.standing:
                continue
            k = 33 + SLOT_SIZE * slot
            d = self._nearest(slot, com) - com[:2]
            dist = float(np.linalg.norm(d))
            o[k] = 1.0
            o[k + 1:k + 3] = d / dist if dist > 1e-9 else 0.0
            o[k + 3] = dist
            for j, h in enumerate(HANDS):
                o[k + 4 + j] = np.linalg.norm(pads[h] - self._target(slot, h, q)[0])
        return np.clip(np.nan_to_num(o, nan=0.0, posinf=10.0, neginf=-10.0), -10.0, 10.0).astype(np.float32)

    def _info(self, f: dict, **extra) -> dict:
        return super()._info(f, standing=list(self.standing), pushes=[dict(p) for p in self.pushes], params=dict(self.params),
                             **extra)
