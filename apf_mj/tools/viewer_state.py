"""What the live viewer's keys change, without a display or MuJoCo: :class:`ViewerState`.

The key codes are GLFW's, as ``mujoco.viewer.launch_passive``'s ``key_callback`` receives them;
:func:`tunables_for` picks the parameters Up / Down change for a controller kind. The viewer
itself (:mod:`apf_mj.tools.viewer`) applies the keys between control ticks and draws what this state
holds (the trails, the overlay texts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from apf_mj.control.interface import RobotInfo
from apf_mj.experiments.scenario import Scenario, ScenarioError

__all__ = [
    "KEY_BACKSPACE", "KEY_DOWN", "KEY_LEFT", "KEY_MINUS", "KEY_PLUS", "KEY_R", "KEY_RIGHT",
    "KEY_SPACE", "KEY_T", "KEY_UP", "Tunable", "ViewerState", "parameter_value", "tunables_for"
]

# GLFW key codes (letters are their upper-case ASCII codes)
KEY_SPACE = 32
KEY_MINUS = 45
KEY_PLUS = 61  # the '=' key, which carries '+'
KEY_R = 82
KEY_T = 84
KEY_BACKSPACE = 259
KEY_RIGHT = 262
KEY_LEFT = 263
KEY_DOWN = 264
KEY_UP = 265

#: A trail point is added once the robot has moved this far from the last one.
_TRAIL_STEP_M = 0.01


@dataclass(frozen=True)
class Tunable:
    """A controller parameter the viewer's keys change."""

    key: str
    """Dotted scenario key, e.g. ``controller.k_att``."""
    label: str
    factor: float = 1.25
    """Up multiplies the value by this, Down divides it."""

    @property
    def name(self) -> str:
        """The parameter's field name (the last part of the key)."""
        return self.key.rsplit(".", 1)[-1]


def tunables_for(scenario: Scenario) -> tuple[Tunable, ...]:
    """The parameters the keys change for the scenario's controller kind.

    ``apf_force``: ``k_att``, ``k_rep``, ``safe_distance_m``; ``distance_vector``:
    ``v_max_mps``, ``eta``, ``influence_m`` (its counterpart of the safe distance). Another kind
    gets its first three positive numeric parameters.
    """
    kind = scenario.controller.kind
    known = {
        "apf_force": (
            ("k_att", "k_att"),
            ("k_rep", "k_rep"),
            ("safe_distance_m", "safe distance (m)"),
        ),
        "distance_vector": (
            ("v_max_mps", "v_max (m/s)"),
            ("eta", "eta (m^3)"),
            ("influence_m", "influence rho_0 (m)"),
        ),
    }
    params = scenario.controller.params
    chosen = known.get(kind)
    if chosen is None:
        numeric = [
            (name, name)
            for name, value in vars(params).items()
            if isinstance(value, float) and value > 0
        ]
        chosen = tuple(numeric[:3])
    return tuple(
        Tunable(f"controller.{name}", label) for name, label in chosen if hasattr(params, name)
    )


def parameter_value(params: object, name: str, robot: RobotInfo | None = None) -> float:
    """The value of the controller parameter ``name`` of ``params``; one left unset (None) as
    it resolves for ``robot`` (the parameters' ``for_robot``), NaN where it cannot be resolved
    here."""
    value = getattr(params, name)
    if value is None and robot is not None and callable(getattr(params, "for_robot", None)):
        value = getattr(params.for_robot(robot), name)  # type: ignore[attr-defined]
    return math.nan if value is None else float(value)


