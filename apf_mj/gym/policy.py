"""A learned (or any external) policy as an :class:`apf_mj.Controller` (docs/learned.md).

:class:`PolicyController` wraps a policy, a callable from the observation of
:class:`~apf_mj.gym.features.Features` (a dict of arrays) to an action in ``[-1, 1]^2``
(:mod:`~apf_mj.gym.actions`), or a saved model: a file path. Each tick it encodes the
observation, calls the policy, remembers the action (the next observation's ``last_action``)
and returns the action's :class:`~apf_mj.control.interface.Command`. It declares the lidar
(``sensors = ("lidar",)``): a scenario without it is refused before the run.

A saved model is an ``.npz`` file (:data:`MODEL_FORMAT`) of a :class:`MlpPolicy`, a small numpy
network of tanh layers over the flattened observation, with the :class:`Features` options it
was trained with:

==================  ====================================================================
key                 what
==================  ====================================================================
``format``          the text :data:`MODEL_FORMAT`
``layers``          the number of layers *n* (>= 1)
``weights_<k>``     layer *k*'s matrix, shape (out, in), for *k* = 0 .. *n* - 1
``biases_<k>``      layer *k*'s biases, shape (out,); every layer is followed by tanh, the
                    last one's out is 2 (the action)
``obs_offset``      shape (in,): the input is ``clip((x - obs_offset) / obs_scale,
``obs_scale``       -obs_clip, obs_clip)``, x the observation's arrays concatenated in
``obs_clip``        :data:`~apf_mj.gym.features.FEATURE_KEYS` order
``beams``           :class:`Features`' ``beams`` (in = beams + 6)
``range_max_m``     :class:`Features`' ``range_max_m``
``action``          the action mode, one of :data:`~apf_mj.gym.actions.ACTION_MODES`
==================  ====================================================================

A file that is missing or not such a model is one :class:`~apf_mj.errors.ControllerSpecError`
naming the file (a user error: exit status 2 from the command line where it is raised before
the runs, as when a controller's module loads its model on import; raised by a controller built
inside a run, it is that run's ``controller_error``).
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from apf_mj.control.interface import Command, Controller, Observation, Task
from apf_mj.errors import ControllerSpecError, one_line
from apf_mj.gym.actions import check_mode, command_of
from apf_mj.gym.features import FEATURE_KEYS, Features

__all__ = ["MODEL_FORMAT", "MlpPolicy", "PolicyController", "flatten", "load_policy"]

#: The ``format`` entry of a saved model.
MODEL_FORMAT = "apf_mj-mlp-1"

#: Observation arrays a policy reads: a :meth:`Features.encode` dict.
Obs = Mapping[str, np.ndarray]


def flatten(obs: Obs) -> np.ndarray:
    """The observation's arrays concatenated in :data:`FEATURE_KEYS` order (float64)."""
    return np.concatenate([np.asarray(obs[k], dtype=np.float64).ravel() for k in FEATURE_KEYS])


