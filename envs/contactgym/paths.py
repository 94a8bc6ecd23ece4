"""Where the package finds the files it ships beside the source: the robot
models and scenes under the repository's ``models/`` directory.

``$CONTACTGYM_MODELS`` overrides the location; by default it is ``models/`` at
the root of the source tree next to the package, which is where an editable
install (``make build``) finds it.
"""

from __future__ import annotations

import os
from pathlib import Path


def models_dir() -> Path:
    """The ``models/`` directory; raises ``FileNotFoundError`` naming where it looked."""
    candidates = []
    if os.environ.get("CONTACTGYM_MODELS"):
        candidates.append(Path(os.environ["CONTACTGYM_MODELS"]))
    candidates.append(Path(__file__).resolve().parents[2] / "models")
    for p in candidates:
        if (p / "humanoid" / "humanoid.urdf").is_file():
            return p
    raise FileNotFoundError(
        "models/humanoid/humanoid.urdf not found (looked in: " + ", ".join(str(c) for c in candidates) + "); "
        "run from a source checkout or set CONTACTGYM_MODELS to the repository's models/ directory"
    )


def humanoid_urdf() -> Path:
    """Path of this project's humanoid URDF."""
    return models_dir() / "humanoid" / "humanoid.urdf"


def scene_file(name: str) -> Path:
    """Path of ``models/scenes/<name>.toml``."""
    p = models_dir() / "scenes" / f"{name}.toml"
    if not p.is_file():
        raise FileNotFoundError(f"scene {name!r} not found at {p}")
    return p
