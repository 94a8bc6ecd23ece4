"""Distributed evaluation on a real two-node Ray cluster (:mod:`contactgym.distributed`).

A head node and a worker node are started with ``ray start`` on 127.0.0.1, one
CPU each, in a temporary ``--temp-dir`` of their own, every subprocess with a
timeout. Ray's token authentication (on by default) is kept: the nodes and this
process (the driver) read one token from the temporary directory
(``RAY_AUTH_TOKEN_PATH``), as every node of a real cluster reads the head's. The finaliser of the ``cluster`` fixture runs even when a test fails:
it kills, by process id, every process of this cluster (those whose command line
names its temporary directory, and their descendants, such as the workers that
rename themselves ``ray::...``) and checks that no raylet or gcs_server of it is
left. It does not use ``ray stop``, which would stop every Ray on the machine.

The evaluations (4 held-out episodes of ``reach_immediately`` and
``never_reach`` on WallReach-v0, rapier) must equal the serial run episode by
episode, bit for bit, including when an actor's process dies mid-run (the
:data:`~contactgym.distributed.CRASH_ONCE_ENV` test hook): then the report
counts the episodes re-run and none lost.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="ray is not installed (pip install 'ray[default]'): no Ray cluster to test on")

from contactgym import distributed, evaluation  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RAY_BIN = Path(sys.executable).with_name("ray")
ENV_ID = "contactgym/WallReach-v0"
AGENTS = ["reach_immediately", "never_reach"]
EPISODES = 4
JOBS = evaluation.evaluation_jobs(AGENTS, EPISODES, ["rapier"])
#: Bound on each ``ray start`` (and on ``ray status`` polls while the worker joins).
START_TIMEOUT_S = 90


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _proc_table() -> dict[int, tuple[int, str]]:
    """``pid -> (ppid, command line)`` of every process."""
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rpartition(")")[2].split()[1])
        table[int(entry)] = (ppid, cmdline)
    return table


def cluster_processes(marker: str) -> dict[int, str]:
    """The processes whose command line contains ``marker`` (the cluster's temp
    dir), and all their descendants: ``pid -> command line``."""
    table = _proc_table()
    found = {pid for pid, (_, cmd) in table.items() if marker in cmd and pid != os.getpid()}
    grew = True
    while grew:
        children = {pid for pid, (ppid, _) in table.items() if ppid in found and pid not in found}
        grew = bool(children)
        found |= children
    return {pid: table[pid][1] for pid in found}


def kill_cluster(marker: str, grace_s: float = 1.0) -> None:
    """SIGTERM, then SIGKILL (as `ray stop --force`; the raylet and the GCS
    outlive a SIGTERM), every process of the cluster, by pid."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        procs = cluster_processes(marker)
        for pid in procs:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + grace_s
        while cluster_processes(marker) and time.monotonic() < deadline:
            time.sleep(0.2)
        if not cluster_processes(marker):
            return


def ray_start(args: list[str], env: dict) -> None:
    r = subprocess.run([str(RAY_BIN), "start", *args], env=env, capture_output=True, text=True, timeout=START_TIMEOUT_S)
    assert r.returncode == 0, f"ray start {' '.join(args)} failed:\n{r.stdout}\n{r.stderr}"


