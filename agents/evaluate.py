"""Headless evaluation on held-out seeds: a trained agent and the scripted baselines.

    python agents/evaluate.py [--env contactgym/WallReach-v0] [--model runs/latest/model.zip]
        [--algo ppo] [--episodes 100] [--baselines all|none|a,b] [--workers 2] [--out runs/latest/eval.json]
        [--physics rapier|mujoco|rapier,mujoco] [--ray [ADDRESS]] [--actors N]

The evaluation itself, its options and its JSON report are those of
:mod:`contactgym.evaluation` (also ``contactgym eval``).
"""

import sys

from contactgym.evaluation import main

if __name__ == "__main__":
    sys.exit(main())
