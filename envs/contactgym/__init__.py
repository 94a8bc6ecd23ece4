"""contactgym: a humanoid learns when and where to make contact.

The Rust core (``contactgym._core``) simulates the robot and runs a
strict-priority whole-body controller; this package exposes it to Python.
The controller's stack is edited with the typed specs of :mod:`contactgym.specs`;
a robot is its URDF :class:`Model` plus its :class:`RobotProfile` (:mod:`contactgym.robot`).
``contactgym.hqp`` (the hierarchical QP solvers) is imported with the package.
"""

from contactgym._core import ControlResult, Controller, Episode, GaussModel, Model, Renderer, RobotProfile, __version__
from contactgym import hqp, robot, specs
from contactgym.envs import ArmchairEnv, BraceEnv, SwingEnv, WallReachEnv  # registers the environment ids

__all__ = [
    "ArmchairEnv", "BraceEnv", "ControlResult", "Controller", "Episode", "GaussModel", "Model", "Renderer", "RobotProfile", "SwingEnv",
    "WallReachEnv", "__version__", "hqp", "robot", "specs",
]