@pytest.fixture(scope="module")
def cluster():
    """A head node and a worker node on 127.0.0.1, one CPU each; yields
    ``(address, crash_marker_path)``."""
    temp = tempfile.mkdtemp(prefix="cgray-", dir="/tmp")  # short: Ray's socket paths live below it
    crash_marker = os.path.join(temp, "crash-once")
    token = Path(temp) / "auth_token"
    token.write_text(secrets.token_hex(32))  # the form of `ray get-auth-token --generate`
    token.chmod(0o600)
    saved_token_path = os.environ.get("RAY_AUTH_TOKEN_PATH")
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", PYTHONPATH=os.pathsep.join(sys.path),
               **{distributed.CRASH_ONCE_ENV: crash_marker})
    port = free_port()
    address = f"127.0.0.1:{port}"
    common = ["--node-ip-address", "127.0.0.1", "--num-cpus", "1", "--temp-dir", temp, "--disable-usage-stats"]
    try:
        t = time.monotonic()
        ray_start(["--head", "--port", str(port), "--include-dashboard", "false",
                   "--ray-client-server-port", str(free_port()), "--dashboard-agent-listen-port", str(free_port()),
                   *common], env)
        ray_start(["--address", address, "--dashboard-agent-listen-port", str(free_port()), *common], env)
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            r = subprocess.run([str(RAY_BIN), "status", "--address", address], env=env, capture_output=True, text=True,
                               timeout=START_TIMEOUT_S)
            if r.returncode == 0 and "2.0 CPU" in r.stdout.replace("0.0/2.0 CPU", "2.0 CPU"):
                break
            assert time.monotonic() < deadline, f"the worker node did not join within {START_TIMEOUT_S} s:\n{r.stdout}\n{r.stderr}"
            time.sleep(1)
        print(f"two-node cluster at {address} up in {time.monotonic() - t:.1f} s")
        yield address, crash_marker
    finally:
        if saved_token_path is None:
            os.environ.pop("RAY_AUTH_TOKEN_PATH", None)
        else:
            os.environ["RAY_AUTH_TOKEN_PATH"] = saved_token_path
        kill_cluster(temp)
        left = {pid: cmd for pid, cmd in cluster_processes(temp).items()}
        shutil.rmtree(temp, ignore_errors=True)
        assert not any("raylet" in cmd or "gcs_server" in cmd for cmd in left.values()), f"left behind: {left}"
        assert not left, f"left behind: {left}"


@pytest.fixture(scope="module")
def serial():
    """The serial run of :data:`JOBS`: per-episode outcomes, and the report."""
    outcomes = evaluation.run_episodes(ENV_ID, JOBS, 1, None, None, progress=False)
    return outcomes, evaluation.report_of(ENV_ID, EPISODES, ["rapier"], AGENTS, None, outcomes)


class RecordingBar:
    """Stands in for ``tqdm.tqdm``: records the bar's total and its updates."""

    made: list["RecordingBar"] = []

    def __init__(self, total=None, disable=None, **kw):
        self.total, self.disable, self.updates = total, disable, []
        RecordingBar.made.append(self)

    def update(self, n=1):
        self.updates.append(n)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_cluster_evaluation_equals_serial(cluster, serial, monkeypatch):
    """Across both nodes (one actor each) every episode's outcome, the return a
    float compared exactly, is the serial run's; the progress bar counts every
    episode as it comes back."""
    import tqdm

    address, _ = cluster
    monkeypatch.setattr(tqdm, "tqdm", RecordingBar)
    outcomes, record = distributed.run_episodes_ray(ENV_ID, JOBS, None, None, distributed.RaySettings(address))
    (bar,) = RecordingBar.made
    assert bar.total == len(JOBS) and bar.updates == [1] * len(JOBS) and bar.disable is None
    assert not ray.is_initialized()  # connected for the run, disconnected after it
    assert record["actors"] == 2 and record["nodes"] == 2, record
    assert record["retried"] == 0 and record["lost"] == 0, record
    assert len(outcomes) == len(serial[0])
    for got, want in zip(outcomes, serial[0]):
        assert got == want


