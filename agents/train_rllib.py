"""PPO from RLlib (Ray's new API stack, action masks honoured) on a contactgym environment.

    python agents/train_rllib.py [--env contactgym/WallReach-v0] [--timesteps N] [--seed 0]
        [--num-env-runners 2] [--address HOST:PORT] [--physics rapier|mujoco] [--checkpoint-every N] [--out DIR]

The training, its options and its run directory are those of :mod:`contactgym.rllib`;
evaluate the result with ``agents/evaluate.py --model DIR`` (its ``config.json`` names
the algorithm, ``rllib_ppo``).
"""

import sys

from contactgym.rllib import main

if __name__ == "__main__":
    sys.exit(main())
