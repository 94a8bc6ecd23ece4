"""MuJoCo, the second physics engine, behind the same interface as rapier.

* An unknown engine is a ``ValueError`` that lists the choices (``Episode``,
  ``gymnasium.make``).
* Forces: standing still, each foot's normal force agrees between the engines to
  2 % and with the controller's to 2 %, and the feet carry the weight.
* The environments run on MuJoCo: both checkers pass, a seeded episode replays
  bitwise, and a huge torque ends the episode as ``"diverged"`` (through MuJoCo's
  own instability warning as well as the speed bound), after which ``reset`` works.
* Wall outcomes: with the reach-immediately and never-reach policies, WallReach
  on held-out seeds ends the same way (success or not) on both engines in >= 90 %
  of the episodes, and the success rates differ by at most 5 points per policy
  (20 seeds here; the main job reports the 100 seeds of ``agents/evaluate.py``).
* The renderer draws a MuJoCo episode, and its robot moves with the episode.

The consistency of the controller's prediction with MuJoCo (standing, pushes,
reaching) and the contact-free ``qacc`` against ABA are Rust tests
(``rust/sim/tests/closed_loop.rs``, ``rust/sim/tests/mujoco_dynamics.rs``).
"""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import contactgym
from contactgym import evaluation
from contactgym._core import Renderer

ROOT = Path(__file__).resolve().parent.parent
FLOOR = ROOT / "models" / "scenes" / "floor.toml"
PROFILE = contactgym.robot.humanoid_profile()


@pytest.fixture(scope="module")
def model():
    return contactgym.robot.humanoid_model()


def test_unknown_engine_lists_the_choices(model):
    with pytest.raises(ValueError, match="rapier, mujoco"):
        contactgym.Episode(model, PROFILE, physics="bullet")
    with pytest.raises(ValueError, match="rapier, mujoco"):
        gym.make("contactgym/WallReach-v0", physics="bullet")


def foot_forces(model, physics: str) -> tuple[dict, dict]:
    """Per foot, the simulator's and the controller's normal force after 1 s of standing."""
    ep = contactgym.Episode(model, PROFILE, str(FLOOR), physics=physics)
    assert ep.physics == physics
    assert ep.step(500)["status"] == "running"
    rec = ep.records()
    last = rec["contact_tick"] == rec["contact_tick"].max()
    names = rec["contact_names"]
    sim = {names[i]: f for i, f in zip(rec["contact_id"][last], rec["normal_force_sim"][last])}
    pred = {names[i]: f for i, f in zip(rec["contact_id"][last], rec["normal_force_pred"][last])}
    return sim, pred


def test_steady_state_contact_forces_agree(model):
    weight = 9.81 * model.mass
    rapier, _ = foot_forces(model, "rapier")
    mujoco, predicted = foot_forces(model, "mujoco")
    assert set(rapier) == set(mujoco) == {"l_foot", "r_foot"}
    for foot in rapier:
        assert mujoco[foot] == pytest.approx(rapier[foot], rel=0.02), foot
        assert mujoco[foot] == pytest.approx(predicted[foot], rel=0.02), foot
    assert sum(mujoco.values()) == pytest.approx(weight, rel=0.02)


def test_environments_pass_the_checkers_and_replay_bitwise():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    for env_id in contactgym.envs.ENV_IDS:
        env = gym.make(env_id, physics="mujoco")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
        env.close()
    env = gym.make("contactgym/WallReach-v0", physics="mujoco")

    def play(seed):
        obs, _ = env.reset(seed=seed)
        trace = [obs]
        for a in (3, 0, 0, 0, 0, 0):
            obs, r, term, trunc, _ = env.step(a)
            trace += [obs, np.float32(r)]
            if term or trunc:
                break
        return np.concatenate([np.ravel(x) for x in trace])

    assert np.array_equal(play(5), play(5))
    env.close()


@pytest.mark.parametrize("bias", [1e5, 1e12])
def test_instability_ends_the_episode_as_diverged_and_reset_works(model, bias):
    ep = contactgym.Episode(model, PROFILE, physics="mujoco")
    ep.step(20)
    ep.set_torque_bias(np.full(len(model.joint_names), bias))
    out = ep.step(200)
    assert out["status"] == "diverged", out["status_detail"]
    assert np.all(np.isfinite(out["q"]))
    ep.set_torque_bias(None)
    ep.reset()
    assert ep.status == "running" and ep.ticks == 0
    assert ep.step(50)["status"] == "running"


def test_wall_outcomes_agree_between_the_engines():
    report = evaluation.evaluate(
        "contactgym/WallReach-v0", None, None, 20, ["reach_immediately", "never_reach"], 2, None, physics=["rapier", "mujoco"]
    )
    print(evaluation.format_table(report))
    for name, agent in report["agents"].items():
        assert report["agreement"][name] >= 0.9, name
        rates = [agent["by_physics"][e]["success_rate"] for e in ("rapier", "mujoco")]
        assert abs(rates[0] - rates[1]) <= 0.05 + 1e-12, (name, rates)


def test_the_renderer_draws_mujoco_episodes(model):
    ep = contactgym.Episode(model, PROFILE, str(FLOOR), physics="mujoco")
    ep.step(20)
    r = Renderer(160, 120)
    camera = dict(camera="fixed", eye=[2.5, 0.0, 1.0], target=[0.0, 0.0, 0.8])
    standing = r.render_episode(ep, **camera)
    assert standing.shape == (120, 160, 3) and len(np.unique(standing.reshape(-1, 3), axis=0)) > 50
    ep.push("chest", [400.0, 0.0, 0.0], duration=0.2)
    ep.step(150)
    assert not np.array_equal(standing, r.render_episode(ep, **camera))
