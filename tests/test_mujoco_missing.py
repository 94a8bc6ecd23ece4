"""Without libmujoco the extension still loads: rapier works, and the MuJoCo engine
raises a ``ValueError`` that names the fix.

The extension's run path lists the package's ``_mujoco/`` (a link to the wheel's
``libmujoco.so.3.17.0``, made by ``make build``) before ``_mujoco_stub/`` (the
project's stand-in, ``rust/mujoco-stub``). A copy of the package without
``_mujoco/`` is a machine where MuJoCo is not installed; it is imported in a fresh
interpreter without ``LD_LIBRARY_PATH`` (which ``make test`` sets for the Rust tests).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import contactgym

PACKAGE = Path(contactgym.__file__).resolve().parent

PROBE = """
import contactgym, numpy as np
model = contactgym.robot.humanoid_model()
ep = contactgym.Episode(model, contactgym.robot.humanoid_profile())
assert ep.step(50)["status"] == "running"
try:
    contactgym.Episode(model, contactgym.robot.humanoid_profile(), physics="mujoco")
except ValueError as e:
    print("ERROR:", e)
else:
    raise SystemExit("physics='mujoco' worked without libmujoco")
"""


def test_rapier_works_and_mujoco_names_the_fix_without_libmujoco(tmp_path):
    assert (PACKAGE / "_mujoco_stub" / "libmujoco.so.3.17.0").is_file(), "make build installs the stand-in"
    copy = tmp_path / "contactgym"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("_mujoco", "__pycache__"))
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    env["PYTHONPATH"] = str(tmp_path)
    env["CONTACTGYM_MODELS"] = str(PACKAGE.parents[1] / "models")
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "MuJoCo is not installed" in out.stdout and "pip install mujoco==3.17.0" in out.stdout, out.stdout
