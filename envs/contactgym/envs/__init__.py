"""The Gymnasium environments; registered on ``import contactgym``.

=========================  ===============================  =============================
id                         class                            Saab et al., experiment
=========================  ===============================  =============================
``contactgym/WallReach-v0``  :class:`WallReachEnv`         C, reach the wall
``contactgym/Swing-v0``      :class:`SwingEnv`             A, swing with a hand contact
``contactgym/Armchair-v0``   :class:`ArmchairEnv`          B, sit in an armchair
``contactgym/Brace-v0``      :class:`BraceEnv`             C, repeated: brace on walls and
                                                           a table, then stand free again
=========================  ===============================  =============================
"""

from __future__ import annotations

import gymnasium as gym

from contactgym.envs.armchair import ArmchairEnv
from contactgym.envs.base import ContactEnv
from contactgym.envs.brace import BraceEnv
from contactgym.envs.swing import SwingEnv
from contactgym.envs.wall_reach import WallReachEnv

#: id -> (entry point, decisions per episode at the default 10 Hz).
ENV_IDS = {
    "contactgym/WallReach-v0": ("contactgym.envs.wall_reach:WallReachEnv", 40),
    "contactgym/Swing-v0": ("contactgym.envs.swing:SwingEnv", 80),
    "contactgym/Armchair-v0": ("contactgym.envs.armchair:ArmchairEnv", 80),
    "contactgym/Brace-v0": ("contactgym.envs.brace:BraceEnv", 150),
}


def register_all() -> None:
    """Registers every id (idempotent)."""
    for env_id, (entry, steps) in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, max_episode_steps=steps)


register_all()

__all__ = ["ArmchairEnv", "BraceEnv", "ContactEnv", "ENV_IDS", "SwingEnv", "WallReachEnv", "register_all"]
