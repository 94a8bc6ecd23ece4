"""PPO from RLlib (Ray's new API stack, action masks honoured) on a contactgym environment.

    python agents/train_rllib.py [--env contactgym/WallReach-v0] [--timesteps N] [--seed 0]
        [--num-env-runners 2] [--address HOST:PORT] [--physics rapier|mujoco] [--checkpoint-every N] [--out DIR]

Hyperparameters come from ``agents/hyperparams/rllib_ppo.yml`` (the entry of the
environment; what it leaves out, and environments without an entry, take
``contactgym.rllib.DEFAULTS``). The training, its options and its run directory are
those of :mod:`contactgym.rllib`; evaluate the result with
``agents/evaluate.py --model DIR`` (its ``config.json`` names the algorithm, ``rllib_ppo``).
"""

import sys
from pathlib import Path

import yaml

from contactgym.rllib import main

HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams" / "rllib_ppo.yml"

if __name__ == "__main__":
    sys.exit(main(entries=yaml.safe_load(HYPERPARAMS.read_text()) or {}))
