"""Continuity of the controller's contact forces (issue 17, item 2), on a WallReach
catch at rest: after the hands have caught the robot on the wall, 2 s more of the
closed loop with nothing moving; no contact's normal force (the controller's, the
sum over its vertices, what the observation reads) changes by more than 2 % of m g
from one control tick to the next, on either engine.

The split is unique: the damping level (40) fixes every acceleration, and the
hierarchy's final least-norm level minimises |lambda|^2 over the generator
coefficients, strictly convex (``test_controller.test_hierarchy_is_the_tick_problem``
checks a tick's optimum against the clarabel cascade)."""

import gymnasium as gym
import numpy as np
import pytest

import contactgym  # noqa: F401  (registers the environments)

#: Largest per-tick change of a contact's normal force, as a fraction of m g.
MAX_STEP = 0.02


def catch_then_rest(physics: str, seed: int, push: float, distance: float):
    env = gym.make("contactgym/WallReach-v0", physics=physics)
    u = env.unwrapped
    try:
        env.reset(seed=seed, options={"push_force": push, "wall_distance": distance})
        _, _, term, trunc, info = env.step(3)  # both hands
        while not (term or trunc):
            _, _, term, trunc, info = env.step(0)
        assert info["success"], info
        ep = u.episode
        ep.clear_records()
        out = ep.step(int(round(2.0 / ep.control_dt)))
        assert out["status"] == "running"
        rec = ep.records()
        forces = np.full((len(rec["time"]), len(rec["contact_names"])), np.nan)
        forces[rec["contact_tick"], rec["contact_id"]] = rec["normal_force_pred"]
        return forces, u.weight, rec["contact_names"]
    finally:
        env.close()


@pytest.mark.parametrize("physics", ["rapier", "mujoco"])
def test_forces_are_continuous_at_rest_on_the_wall(physics):
    forces, weight, names = catch_then_rest(physics, seed=1, push=240.0, distance=1.0)
    assert sorted(names) == ["l_foot", "l_hand", "r_foot", "r_hand"]
    assert not np.isnan(forces).any(), "a contact was lost at rest"
    # The hands carry part of the weight: the stance is a real four-contact one.
    hands = [i for i, n in enumerate(names) if n.endswith("hand")]
    assert (forces[:, hands] > 20.0).all()
    steps = np.abs(np.diff(forces, axis=0)).max(axis=0) / weight
    assert steps.max() <= MAX_STEP, dict(zip(names, (100 * steps).round(2)))
