"""Typed specs of the controller's stack: tasks, contacts and options.

Each dataclass mirrors a Rust type of the controller crate (``TaskKind``,
``ContactSpec``, ``OptionKind``) and is what :class:`contactgym.Controller`
takes (also ``Episode.controller``)::

    ctrl.add_task(PoseTask("hand", frame="r_gripper_pad", target=[0.4, -0.2, 1.0]))
    ctrl.add_contact(Contact("l_foot", frame="l_sole", size=(0.22, 0.13), established=True))
    oid = ctrl.start_option(Reach(frame="r_gripper_pad", target=p, rotation=r, contact="r_hand"))

Tasks: a smaller ``priority`` is a higher level; equal priorities share a level,
weighted by ``weight``. Gains: ``kp`` and ``kd`` (``None``: ``2 sqrt(kp)``), or
``adaptive=(l0, linf, beta)``, the adaptive gain of Saab et al., eq. (49).
Rotations are 3x3 matrices or roll-pitch-yaw triples. The controller validates
every value (``ValueError`` naming the spec and field).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Optional, Sequence

Vector = Sequence[float]


@dataclass(frozen=True, kw_only=True)
class _Task:
    priority: int = 20
    weight: float = 1.0
    kp: float = 100.0
    kd: Optional[float] = None
    adaptive: Optional[tuple[float, float, float]] = None


@dataclass(frozen=True)
class PoseTask(_Task):
    """Pose of ``frame`` towards ``target`` (world position) and ``rotation``;
    ``mask`` selects the world axes ``x y z rx ry rz`` (eq. (47))."""

    kind: ClassVar[str] = "pose"
    name: str
    frame: str
    target: Vector
    rotation: Optional[object] = None
    mask: tuple[bool, ...] = (True,) * 6


@dataclass(frozen=True)
class ComTask(_Task):
    """Centre of mass towards ``target``; ``mask`` selects world axes."""

    kind: ClassVar[str] = "com"
    name: str
    target: Vector
    mask: tuple[bool, ...] = (True,) * 3


@dataclass(frozen=True)
class PostureTask(_Task):
    """Joint positions towards ``target`` (one per joint); ``mask`` per joint (default all)."""

    kind: ClassVar[str] = "posture"
    name: str
    target: Vector
    mask: Optional[Sequence[bool]] = None


@dataclass(frozen=True)
class GazeTask(_Task):
    """Eq. (50): bring the image of the world ``point`` seen by the camera ``frame``
    (optical axis z) to ``image_target`` on its normalized image plane."""

    kind: ClassVar[str] = "gaze"
    name: str
    frame: str
    point: Vector
    image_target: Vector = (0.0, 0.0)


@dataclass(frozen=True)
class Contact:
    """A contact on ``frame``: ``size=(lx, ly)`` makes a planar rectangle,
    ``vertices`` a polygon (contact-frame xy), neither a point contact. The contact
    frame is ``frame`` moved by ``offset`` / ``offset_rotation``; its z axis points
    from the environment into the robot (the reaction). ``established`` carries the
    full force at once (initial stance); otherwise it ramps in over ``ramp_time``."""

    name: str
    frame: str
    size: Optional[tuple[float, float]] = None
    vertices: Optional[Sequence[Vector]] = None
    offset: Vector = (0.0, 0.0, 0.0)
    offset_rotation: Optional[object] = None
    mu: float = 0.8
    generators: int = 4
    kd: float = 20.0
    ramp_time: float = 0.05
    max_normal_force: float = 2000.0
    established: bool = False


@dataclass(frozen=True, kw_only=True)
class _Option:
    priority: int = 20
    timeout: float = 5.0


@dataclass(frozen=True)
class Reach(_Option):
    """Bring the pad ``frame`` (z out of the pad) to the world pose ``target`` /
    ``rotation`` through a point ``approach`` m back along the surface normal; on the
    touch, make the planar contact ``contact`` (``size``, ``mu``; default name: the frame)."""

    kind: ClassVar[str] = "reach"
    frame: str
    target: Vector
    rotation: Optional[object] = None
    approach: float = 0.1
    contact: Optional[str] = None
    size: tuple[float, float] = (0.05, 0.05)
    mu: float = 0.8


@dataclass(frozen=True)
class Release(_Option):
    """Release the contact ``contact`` (its force ramps out; the frame is then held)."""

    kind: ClassVar[str] = "release"
    contact: str


@dataclass(frozen=True)
class MoveCom(_Option):
    """Move the CoM to ``target``."""

    kind: ClassVar[str] = "move_com"
    target: Vector


@dataclass(frozen=True)
class Posture(_Option):
    """Move the joints to ``target``."""

    kind: ClassVar[str] = "posture"
    target: Vector


@dataclass(frozen=True)
class LookAt(_Option):
    """Look at the world ``point`` with the camera ``frame``."""

    kind: ClassVar[str] = "look_at"
    frame: str
    point: Vector


@dataclass(frozen=True)
class LowerPelvis(_Option):
    """Lower the pelvis ``frame`` to ``height``, upright; over ``duration`` s along a
    minimum-jerk profile (0: the target at once)."""

    kind: ClassVar[str] = "lower_pelvis"
    frame: str
    height: float
    duration: float = 0.0


@dataclass(frozen=True)
class Recover(_Option):
    """Back to standing on the feet with the hands free, from a lean on the hands:
    the CoM task ``com`` (priority ``priority``) moves the CoM to ``com`` along a
    minimum-jerk path of ``duration`` s, pushing the body off its supports, and the
    frame ``upright`` (if given) is held upright one level below. When the capture
    point (``c + c_dot / omega``) comes within 7 cm of the target, horizontally (the
    momentum then carries the CoM over the feet), the contacts ``release`` are
    released; if the hands cannot push it that far they hold on until the timeout.
    Converges when they are gone and the CoM is at its target; its two tasks then
    stay, as the standing stack's (named ``com`` and after ``upright``)."""

    kind: ClassVar[str] = "recover"
    com: Vector
    duration: float = 0.8
    upright: Optional[str] = None
    release: Sequence[str] = ()


__all__ = [
    "ComTask", "Contact", "GazeTask", "LookAt", "LowerPelvis", "MoveCom", "PoseTask", "Posture", "PostureTask", "Reach",
    "Recover", "Release",
]
