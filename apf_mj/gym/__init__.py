"""Learned and external policies: a Gymnasium environment over the same loop (docs/gym.md).

:mod:`~apf_mj.gym.features` is what a policy sees and :mod:`~apf_mj.gym.actions` what its
action means, one text each for the environment and for the controller that runs a trained
policy, :class:`~apf_mj.gym.policy.PolicyController` (docs/learned.md).
"""

from typing import Any

__all__: list[str] = ["MlpPolicy", "PolicyController", "load_policy"]

_POLICY_NAMES = ("MlpPolicy", "PolicyController", "load_policy")


def __getattr__(name: str) -> Any:
    if name in _POLICY_NAMES:
        from apf_mj.gym import policy

        return getattr(policy, name)
    raise AttributeError(f"module 'apf_mj.gym' has no attribute {name!r}")
