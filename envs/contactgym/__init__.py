"""contactgym: a humanoid learns when and where to make contact.

The Rust core (``contactgym._core``) simulates the robot and runs a
strict-priority whole-body controller; this package exposes it to Python.
"""

from contactgym._core import ControlResult, Controller, Episode, GaussModel, Model, Renderer, __version__
from contactgym.envs import ArmchairEnv, SwingEnv, WallReachEnv  # registers the environment ids

__all__ = [
    "ArmchairEnv", "ControlResult", "Controller", "Episode", "GaussModel", "Model", "Renderer", "SwingEnv", "WallReachEnv",
    "__version__",
]
