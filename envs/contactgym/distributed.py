"""Distributed evaluation on Ray: the episodes of :mod:`contactgym.evaluation`
spread over the actors of a Ray cluster (``agents/evaluate.py --ray [ADDRESS]``).

Each actor (:class:`EpisodeRunner`, one CPU) holds one environment per engine
and the policies, built on first use and kept: a trained model is loaded once
per actor, from the model path (which every node must be able to read). An
actor plays one ``(agent, seed, physics)`` job at a time with exactly the code
of the serial run (:func:`contactgym.evaluation._play_one`), so the per-episode
outcomes are bitwise those of the serial run for the same seeds; they are put
back in job order, and the report is the serial one plus a ``"ray"`` entry.

Failures: the actors are created with ``max_restarts`` and ``max_task_retries``,
so when an actor's process (or its node) dies mid-episode Ray restarts it and
runs its unfinished episodes again. A ledger actor beside the driver counts how
often each episode was started; ``"retried"`` in the report is the number of
episodes started more than once. An actor whose restarts are exhausted is
dropped and its jobs go to the others; an episode that could not be played at
all is *lost*, and then :class:`EpisodesLost` is raised instead of writing an
incomplete report (a written report always says ``"lost": 0``).

``import ray`` happens only here and only when a Ray run is asked for: without
Ray installed the rest of the package works and ``--ray`` says what to install
(:class:`RayNotInstalled`).
"""

from __future__ import annotations

import os
import socket
import sys
import time
import uuid
from collections import deque
from dataclasses import dataclass

#: What to install for ``--ray`` (the package's ``ray`` extra; pinned as in pyproject.toml, since the
#: driver and every node of a cluster must run the same Ray).
RAY_REQUIREMENT = "ray[default]==2.61.0"
#: ``--ray`` without an address: start a new local Ray instance (``ray.init(address="local")``).
LOCAL = "local"
#: How long connecting to a cluster's GCS port may take before the address is declared unreachable.
CONNECT_TIMEOUT_S = 10.0
#: How long the actors may take to start (import the package, build the environment).
ACTOR_START_TIMEOUT_S = 300.0
#: Ray's retries: restarts of a dead actor, and re-runs of the episodes it had not finished.
MAX_RESTARTS = 3
MAX_TASK_RETRIES = 3
#: Then the driver's: submissions of one episode to the actors still alive, before it counts as lost.
DRIVER_SUBMISSIONS = 5
#: Episodes queued on each actor at once (one playing, the next ready to start).
IN_FLIGHT = 2
#: Test hook, not an option: when this environment variable names a file in the
#: actors' environment, the first actor to start an episode while the file exists
#: deletes it and kills its own process (``os._exit``), as a crashing worker would.
CRASH_ONCE_ENV = "CONTACTGYM_TEST_RAY_CRASH_ONCE"


class RayNotInstalled(ImportError):
    """``--ray`` was asked for but ``import ray`` fails."""


class EpisodesLost(RuntimeError):
    """Episodes that no actor could play, even after Ray's and the driver's retries."""

    def __init__(self, lost: list[tuple[str, int, str]]):
        self.lost = lost
        shown = ", ".join(f"{a} seed {s} on {p}" for a, s, p in lost[:5]) + (" ..." if len(lost) > 5 else "")
        super().__init__(f"{len(lost)} episode(s) lost (every actor that tried them died): {shown}")


@dataclass(frozen=True)
class RaySettings:
    """Where and how wide a Ray evaluation runs: ``address`` is :data:`LOCAL` (a
    new local instance), ``"auto"`` (the cluster ``ray start`` runs on this
    machine) or ``host:port`` / ``ray://host:port``; ``actors`` defaults to one per
    CPU of the cluster (at most one per episode)."""

    address: str = LOCAL
    actors: int | None = None


def import_ray():
    """``ray``, or :class:`RayNotInstalled` saying what to install."""
    try:
        import ray
    except ImportError as e:
        raise RayNotInstalled(
            f"--ray needs Ray, which is not installed in this environment ({sys.executable}): "
            f"pip install '{RAY_REQUIREMENT}' (on every node of the cluster, beside contactgym)"
        ) from e
    return ray


def gcs_endpoint(address: str) -> tuple[str, int] | None:
    """``(host, port)`` of a ``host:port`` or ``ray://host:port`` address; None for
    :data:`LOCAL` and ``"auto"``, which name no endpoint. ``ValueError`` if malformed."""
    if address in (LOCAL, "auto"):
        return None
    rest = address.removeprefix("ray://")
    host, sep, port = rest.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"bad Ray address {address!r}: expected host:port, ray://host:port, 'auto' or nothing (a local instance)")
    return host.strip("[]"), int(port)