class MlpPolicy:
    """A numpy network of tanh layers: ``obs dict -> action`` in [-1, 1]^2 (see the module
    notes); saved and loaded as an ``.npz`` file."""

    def __init__(self, layers: Sequence[tuple[np.ndarray, np.ndarray]], *, beams: int = 36,
                 range_max_m: float = 3.5, action: str = "twist",
                 obs_offset: Any = None, obs_scale: Any = None,
                 obs_clip: float = np.inf) -> None:
        self.layers = [(np.asarray(w, dtype=np.float64), np.asarray(b, dtype=np.float64))
                       for w, b in layers]
        self.beams, self.range_max_m, self.action = int(beams), float(range_max_m), action
        n_in = self.beams + 6
        self.obs_offset = np.zeros(n_in) if obs_offset is None else np.asarray(
            obs_offset, dtype=np.float64)
        self.obs_scale = np.ones(n_in) if obs_scale is None else np.asarray(
            obs_scale, dtype=np.float64)
        self.obs_clip = float(obs_clip)
        self._check(n_in)

    def _check(self, n_in: int) -> None:
        check_mode(self.action)
        if not self.layers:
            raise ValueError("layers: expected at least one (weights, biases) layer, got none")
        if self.obs_offset.shape != (n_in,) or self.obs_scale.shape != (n_in,):
            raise ValueError(f"obs_offset, obs_scale: expected shape ({n_in},) (beams + 6), "
                             f"got {self.obs_offset.shape} and {self.obs_scale.shape}")
        if not np.all(self.obs_scale > 0):
            raise ValueError("obs_scale: expected every entry > 0")
        size = n_in
        for k, (w, b) in enumerate(self.layers):
            if w.ndim != 2 or w.shape[1] != size or b.shape != (w.shape[0],):
                raise ValueError(f"layer {k}: expected weights ({w.shape[0] if w.ndim else '?'}"
                                 f", {size}) and biases of its rows, got {w.shape} and "
                                 f"{b.shape}")
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
                raise ValueError(f"layer {k}: expected finite weights and biases")
            size = w.shape[0]
        if size != 2:
            raise ValueError(f"layers: expected the last layer to give 2 numbers, got {size}")

    def features(self) -> Features:
        """A :class:`Features` with the options this policy was trained with."""
        return Features(beams=self.beams, range_max_m=self.range_max_m)

    def __call__(self, obs: Obs) -> np.ndarray:
        x = (flatten(obs) - self.obs_offset) / self.obs_scale
        x = np.clip(x, -self.obs_clip, self.obs_clip)
        for w, b in self.layers:
            x = np.tanh(w @ x + b)
        return x

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model to ``path`` (an ``.npz`` file, :data:`MODEL_FORMAT`)."""
        arrays: dict[str, Any] = {
            "format": np.array(MODEL_FORMAT), "layers": np.array(len(self.layers)),
            "obs_offset": self.obs_offset, "obs_scale": self.obs_scale,
            "obs_clip": np.array(self.obs_clip), "beams": np.array(self.beams),
            "range_max_m": np.array(self.range_max_m), "action": np.array(self.action)}
        for k, (w, b) in enumerate(self.layers):
            arrays[f"weights_{k}"], arrays[f"biases_{k}"] = w, b
        with open(path, "wb") as f:
            np.savez(f, **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> MlpPolicy:
        """The model saved at ``path``; a :class:`ControllerSpecError` naming the file when it
        is missing or not such a model."""
        shown = os.fspath(path)
        try:
            if not os.path.isfile(shown):
                raise FileNotFoundError(shown)
            if not zipfile.is_zipfile(shown):
                raise ValueError("not an .npz file")
            with np.load(shown, allow_pickle=False) as data:
                if "format" not in data.files or str(data["format"]) != MODEL_FORMAT:
                    got = str(data["format"]) if "format" in data.files else "no format entry"
                    raise ValueError(f"expected format {MODEL_FORMAT!r}, got {got}")
                n = int(data["layers"])
                layers = [(data[f"weights_{k}"], data[f"biases_{k}"]) for k in range(n)]
                return cls(layers, beams=int(data["beams"]),
                           range_max_m=float(data["range_max_m"]), action=str(data["action"]),
                           obs_offset=data["obs_offset"], obs_scale=data["obs_scale"],
                           obs_clip=float(data["obs_clip"]))
        except FileNotFoundError:
            why = "not found"
        except KeyError as err:
            why = f"no entry {err}"
        except ValueError as err:
            why = str(err)
        except (OSError, TypeError, zipfile.BadZipFile, EOFError) as err:
            why = f"{type(err).__name__}: {err}"
        raise ControllerSpecError(one_line(f"model: expected an apf-mj policy file "
                                           f"({MODEL_FORMAT}, .npz), got {shown!r} ({why})"))


def load_policy(path: str | os.PathLike[str]) -> MlpPolicy:
    """:meth:`MlpPolicy.load`."""
    return MlpPolicy.load(path)


class PolicyController(Controller):
    """A policy run as a controller: ``policy`` is a callable ``obs dict -> action`` or the
    path of a saved model (:func:`load_policy`); ``features`` the :class:`Features` it sees (a
    saved model's own by default, ``Features()`` for a callable) and ``action`` the action mode
    (a saved model's own by default, else ``"twist"``)."""

    sensors = ("lidar",)

    def __init__(self, policy: Callable[[Obs], Any] | str | os.PathLike[str], *,
                 features: Features | None = None, action: str | None = None) -> None:
        super().__init__(None)
        if isinstance(policy, (str, os.PathLike)):
            policy = load_policy(policy)
        if not callable(policy):
            raise ControllerSpecError(f"policy: expected a callable obs -> action or a model "
                                      f"file's path, got {policy!r}")
        own = policy if isinstance(policy, MlpPolicy) else None
        self.policy = policy
        self.features = features if features is not None else (
            own.features() if own is not None else Features())
        self.action = check_mode(action if action is not None else (
            own.action if own is not None else "twist"))

    def reset(self, task: Task) -> None:
        super().reset(task)
        self.features.reset(task)

    def step(self, obs: Observation) -> Command:
        action = np.asarray(self.policy(self.features.encode(obs)), dtype=np.float64)
        self.features.act(action)
        return command_of(action, self.task.robot, self.action)
