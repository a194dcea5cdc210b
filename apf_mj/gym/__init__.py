"""Learned and external policies: a Gymnasium environment over the same loop (docs/gym.md).

:mod:`~apf_mj.gym.features` is what a policy sees and :mod:`~apf_mj.gym.actions` what its
action means, one text each for the environment and for the controller that runs a trained
policy, :class:`~apf_mj.gym.policy.PolicyController` (docs/learned.md).

Importing this package registers ``apf_mj/Navigate-v0`` (:class:`~apf_mj.gym.env.NavigateEnv`)
where Gymnasium is installed (``pip install 'apf-mj[gym]'``):
``gymnasium.make("apf_mj/Navigate-v0", scenario=PATH)`` or ``family="forest"``. Its observation
is a ``Dict``; ``gymnasium.wrappers.FlattenObservation`` makes it one ``Box``. A trained
policy runs as a controller without Gymnasium.
"""

from __future__ import annotations

from typing import Any

#: The environment's id.
ENV_ID = "apf_mj/Navigate-v0"

try:
    import gymnasium
except ImportError:  # the controller side needs no Gymnasium
    gymnasium = None
if gymnasium is not None and ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="apf_mj.gym.env:NavigateEnv")

__all__: list[str] = ["ENV_ID", "MlpPolicy", "NavigateEnv", "PolicyController", "Reward",
                      "load_policy"]

_POLICY_NAMES = ("MlpPolicy", "PolicyController", "load_policy")


def __getattr__(name: str) -> Any:
    if name in _POLICY_NAMES:
        from apf_mj.gym import policy

        return getattr(policy, name)
    if name == "NavigateEnv":
        from apf_mj.gym.env import NavigateEnv

        return NavigateEnv
    if name == "Reward":
        from apf_mj.gym.reward import Reward

        return Reward
    raise AttributeError(f"module 'apf_mj.gym' has no attribute {name!r}")