class ViewerState:
    """What the viewer's keys change, without a display: parameters, pause, restart, trails.

    ``scenario`` is the current scenario (the base one with the parameter changes so far);
    ``policy_version`` counts the changes, so the loop knows when to rebuild the policy.
    ``time_s`` is the simulated time of the current run, ``trails`` whether they are drawn,
    ``true_trail`` / ``estimate_trail`` the points so far of this run.
    """

    def __init__(self, scenario: Scenario, robot: RobotInfo | None = None) -> None:
        self.base = scenario
        self.scenario = scenario
        self.robot = robot
        """The robot driven (a key left unset shows, and is tuned from, its value for it)."""
        self.tunables = tunables_for(scenario)
        self.selected = 0
        self.paused = False
        self.trails = True
        self.time_s = 0.0
        self.runs = 0
        self.policy_version = 0
        self.restart_requested = False
        self.finished = False
        self.message = ""
        self.true_trail: list[tuple[float, float]] = []
        self.estimate_trail: list[tuple[float, float]] = []

    # --- keys -----------------------------------------------------------------------------

    def handle_key(self, keycode: int) -> bool:
        """Apply one key press; False for a key the viewer does not use."""
        if keycode in (KEY_UP, KEY_PLUS):
            self.adjust(+1)
        elif keycode in (KEY_DOWN, KEY_MINUS):
            self.adjust(-1)
        elif keycode == KEY_RIGHT:
            self.select(+1)
        elif keycode == KEY_LEFT:
            self.select(-1)
        elif keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode in (KEY_BACKSPACE, KEY_R):
            self.restart_requested = True
        elif keycode == KEY_T:
            self.trails = not self.trails
        else:
            return False
        return True

    def select(self, step: int) -> None:
        """Select the next (``+1``) or previous (``-1``) parameter."""
        if self.tunables:
            self.selected = (self.selected + step) % len(self.tunables)

    def value(self, tunable: Tunable) -> float:
        """The current value of a parameter; one left unset as it resolves for :attr:`robot`
        (the parameters' ``for_robot``), NaN where it cannot be resolved here."""
        return parameter_value(self.scenario.controller.params, tunable.name, self.robot)

    def adjust(self, direction: int) -> None:
        """Raise (``+1``) or lower (``-1``) the selected parameter, validated by the scenario."""
        if not self.tunables:
            self.message = f"no parameters to tune for kind {self.scenario.controller.kind!r}"
            return
        tunable = self.tunables[self.selected]
        if math.isnan(self.value(tunable)):
            self.message = f"{tunable.label} is unset (the law resolves it for the robot)"
            return
        new = self.value(tunable) * tunable.factor**direction
        new = float(f"{new:.6g}")
        try:
            self.scenario = self.scenario.replace([f"{tunable.key}={new!r}"])
        except ScenarioError as err:
            self.message = str(err)
            return
        self.policy_version += 1
        self.message = f"{tunable.label} = {new:g}"

    # --- the run ----------------------------------------------------------------------------

    def begin_run(self) -> None:
        """A (re)start: time back to 0, trails cleared, the restart request consumed."""
        self.time_s = 0.0
        self.restart_requested = False
        self.finished = False
        self.true_trail.clear()
        self.estimate_trail.clear()
        self.runs += 1

    def should_step(self) -> bool:
        """Whether the loop may advance the simulation now."""
        return not self.paused and not self.restart_requested

    def record(
        self, t_s: float, true_xy: tuple[float, float], estimate_xy: tuple[float, float] | None
    ) -> bool:
        """Note the time and the poses of a tick; True when a trail point was added."""
        self.time_s = t_s
        added = _append_point(self.true_trail, true_xy)
        if estimate_xy is not None:
            added = _append_point(self.estimate_trail, estimate_xy) or added
        return added

    def overlay(self) -> tuple[str, str]:
        """The two text columns shown top left: labels and values."""
        status = "paused" if self.paused else ("finished" if self.finished else "running")
        left = ["apf-mj view", "time", "status", "controller"]
        right = [self.scenario.name, f"{self.time_s:6.2f} s", status, self.scenario.controller.kind]
        for i, tunable in enumerate(self.tunables):
            left.append(("> " if i == self.selected else "  ") + tunable.label)
            value = self.value(tunable)
            right.append("unset" if math.isnan(value) else f"{value:.4g}")
        left.append("trails")
        right.append("on" if self.trails else "off")
        if self.message:
            left.append("last")
            right.append(self.message)
        return "\n".join(left), "\n".join(right)

    @staticmethod
    def help_text() -> tuple[str, str]:
        """The two text columns shown bottom left: keys and what they do."""
        keys = ["Up / Down", "Left / Right", "Space", "Backspace / R", "T"]
        does = [
            "raise / lower the selected parameter",
            "select the parameter",
            "pause",
            "restart",
            "trails",
        ]
        return "\n".join(keys), "\n".join(does)


def _append_point(trail: list[tuple[float, float]], xy: tuple[float, float]) -> bool:
    if trail and math.hypot(xy[0] - trail[-1][0], xy[1] - trail[-1][1]) < _TRAIL_STEP_M:
        return False
    trail.append((float(xy[0]), float(xy[1])))
    return True
