"""The policy trained by ``train.py`` (``weights.npz`` beside this file) as a controller:

    apf-mj benchmark forest,gaps --robot ddmr_xl430 --first 1000 --worlds 10 --seeds 0 \
        --controllers examples/learned_policy/policy.py:Policy,apf_robust,dwa --out DIR

The weights are read once, when this file is imported: a missing or broken ``weights.npz`` is
one line naming it (exit status 2) before any run.
"""

from pathlib import Path

from apf_mj.gym import PolicyController, load_policy

WEIGHTS = Path(__file__).resolve().with_name("weights.npz")
MODEL = load_policy(WEIGHTS)


class Policy(PolicyController):
    """A linear tanh policy on 12 lidar sectors, trained by CMA-ES on forest and gaps."""

    def __init__(self) -> None:
        super().__init__(MODEL)
