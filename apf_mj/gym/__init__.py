"""Learned and external policies: a Gymnasium environment over the same loop (docs/gym.md).

:mod:`~apf_mj.gym.features` is what a policy sees and :mod:`~apf_mj.gym.actions` what its
action means, one text each for the environment and for the controller that runs a trained
policy.
"""

__all__: list[str] = []