def check_reachable(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Raises ``ConnectionError`` within ``timeout`` if nothing listens at the
    address's endpoint (``ray.init`` itself would retry for a long time)."""
    endpoint = gcs_endpoint(address)
    if endpoint is None:
        return
    try:
        socket.create_connection(endpoint, timeout=timeout).close()
    except OSError as e:
        raise ConnectionError(
            f"no Ray cluster at {address}: cannot connect to {endpoint[0]}:{endpoint[1]} within {timeout:g} s ({e}); "
            f"start one there with `ray start --head --port {endpoint[1]}`, or check the address"
        ) from e


def connect(address: str = LOCAL):
    """Initialises Ray for ``address`` unless it already is; returns ``(ray, owned)``,
    ``owned`` telling whether this call initialised it (and so should shut it down)."""
    ray = import_ray()
    if ray.is_initialized():
        return ray, False
    check_reachable(address)
    if address == LOCAL:
        ray.init(address=LOCAL, include_dashboard=False)
    else:
        ray.init(address=address)
    return ray, True


class Ledger:
    """How many times each episode (by job index) was started, across actor restarts."""

    def __init__(self):
        self.starts: dict[int, int] = {}

    def started(self, index: int) -> None:
        self.starts[index] = self.starts.get(index, 0) + 1

    def retried(self) -> int:
        """Episodes started more than once."""
        return sum(n > 1 for n in self.starts.values())


class EpisodeRunner:
    """A Ray actor's state: the evaluation worker of :mod:`contactgym.evaluation`
    (its environments and policies) in this actor's process."""

    def __init__(self, env_id: str, model: str | None, algo: str | None, ledger: str):
        import ray

        from contactgym import evaluation

        evaluation._init_worker(env_id, model, algo)
        # By name, not by handle: a handle argument would sit in the object store,
        # which a restarted actor must not depend on.
        self.ledger = ray.get_actor(ledger)

    def where(self) -> tuple[str, int]:
        """``(node id, pid)`` of this actor."""
        import ray

        return ray.get_runtime_context().get_node_id(), os.getpid()

    def play(self, index: int, job: tuple[str, int, str]) -> tuple[int, dict]:
        """Plays job ``index``; ``(index, outcome)``."""
        import ray

        from contactgym import evaluation

        ray.get(self.ledger.started.remote(index))
        _crash_if_armed()
        return index, evaluation._play_one(job)


def _crash_if_armed() -> None:
    """The :data:`CRASH_ONCE_ENV` test hook: exactly one process removes the file and dies."""
    marker = os.environ.get(CRASH_ONCE_ENV)
    if not marker:
        return
    try:
        os.unlink(marker)
    except FileNotFoundError:
        return
    os._exit(17)


def run_episodes_ray(
    env_id: str, jobs: list[tuple[str, int, str]], model, algo: str | None, settings: RaySettings = RaySettings(),
    progress: bool = True,
) -> tuple[list[dict], dict]:
    """Plays every ``(agent, seed, physics)`` job on Ray actors, as
    :func:`contactgym.evaluation.run_episodes` does on processes: outcomes in job
    order, and the run's record ``{"address", "gcs_address", "actors", "nodes",
    "retried", "lost", "play_s"}`` (``play_s``: the seconds from the first episode
    submitted to the last one back, the actors' start-up excluded).
    A Python exception raised by an episode is re-raised here, as in a serial run."""
    from tqdm import tqdm

    if settings.actors is not None and settings.actors < 1:
        raise ValueError(f"--actors must be >= 1, got {settings.actors}")
    ray, owned = connect(settings.address)
    from ray.exceptions import ActorDiedError, GetTimeoutError, RayActorError
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    runners, ledger = [], None
    try:
        cpus = int(ray.cluster_resources().get("CPU", 0))
        n = min(settings.actors or max(cpus, 1), len(jobs))
        if n > cpus:
            raise ValueError(f"{n} actors of one CPU each asked for, but the Ray cluster has {cpus} CPU(s)")
        here = ray.get_runtime_context().get_node_id()
        ledger_name = f"contactgym-ledger-{uuid.uuid4().hex}"
        ledger = ray.remote(num_cpus=0, scheduling_strategy=NodeAffinitySchedulingStrategy(here, soft=False))(Ledger).options(
            name=ledger_name).remote()
        actor_class = ray.remote(num_cpus=1, max_restarts=MAX_RESTARTS, max_task_retries=MAX_TASK_RETRIES)(EpisodeRunner)
        model_path = str(model) if model else None
        runners = [actor_class.remote(env_id, model_path, algo, ledger_name) for _ in range(n)]
        try:
            placed = ray.get([r.where.remote() for r in runners], timeout=ACTOR_START_TIMEOUT_S)
        except GetTimeoutError as e:
            raise TimeoutError(f"{n} Ray actors did not start within {ACTOR_START_TIMEOUT_S:g} s") from e
        except RayActorError as e:
            raise RuntimeError(f"a Ray actor could not start (is contactgym importable on every node?): {e}") from e

        results: list[dict | None] = [None] * len(jobs)
        queue = deque(range(len(jobs)))
        tries = [0] * len(jobs)  # submissions by the driver (Ray's own retries come on top)
        live = list(runners)
        pending: dict = {}
        lost: list[int] = []

        def submit(actor) -> None:
            i = queue.popleft()
            tries[i] += 1
            pending[actor.play.remote(i, jobs[i])] = (i, actor)

        t0 = time.perf_counter()
        for actor in live:
            for _ in range(IN_FLIGHT):
                if queue:
                    submit(actor)
        with tqdm(total=len(jobs), desc="episodes", unit="ep", disable=None if progress else True) as bar:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                i, actor = pending.pop(done[0])
                try:
                    _, results[i] = ray.get(done[0])
                    bar.update(1)
                except RayActorError as e:
                    # Ray's restarts or task retries are exhausted for this actor.
                    if isinstance(e, ActorDiedError) and actor in live:
                        live.remove(actor)
                    if live and tries[i] < DRIVER_SUBMISSIONS:
                        queue.appendleft(i)
                    else:
                        lost.append(i)
                        bar.update(1)
                # Refill every live actor; jobs re-queued after an actor died go to the others.
                for a in live:
                    while queue and sum(b is a for _, b in pending.values()) < IN_FLIGHT:
                        submit(a)
                if not live:
                    lost.extend(queue)
                    bar.update(len(queue))
                    queue.clear()
        if lost:
            raise EpisodesLost([jobs[i] for i in sorted(lost)])
        record = dict(
            address=settings.address,
            gcs_address=ray.get_runtime_context().gcs_address,
            actors=n,
            nodes=len({node for node, _ in placed}),
            retried=ray.get(ledger.retried.remote()),
            lost=0,
            play_s=time.perf_counter() - t0,
        )
        return results, record
    finally:
        for r in runners:
            ray.kill(r)
        if ledger is not None:
            ray.kill(ledger)
        if owned:
            ray.shutdown()


def throughput(argv=None) -> int:
    """``python -m contactgym.distributed [--address A] [--env ID] [--agent NAME]
    [--episodes 20] [--actors 1,2]``: episodes per second of one baseline played
    serially in this process and then on Ray with each actor count, in one run
    (one Ray instance) so the figures compare; the actors' start-up is excluded."""
    import argparse

    from contactgym import evaluation

    p = argparse.ArgumentParser(prog="python -m contactgym.distributed", description=throughput.__doc__.split("\n\n")[0])
    p.add_argument("--address", default=LOCAL, help="a Ray cluster's head (host:port, auto) or local (default)")
    p.add_argument("--env", default="contactgym/WallReach-v0")
    p.add_argument("--agent", default="reach_immediately")
    p.add_argument("--physics", default="rapier")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--actors", default="1,2", help="comma-separated actor counts")
    a = p.parse_args(argv)
    jobs = [(a.agent, evaluation.HELD_OUT_SEED + i, a.physics) for i in range(a.episodes)]
    t = time.perf_counter()
    serial = evaluation.run_episodes(a.env, jobs, 1, None, None, progress=False)
    rows = [("serial (1 process, no Ray)", a.episodes / (time.perf_counter() - t))]
    ray, owned = connect(a.address)
    try:
        for n in (int(x) for x in a.actors.split(",")):
            outcomes, record = run_episodes_ray(a.env, jobs, None, None, RaySettings(a.address, n), progress=False)
            assert outcomes == serial, "Ray outcomes differ from the serial run's"
            rows.append((f"ray, {n} actor(s) on {record['nodes']} node(s)", a.episodes / record["play_s"]))
    finally:
        if owned:
            ray.shutdown()
    print(f"{a.env} ({a.physics}), {a.episodes} episodes of {a.agent}, {os.cpu_count()} CPU(s) here:")
    for label, rate in rows:
        print(f"  {label:<32} {rate:6.2f} episodes/s")
    return 0


if __name__ == "__main__":
    sys.exit(throughput())
