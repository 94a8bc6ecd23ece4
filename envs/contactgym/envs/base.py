"""The common part of the contactgym environments: one agent step is one
decision; between decisions the closed loop (physics world, rapier or MuJoCo, + whole-body
controller, :class:`contactgym.Episode`) runs many control ticks in Rust with
the GIL released. Subclasses choose the scene, the disturbance, the actions and
the reward; this class assembles the observation, the ``info`` diagnostics, the
termination tests and the bookkeeping of the hands' options.

Rates: the decision rate is ``decision_hz`` (10 Hz by default). The closed loop
runs at ``control_dt`` = 10 ms with ``physics_dt`` = 5 ms (two physics steps per
tick, torques held): about 10x faster than the simulator's validated 2 ms / 1 ms
default, at the price of a coarser controller/simulator agreement (reported in
``info["consistency"]``). The joints have a rotor inertia (armature, the same in
the simulator and the controller). Self-collisions are off (the controller does not avoid
them) and the contact-force level comes before the non-motion level
(``forces_first``) so that a robot that tips over is driven with physical
contact forces.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from contactgym import _core
from contactgym.envs.geometry import GRAVITY, capture_point, convex_hull, signed_distance
from contactgym.robot import HANDS, humanoid_limbs, humanoid_model, humanoid_profile
from contactgym.scenes import SceneFile
from contactgym.specs import Reach, Release



def contact_slot(name: str) -> int | None:
    """Index of the observation slot of the humanoid's contact ``name`` (feet 0, 1;
    left hand 2, right hand 3), or ``None`` (see :meth:`contactgym.robot.Limbs.contact_slot`)."""
    return humanoid_limbs().contact_slot(name)


#: Option phase codes in the observation (divided by 3).
PHASES = {"idle": 0.0, "approach": 1.0, "normal": 2.0, "contact": 3.0}
#: Bound of every observation entry (values are clipped to it).
OBS_BOUND = 10.0
#: Default physics step per engine, s (``physics_dt=None``). rapier: 5 ms, two steps
#: per 10 ms control tick. MuJoCo: the same 5 ms, so that the engines are compared at
#: one step (at 2.5 ms the wall outcomes are no closer: see the README).
PHYSICS_DT = {"rapier": 0.005, "mujoco": 0.005}

class ContactEnv(gym.Env):
    """Base class; see the module docstring.

    ``physics`` names the engine that simulates the robot (``"rapier"``, the default,
    or ``"mujoco"``); an unknown name is a ``ValueError`` listing the choices.
    ``physics_dt=None`` takes the engine's default step (:data:`PHYSICS_DT`).

    ``info`` holds deterministic diagnostics only (the same seed and actions give
    the same ``info``, which the environment checkers require); with
    ``timing=True`` it also holds ``tick_time_us``, the controller's mean wall
    time per tick over the step (a measurement, so not reproducible).

    Observation layout (all ``float32``,
    clipped to +-10, distances in m, velocities in m/s, forces divided by m g):

    ==========  ====  ==========================================================
    index       size  content
    ==========  ====  ==========================================================
    0-2         3     CoM minus the support polygon's centroid (x, y), CoM height
    3-5         3     CoM velocity (world)
    6           1     signed distance of the CoM's projection to the support
                      polygon's edge (positive inside)
    7-8         2     capture point minus the support centroid (x, y)
    9           1     signed distance of the capture point to the polygon's edge
    10-11       2     controller ZMP minus the support centroid (x, y), 0 if none
    12-15       4     base orientation quaternion (x, y, z, w), w >= 0
    16-18       3     base angular velocity (base axes)
    19-22       4     contact flags: left foot, right foot, left hand, right hand
    23-26       4     the same contacts' normal forces (controller), / m g
    27          1     robustness criterion (VI-C), / m g, clipped
    28-29       2     left / right hand to its target (the environment's
                      contact point for that hand), m; 0 without a target
    30-31       2     left / right hand option phase: idle 0, approach 1/3,
                      normal 2/3, in contact 1
    32          1     episode time / time limit
    ==========  ====  ==========================================================
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}
    OBS_SIZE = 33
    #: Rotor inertia per joint, ``armature * effort limit`` (kg m^2), in the simulator
    #: and the controller alike; ``None``: the robot profile's (geared joints of an
    #: HRP-2-class robot). It keeps the light distal links stable at the 5 ms physics
    #: step through falls and impacts.
    armature: float | None = None

    #: Links allowed to touch the scene besides the robot profile's (feet and hands;
    #: others touching with more than ``forbidden_force`` N end the episode as a fall).
    extra_touch_links: tuple[str, ...] = ()

    def __init__(
        self,
        decision_hz: float = 10.0,
        control_dt: float = 0.01,
        physics_dt: float | None = None,
        time_limit: float = 4.0,
        timing: bool = False,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 480),
        physics: str = "rapier",
    ):
        super().__init__()
        if not (math.isfinite(decision_hz) and decision_hz > 0):
            raise ValueError(f"decision_hz must be > 0 (got {decision_hz})")
        ticks = (1.0 / decision_hz) / control_dt
        if abs(ticks - round(ticks)) > 1e-6 or round(ticks) < 1:
            raise ValueError(f"1 / decision_hz = {1.0 / decision_hz} s must be a multiple of control_dt = {control_dt} s")
        if physics not in PHYSICS_DT:
            raise ValueError(f"unknown physics engine {physics!r} (choices: {', '.join(PHYSICS_DT)})")
        if physics_dt is None:
            physics_dt = PHYSICS_DT[physics]
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}")
        self._init_kwargs = dict(
            decision_hz=decision_hz, control_dt=control_dt, physics_dt=physics_dt, time_limit=time_limit, timing=timing,
            render_mode=render_mode, render_size=tuple(render_size), physics=physics,
        )
        self.timing = bool(timing)
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self._renderer: _core.Renderer | None = None
        self.render_mode = render_mode
        self.decision_hz = float(decision_hz)
        self.ticks_per_decision = int(round(ticks))
        self.time_limit = float(time_limit)
        self.scene = SceneFile.load(self.SCENE)
        ranges = self.scene.ranges()
        #: Episode parameters and their sampling ranges, from the scene file.
        self.RANGES: dict[str, tuple[float, float]] = {name: ranges[key] for name, key in self.SCENE_PARAMS.items()}
        self.model = humanoid_model()
        self.limbs = humanoid_limbs()
        self.allowed_links = self.limbs.allowed_links + self.extra_touch_links
        self.weight = GRAVITY * self.model.mass
        self._episode = _core.Episode(
            self.model,
            humanoid_profile(),
            control_dt=control_dt,
            physics_dt=physics_dt,
            failed_ticks=max(1, int(round(0.5 / control_dt))),
            record=True,
            self_collisions=False,
            forces_first=True,
            armature=self.limbs.armature if self.armature is None else self.armature,
            # The criterion (observation entry 27, info) is read once per decision:
            # computed on each step call's last tick only.
            robustness_every=self.ticks_per_decision,
            physics=physics,
        )
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(self.OBS_SIZE,), dtype=np.float32)
        self.action_space = spaces.Discrete(len(self.ACTIONS))
        self.params: dict[str, float] = {}
        self._needs_reset = True
        self._closed = False
        self._t0 = 0.0
        self._hands: dict[str, dict] = {}
        self._last: dict = {}
        self.settle_tick_time_us = np.zeros(0)

    # ------------------------------------------------------------ pickling
    def __getstate__(self):
        return {"kwargs": self._init_kwargs}

    def __setstate__(self, state):
        self.__init__(**state["kwargs"])

    # ------------------------------------------------------------ helpers for subclasses
    @property
    def episode(self) -> _core.Episode:
        """The closed loop (world + controller) of the running episode."""
        return self._episode

    @property
    def time(self) -> float:
        """Time since the episode started (after the settling), s."""
        return self._episode.time - self._t0

    #: Names of the discrete actions (subclasses).
    ACTIONS: tuple[str, ...] = ()
    #: The scene file, ``models/scenes/<SCENE>.toml`` (subclasses).
    SCENE: str = "floor"
    #: The episode parameters drawn at reset: name -> the dotted key of its range in
    #: the scene file (subclasses); drawn in this order.
    SCENE_PARAMS: dict[str, str] = {}

    #: Reset options that are not drawn: ``name -> ((low, high), default)``.
    SETTINGS: dict[str, tuple[tuple[float, float], float]] = {}

    def _draw_params(self, options: dict | None) -> dict[str, float]:
        """The episode's parameters: those fixed by ``options`` (validated), the
        others drawn uniformly in ``RANGES`` from ``self.np_random`` (``SETTINGS``
        take their default)."""
        allowed = {**self.RANGES, **{k: rng for k, (rng, _) in self.SETTINGS.items()}}
        fixed = self._check_options(options, allowed)
        # Every range is drawn, fixed or not, so that fixing one parameter does not
        # change the others' draws for the same seed.
        drawn = {k: float(self.np_random.uniform(*rng)) for k, rng in self.RANGES.items()}
        params = {k: fixed.get(k, v) for k, v in drawn.items()}
        params.update({k: fixed.get(k, default) for k, (_, default) in self.SETTINGS.items()})
        return params

    def _check_options(self, options: dict | None, allowed: dict[str, tuple[float, float] | None]) -> dict:
        """Validates ``reset(options=...)``: known keys only, finite numbers (in range
        where ``allowed`` gives one). Raises ``ValueError`` naming the key."""
        options = dict(options or {})
        for k, v in options.items():
            if k not in allowed:
                raise ValueError(f"unknown reset option {k!r}; expected one of {sorted(allowed)}")
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"reset option {k!r} must be a number (got {v!r})") from None
            if not math.isfinite(x):
                raise ValueError(f"reset option {k!r} must be finite (got {v!r})")
            rng = allowed[k]
            if rng is not None and not (rng[0] <= x <= rng[1]):
                raise ValueError(f"reset option {k!r} = {x} is outside [{rng[0]}, {rng[1]}]")
            options[k] = x
        return options

    def _start(self, settle: float) -> None:
        """Resets the closed loop on the scene file with the episode's draws
        (``self.params``) and lets it settle ``settle`` s."""
        ep = self._episode
        values = {key: self.params[name] for name, key in self.SCENE_PARAMS.items()}
        ep.reset(scene=self.scene.instantiate(values, omit=self._omitted()))
        if settle > 0:
            out = ep.step(int(round(settle / ep.control_dt)))
            if out["status"] != "running":
                raise RuntimeError(f"the robot did not settle: {out['status']} ({out['status_detail']})")
        #: Controller time of the settling ticks (µs), which the episode's records
        #: leave out: the first ticks after a reset are the cold ones.
        self.settle_tick_time_us = ep.records()["tick_time_us"].copy()
        ep.clear_records()
        self._t0 = ep.time
        self._hands = {h: {"option": None, "target": None, "contact": False, "touches": 0} for h in HANDS}
        self._needs_reset = False
        self._last = {}

    def _omitted(self) -> tuple[str, ...]:
        """The scene file's array entries (``"wall[1]"``) left out of this episode's
        scene (subclasses whose objects are drawn; none by default)."""
        return ()

    def _reach(
        self, hand: str, target, rotation, approach: float = 0.1, timeout: float = 3.0, priority: int = 20, mu: float = 0.7
    ) -> None:
        """Starts a ``reach`` option of ``hand`` to ``target`` (pad pose); ``mu`` is the
        friction coefficient of the contact it makes, in the controller."""
        h = self._hands[hand]
        h["option"] = self._episode.controller.start_option(Reach(
            self.limbs.hand_frames[hand], np.asarray(target, float), rotation=np.asarray(rotation, float), approach=approach,
            priority=priority, timeout=timeout, contact=self.limbs.hand_contacts[hand], size=self.limbs.hand_size[hand], mu=mu,
        ))
        h["target"] = np.asarray(target, float)

    def _release(self, hand: str) -> None:
        """Cancels ``hand``'s reach, or releases its contact."""
        h = self._hands[hand]
        ctrl = self._episode.controller
        if h["option"] is not None:
            ctrl.cancel_option(h["option"])
            h["option"] = None
        if self.limbs.hand_contacts[hand] in ctrl.contact_names:
            ctrl.start_option(Release(self.limbs.hand_contacts[hand], timeout=1.0))

    def _hand_phase(self, hand: str) -> str:
        ctrl = self._episode.controller
        if self.limbs.hand_contacts[hand] in ctrl.contact_names:
            return "contact"
        h = self._hands[hand]
        if h["option"] is None:
            return "idle"
        s = ctrl.option_status(h["option"])
        return s if s in ("approach", "normal") else "idle"

    def _hand_busy(self, hand: str) -> bool:
        return self._hand_phase(hand) != "idle"

    # ------------------------------------------------------------ stepping
    def _check_action(self, action) -> int:
        if self._closed:
            raise RuntimeError("step() on a closed environment")
        if self._needs_reset:
            raise RuntimeError("step() called before reset() or after the episode ended (terminated or truncated); call reset()")
        try:
            a = int(np.asarray(action).item())
        except (TypeError, ValueError):
            raise ValueError(f"action must be an integer in [0, {self.action_space.n}) (got {action!r})") from None
        if np.asarray(action).dtype.kind == "f" and float(np.asarray(action).item()) != a:
            raise ValueError(f"action must be an integer in [0, {self.action_space.n}) (got {action!r})")
        if not self.action_space.contains(a):
            raise ValueError(f"action {a} is out of range [0, {self.action_space.n})")
        return a

    def _run_decision(self) -> int:
        """Runs one decision's ticks; returns the contacts the hands made in them."""
        before = sum(self._hands[h]["touches"] for h in HANDS)
        self._run(self.ticks_per_decision)
        return sum(self._hands[h]["touches"] for h in HANDS) - before

    def _run(self, n_ticks: int, chunk: int | None = None, before_chunk=None) -> dict:
        """Runs ``n_ticks`` ticks (in chunks, calling ``before_chunk(t)`` before each),
        gathers the step's touches and diagnostics into ``self._last``."""
        ep = self._episode
        chunk = chunk or n_ticks
        events: list = []
        done = 0
        out: dict = {}
        while done < n_ticks:
            k = min(chunk, n_ticks - done)
            if before_chunk is not None:
                before_chunk(self.time)
            out = ep.step(k)
            events += out["events"]
            done += k
            if out["status"] != "running":
                break
        for h in HANDS:
            oid = self._hands[h]["option"]
            if oid is not None and any(e == (oid, "touch") for e in events):
                self._hands[h]["touches"] += 1
        out["events"] = events
        self._last = out
        return out

    # ------------------------------------------------------------ observation
    def _features(self) -> dict:
        """Balance features shared by the observation, ``info`` and the baselines."""
        ep, m = self._episode, self.model
        q, v = ep.q, ep.v
        com = m.com(q)
        com_v = m.com_jacobian(q) @ v
        ctrl = ep.last_control()
        names = list(ctrl.contact_names)
        verts = ctrl.vertex_positions
        forces = ctrl.normal_forces
        touching = {l for l, f in ep.link_forces() if f > 1.0}
        foot_pts = [
            verts[i][:, :2] for i, n in enumerate(names)
            if self.limbs.contact_slot(n) in (0, 1) and self.limbs.foot_links[self.limbs.contact_slot(n)] in touching
        ]
        hull = convex_hull(np.vstack(foot_pts)) if foot_pts else np.zeros((0, 2))
        centre = hull.mean(axis=0) if len(hull) else com[:2].copy()
        cp = capture_point(com, com_v)
        zmp = ctrl.zmp
        contact_force = {n: float(np.sum(forces[i])) for i, n in enumerate(names)}
        return dict(
            q=q, v=v, com=com, com_v=com_v, hull=hull, centre=centre, cp=cp, zmp=zmp, ctrl=ctrl,
            com_margin=signed_distance(com, hull), cp_margin=signed_distance(cp, hull), contact_force=contact_force,
            touching=touching,
        )

    def _observe(self, f: dict) -> np.ndarray:
        o = np.zeros(self.OBS_SIZE)
        o[0:2] = f["com"][:2] - f["centre"]
        o[2] = f["com"][2]
        o[3:6] = f["com_v"]
        o[6] = f["com_margin"]
        o[7:9] = f["cp"] - f["centre"]
        o[9] = f["cp_margin"]
        if f["zmp"] is not None:
            o[10:12] = np.asarray(f["zmp"])[:2] - f["centre"]
        quat = np.array(f["q"][3:7])
        o[12:16] = quat if quat[3] >= 0 else -quat
        o[16:19] = f["v"][3:6]
        for name, force in f["contact_force"].items():
            k = self.limbs.contact_slot(name)
            if k is not None:
                o[19 + k] = 1.0
                o[23 + k] += force / self.weight
        o[27] = f["ctrl"].robustness / self.weight
        for k, h in enumerate(HANDS):
            t = self._hands[h]["target"]
            if t is not None:
                _, p = self.model.frame_placement(f["q"], self.limbs.hand_frames[h])
                o[28 + k] = np.linalg.norm(p - t)
            o[30 + k] = PHASES[self._hand_phase(h)] / 3.0
        o[32] = self.time / self.time_limit
        o = np.nan_to_num(o, nan=0.0, posinf=OBS_BOUND, neginf=-OBS_BOUND)
        return np.clip(o, -OBS_BOUND, OBS_BOUND).astype(np.float32)

    # ------------------------------------------------------------ termination
    def _fall(self, f: dict) -> str | None:
        """Why the robot has fallen (``None`` if it has not): the simulation ended,
        the pelvis is too low, or a link that may not touch does."""
        status = self._last.get("status", "running")
        if status != "running":
            return f"episode {status}: {self._last.get('status_detail')}"
        if f["q"][2] < self.min_pelvis_height:
            return f"pelvis at {f['q'][2]:.2f} m"
        for link, force in self._episode.link_forces():
            if force > self.forbidden_force and link not in self.allowed_links:
                return f"{link} touches ({force:.0f} N)"
        return None

    min_pelvis_height = 0.55
    forbidden_force = 5.0

    # ------------------------------------------------------------ info
    def _info(self, f: dict, **extra) -> dict:
        last = self._last
        cons = last.get("consistency", {})
        if self.timing:
            tick_us = self._episode.records()["tick_time_us"][-self.ticks_per_decision:]
            extra["tick_time_us"] = float(np.mean(tick_us)) if len(tick_us) else 0.0
        return dict(
            time=self.time,
            contacts=list(f["ctrl"].contact_names),
            forces={k: float(v) for k, v in f["contact_force"].items()},
            link_forces={k: float(v) for k, v in self._episode.link_forces()},
            robustness=float(f["ctrl"].robustness),
            controller_status=f["ctrl"].status,
            episode_status=last.get("status", "running"),
            options={h: self._hand_phase(h) for h in HANDS},
            touches={h: self._hands[h]["touches"] for h in HANDS},
            consistency={k: float(cons[k]) for k in ("qdd_rel", "normal_force_rel", "zmp_err_mean") if k in cons},
            com_margin=float(f["com_margin"]),
            capture_point_margin=float(f["cp_margin"]),
            **extra,
        )

    # ------------------------------------------------------------ gym API
    def render(self):
        """With ``render_mode="rgb_array"``: the current frame, ``(H, W, 3)`` uint8,
        from the Rust rasterizer (a camera tracking the robot from the side;
        contact force arrows, CoM and ZMP on the floor, the support polygon).
        ``None`` without a render mode."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = _core.Renderer(*self.render_size)
        return self._renderer.render_episode(self._episode, camera="track", **self.camera)

    #: Tracking-camera placement of :meth:`render` (degrees, metres).
    camera: dict[str, float] = {"azimuth": 75.0, "elevation": 15.0, "distance": 3.0}

    def close(self):
        """Releases the renderer and ends the episode; safe to call more than once."""
        self._renderer = None
        self._closed = True
        self._needs_reset = True