def test_saved_model_on_the_cluster_equals_serial(cluster, tmp_path):
    """A saved SB3 model (PPO, untrained: its weights are what matters) is loaded
    by each actor from its path; its deterministic episodes equal the serial ones."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    path = tmp_path / "model.zip"
    PPO("MlpPolicy", gym.make(ENV_ID), seed=0, device="cpu").save(path)
    jobs = [("__model__", evaluation.HELD_OUT_SEED + i, "rapier") for i in range(2)]
    want = evaluation.run_episodes(ENV_ID, jobs, 1, path, "ppo", progress=False)
    got, record = distributed.run_episodes_ray(ENV_ID, jobs, path, "ppo", distributed.RaySettings(cluster[0]), progress=False)
    assert record["nodes"] == 2 and record["lost"] == 0, record
    assert got == want


def test_cli_report_equals_serial(cluster, serial, tmp_path):
    """``agents/evaluate.py --ray ADDRESS`` writes the serial report (plus its
    ``"ray"`` record) and prints the same table."""
    address, _ = cluster
    out = tmp_path / "eval.json"
    r = subprocess.run(
        [sys.executable, str(ROOT / "agents" / "evaluate.py"), "--episodes", str(EPISODES), "--baselines", ",".join(AGENTS),
         "--ray", address, "--out", str(out)],
        capture_output=True, text=True, timeout=180, env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)),
    )
    assert r.returncode == 0, r.stderr
    report = json.loads(out.read_text())
    record = report.pop("ray")
    assert record["address"] == address and record["actors"] == 2 and record["nodes"] == 2 and record["lost"] == 0
    report.pop("wall_time_s")
    assert report == json.loads(json.dumps(serial[1]))
    assert evaluation.format_table(serial[1]) in r.stdout
    assert "0 lost" in r.stdout


def test_killed_actor_episodes_are_rerun(cluster, serial):
    """An actor's process dies (``os._exit``) at the start of an episode: Ray
    restarts it and re-runs its episodes; the outcomes are still the serial ones,
    the record says retried >= 1 and lost 0."""
    address, crash_marker = cluster
    Path(crash_marker).touch()  # armed: the first actor to start an episode consumes it and dies
    outcomes, record = distributed.run_episodes_ray(ENV_ID, JOBS, None, None, distributed.RaySettings(address), progress=False)
    assert not os.path.exists(crash_marker), "no actor crashed"
    assert record["retried"] >= 1 and record["lost"] == 0, record
    assert outcomes == serial[0]


def test_episodes_of_a_dead_actor_go_to_the_others(cluster, serial, monkeypatch):
    """Without restarts (``max_restarts=0``) the actor that dies stays dead: the
    driver gives its unfinished episodes to the other actor; still the serial
    outcomes, retried >= 1, lost 0."""
    address, crash_marker = cluster
    monkeypatch.setattr(distributed, "MAX_RESTARTS", 0)
    monkeypatch.setattr(distributed, "MAX_TASK_RETRIES", 0)
    Path(crash_marker).touch()
    outcomes, record = distributed.run_episodes_ray(ENV_ID, JOBS, None, None, distributed.RaySettings(address), progress=False)
    assert not os.path.exists(crash_marker), "no actor crashed"
    assert record["retried"] >= 1 and record["lost"] == 0, record
    assert outcomes == serial[0]


def test_unreachable_address_is_a_clear_error():
    """Nothing listening at the address: a ConnectionError naming it, quickly, not a hang."""
    address = f"127.0.0.1:{free_port()}"
    t = time.monotonic()
    with pytest.raises(ConnectionError, match=f"no Ray cluster at {address}"):
        distributed.run_episodes_ray(ENV_ID, JOBS[:1], None, None, distributed.RaySettings(address), progress=False)
    assert time.monotonic() - t < distributed.CONNECT_TIMEOUT_S + 5
    assert not ray.is_initialized()
    with pytest.raises(ValueError, match="bad Ray address"):
        distributed.gcs_endpoint("nowhere")
    assert evaluation.main(["--episodes", "1", "--baselines", "never_reach", "--ray", address]) == 2


def test_rllib_trains_on_the_cluster_and_its_policy_evaluates(cluster, tmp_path):
    """RLlib's PPO runs a few iterations with 2 env runners on the two nodes (one
    each), writes its checkpoint, and the checkpoint plays as an evaluation agent
    that honours the action masks."""
    pytest.importorskip("ray.rllib", reason="RLlib is not installed (pip install 'ray[rllib]')")
    from contactgym import rllib

    address, _ = cluster
    small = {"train_batch_size": 64, "minibatch_size": 32, "num_epochs": 1, "physics": "rapier", "normalize_obs": True}
    summary = rllib.train(ENV_ID, 128, 0, 2, address, tmp_path / "run", overrides=small, progress=False)
    assert summary["steps"] >= 128 and summary["iterations"] >= 2
    assert (tmp_path / "run" / "checkpoint" / rllib.POLICY_COMPONENT).is_dir()
    assert evaluation.algo_of(tmp_path / "run") == "rllib_ppo"
    report = evaluation.evaluate(ENV_ID, tmp_path / "run", "rllib_ppo", 1, [], 1, None, physics=["rapier"])
    assert list(report["agents"]) == ["rllib_ppo"] and report["episodes"] == 1
    # The greedy action is always one the mask allows.
    import gymnasium as gym

    env = gym.make(ENV_ID)
    policy = rllib.RLlibPolicy(tmp_path / "run")
    obs, _ = env.reset(seed=evaluation.HELD_OUT_SEED)
    for _ in range(5):
        a = policy(obs, env.unwrapped)
        assert env.unwrapped.action_masks()[a]
        obs, *_ = env.step(a)


def test_rllib_waits_for_every_sample_fragment():
    """PPO's sampling has no timeout: with RLlib's default (60 s) a fragment that
    takes longer (hard-tick episodes on a loaded machine) is thrown away when it
    arrives, and a training whose fragments are all that slow samples nothing."""
    pytest.importorskip("ray.rllib", reason="RLlib is not installed (pip install 'ray[rllib]')")
    from contactgym import rllib

    assert rllib.ppo_config(ENV_ID, rllib.hyperparams(), 2, 0).sample_timeout_s is None


def test_rllib_module_starts_from_the_action_prior():
    """``PriorMaskingModule``: the action head's bias is the prior; with
    ``action_head_gain`` (0.01, SB3's policy head) its weights are orthogonal and so
    small that the first policy is the prior in every state (logits within 0.05 of
    it at 200 random normalised observations), where RLlib's initialisation moves
    them by tenths; a prior of the wrong length is refused."""
    pytest.importorskip("ray.rllib", reason="RLlib is not installed (pip install 'ray[rllib]')")
    import gymnasium as gym
    import numpy as np
    import torch

    from contactgym.rllib_module import PriorMaskingModule

    n_obs, prior = 40, [3.0, -1.0, -1.0, 1.5, -3.0]
    obs_space = gym.spaces.Dict({"observations": gym.spaces.Box(-10.0, 10.0, (n_obs,), np.float32),
                                 "action_mask": gym.spaces.MultiDiscrete([2] * len(prior))})
    act_space = gym.spaces.Discrete(len(prior))

    def logits(gain):
        torch.manual_seed(0)
        config = {"fcnet_hiddens": [64, 64], "head_fcnet_hiddens": [], "action_prior": prior, "action_head_gain": gain}
        module = PriorMaskingModule(observation_space=obs_space, action_space=act_space, model_config=config)
        head = module.pi.net.mlp[-1]
        assert torch.equal(head.bias, torch.tensor(prior, dtype=head.bias.dtype))
        x = torch.as_tensor(np.random.default_rng(1).standard_normal((200, n_obs)), dtype=torch.float32)
        with torch.no_grad():
            return module.pi(module.encoder({"obs": x})["encoder_out"]["actor"]).numpy(), head.weight.detach().numpy()

    small, w = logits(0.01)
    assert np.abs(small - prior).max() < 0.05
    assert np.allclose(w @ w.T, 1e-4 * np.eye(len(prior)), atol=1e-9)  # orthogonal rows, gain 0.01
    default, _ = logits(None)
    assert np.abs(default - prior).max() > 0.1
    config = {"fcnet_hiddens": [64, 64], "head_fcnet_hiddens": [], "action_prior": prior[:3]}
    with pytest.raises(ValueError, match="action_prior has 3 logits"):
        PriorMaskingModule(observation_space=obs_space, action_space=act_space, model_config=config)
