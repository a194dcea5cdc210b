"""apf_mj.sim.summary: verdicts from ground truth. A robot at rest within the goal's tolerance
has reached it, done said or not; ``goal.must_stop = false`` ends a run the moment the true
position is within the tolerance; ``stuck``, ``stopped_outside_tolerance`` and ``timeout`` are
only given outside it; any contact is a ``collision``; and no failure's text contradicts the
summary's figures, for every failure code the package can give (collected from its source)."""

from __future__ import annotations

import ast
import itertools
import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from apf_mj.control.interface import Command
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import parse_scenario
from apf_mj.sim.monitors import StuckMonitor
from apf_mj.sim.summary import OUTSIDE_TOLERANCE_CODES, summarise
from apf_mj.sim.trace import COLUMN, TRACE_COLUMNS

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "apf_mj"

#: A straight run to a goal 0.5 m ahead; a still robot is judged after 1 s.
AHEAD = """
name = "verdict"
robot = "ddmr_xl430"
duration_s = 8.0
[goal]
x_m = 0.5
y_m = 0.0
tolerance_m = 0.1
[sim]
stuck_timeout_s = 1.0
"""

#: Paper B's robot and its apf_robust law with a post 0.15 m beside the goal: the repulsion
#: holds the robot 0.05 m short, where it stops without saying done.
NEAR_GOAL = """
name = "near-goal-post"
robot = "ddmr_xl430"
duration_s = 20.0
[goal]
x_m = 1.0
y_m = 0.0
tolerance_m = 0.1
[controller]
kind = "apf_robust"
[sim]
stuck_timeout_s = 2.0
[[obstacles]]
x_m = 1.0
y_m = 0.15
radius_m = 0.0
"""

#: A thin wall 0.01 m beyond the goal: the robot driving at it stops against it, within the
#: tolerance.
WALL_AT_GOAL = AHEAD + """
[[obstacles]]
shape = "box"
x_m = 0.53
y_m = 0.0
size_x_m = 0.04
size_y_m = 0.6
"""


class Ahead:
    """A controller of one's own: straight ahead at ``speed_mps`` until the odometry has covered
    ``distance_m``, then the wheels at rest; it never says ``done``."""

    def __init__(self, distance_m: float = math.inf, speed_mps: float = 0.1) -> None:
        self.distance_m = distance_m
        self.speed_mps = speed_mps
        self.x0 = None

    def reset(self, task) -> None:
        self.x0 = None

    def step(self, obs) -> Command:
        if self.x0 is None:
            self.x0 = obs.pose_est.x_m
        if obs.pose_est.x_m - self.x0 >= self.distance_m:
            return Command(v_mps=0.0, omega_radps=0.0)
        return Command(v_mps=self.speed_mps, omega_radps=0.0)


# --- the failure codes, collected from the package's source ------------------------------------


def _codes_in(path: Path) -> set[str]:
    """The failure codes ``path`` can give: the first argument of a call to ``failure(...)`` or
    ``_end(...)``, a ``code=`` keyword, a parameter ``code``'s default, and a dict literal's
    ``"code"`` value."""
    codes = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.arguments):
            named = node.args[len(node.args) - len(node.defaults):]
            codes.update(d.value for a, d in zip(named, node.defaults, strict=True)
                         if a.arg == "code" and isinstance(d, ast.Constant)
                         and isinstance(d.value, str))
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else getattr(func, "attr", "")
            if name in ("failure", "_end", "_failure") and node.args and isinstance(
                    node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                codes.add(node.args[0].value)
            codes.update(k.value.value for k in node.keywords if k.arg == "code"
                         and isinstance(k.value, ast.Constant) and isinstance(k.value.value, str))
        elif isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if (isinstance(key, ast.Constant) and key.value == "code"
                        and isinstance(value, ast.Constant) and isinstance(value.value, str)):
                    codes.add(value.value)
    return codes


def _collect() -> tuple[set[str], set[str]]:
    """(the loop's codes: every module but summary.py; the verdict's own: summary.py's)."""
    loop, verdict = set(), set()
    for path in sorted(PACKAGE.rglob("*.py")):
        (verdict if path == PACKAGE / "sim" / "summary.py" else loop).update(_codes_in(path))
    return loop, verdict


LOOP_CODES, VERDICT_CODES = _collect()
ALL_CODES = LOOP_CODES | VERDICT_CODES


def test_the_codes_are_collected_from_every_kind_of_source():
    """The scan finds a monitor's ``failure(...)``, the simulation's ``_end(...)`` and the
    verdict's dict literals (so a new code written either way is in the tests below)."""
    assert {"stuck", "left_floor", "physics_warning"} <= LOOP_CODES  # monitors.failure(...)
    assert {"controller_error", "interrupted"} <= LOOP_CODES  # Simulation._end(...), defaults
    assert "controller_timeout" in LOOP_CODES  # code= keywords
    assert {"collision", "timeout", "stopped_outside_tolerance"} <= VERDICT_CODES  # dicts
    assert set(OUTSIDE_TOLERANCE_CODES) <= ALL_CODES


@pytest.mark.parametrize("code", sorted(ALL_CODES))
def test_every_code_is_documented(code):
    """Each code is named where summary.json's ``failure`` is documented: the field's docstring
    and docs/outputs.md."""
    tree = ast.parse((PACKAGE / "sim" / "summary.py").read_text(encoding="utf-8"))
    summary_class = next(n for n in tree.body if isinstance(n, ast.ClassDef)
                         and n.name == "Summary")
    body = summary_class.body
    doc = next(body[i + 1].value.value for i, n in enumerate(body[:-1])
               if isinstance(n, ast.AnnAssign) and getattr(n.target, "id", "") == "failure")
    assert f"``{code}``" in doc
    outputs = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    row = next(line for line in outputs.splitlines() if line.startswith("| `failure` |"))
    assert f"`{code}`" in row


# --- every code against the figures --------------------------------------------------------


SCENARIO = parse_scenario(AHEAD, "grid.toml")
GOAL = (SCENARIO.goal.x_m, SCENARIO.goal.y_m)
TOLERANCE = SCENARIO.goal.tolerance_m
WORLD = SimpleNamespace(handles=SimpleNamespace(footprint_radius_m=0.1, footprint_offset_m=0.0,
                                               top_wheel_radps=6.0,
                                               servo=SimpleNamespace(unit_radps=0.024)))


def _loop_failure(code: str | None, x: float, y: float) -> dict | None:
    """The failure the loop would end the run with, written by the part that gives it where that
    is cheap (the stuck monitor's own text), else a stand-in text."""
    if code is None:
        return None
    if code == "stuck":
        monitor = StuckMonitor(1.0, *GOAL, TOLERANCE)
        monitor.reset(x, y, 0.0)
        return monitor.check(x, y, 1.0, False)  # None within the tolerance: at rest there
    return {"code": code, "text": f"{code}, as the loop gives it"}


def _summary(code, goal_error_m, collisions, arrived):
    """The summary of a run that ended ``goal_error_m`` from the goal, straight short of it."""
    x, y = GOAL[0] - goal_error_m, GOAL[1]
    rows = np.zeros((3, len(TRACE_COLUMNS)))
    rows[:, COLUMN["t_s"]] = (0.0, 0.02, 0.04)
    rows[:, COLUMN["x_m"]] = (0.0, x, x)
    measures = {
        "true_pose": [x, y, 0.0], "odometry_pose": [x, y, 0.0], "odometry_error_m": 0.0,
        "heading_error_rad": 0.0, "path_length_m": x, "estimated_path_length_m": x,
        "min_clearance_m": -0.001 if collisions else 0.2, "collisions": collisions,
        "first_collision_time_s": 0.02 if collisions else None, "max_wheel_rpm": 20.0,
        "arrived": arrived, "arrival_time_s": 0.04 if arrived else None, "sim_time_s": 0.04,
        "wall_time_s": 0.01, "real_time_factor": 4.0, "failure": _loop_failure(code, x, y),
        "mujoco_warnings": 0, "min_footprint_clearance_m": 0.2,
    }
    return summarise(SCENARIO, WORLD, _Trace(rows), measures), measures["failure"]


class _Trace:
    """As much of :class:`~apf_mj.sim.trace.Trace` as :func:`summarise` reads."""

    def __init__(self, rows):
        self.data = rows
        self.events = []

    def __getitem__(self, column):
        return self.data[:, COLUMN[column]]

    def __len__(self):
        return len(self.data)


def assert_consistent(s) -> None:
    """No failure text contradicts the summary's figures, nor the verdict its figures."""
    failure = s["failure"]
    error, tolerance = s["final_goal_error_m"], s["scenario"]["goal"]["tolerance_m"]
    assert s["passed"] is (failure is None)
    assert s["reached"] is (failure is None and error <= tolerance)
    if s["reached"]:
        assert s["collisions"] == 0 and s["time_to_goal_s"] is not None
    else:
        assert s["time_to_goal_s"] is None
    if failure is None:
        return
    code, text = failure["code"], failure["text"]
    if s["collisions"] and code != "interrupted":
        assert code == "collision"
    if code == "collision":
        assert s["collisions"] > 0
        assert re.match(rf"{s['collisions']} robot-obstacle contact\(s\)", text)
    if code in OUTSIDE_TOLERANCE_CODES:
        assert error > tolerance
    for figure in re.findall(r"(\d+\.\d+) m from (?:the|its) goal|ended (\d+\.\d+) m from", text):
        assert float(next(f for f in figure if f)) == pytest.approx(error, abs=5e-4)
    for figure in re.findall(r"tolerance (\d+(?:\.\d+)?) m", text):
        assert float(figure) == pytest.approx(tolerance)
    where = re.search(r"\(at (-?\d+\.\d+), (-?\d+\.\d+)\)", text)
    if where:
        xy = tuple(float(v) for v in where.groups())
        assert xy == pytest.approx(tuple(s["final_true_pose"][:2]), abs=5e-4)


@pytest.mark.parametrize("code", [None, *sorted(LOOP_CODES)])
def test_no_failure_contradicts_the_figures(code):
    """Each failure the loop can end a run with, inside and outside the tolerance, with and
    without a contact, said done or not: the verdict and its text agree with the figures."""
    for error, collisions, arrived in itertools.product((0.04, 0.3), (0, 2), (False, True)):
        s, loop = _summary(code, error, collisions, arrived)
        s = s.to_dict()
        assert_consistent(s)
        got = s["failure"]
        if collisions:
            want = "interrupted" if code == "interrupted" else "collision"
            assert got["code"] == want
            if loop is not None and want == "collision":  # what else went wrong is kept
                assert loop["text"] in got["text"]
        elif loop is not None and not (error <= TOLERANCE and code in OUTSIDE_TOLERANCE_CODES):
            assert got == loop  # the loop's own failure stands
        elif error <= TOLERANCE:
            assert got is None and s["reached"]
        else:
            assert got["code"] == ("stopped_outside_tolerance" if arrived else "timeout")


def test_every_code_is_given_by_the_figures_somewhere():
    """The grid above reaches every code the package has (none is left untested)."""
    seen = set()
    for code in [None, *LOOP_CODES]:
        for error, collisions, arrived in itertools.product((0.04, 0.3), (0, 2), (False, True)):
            failure = _summary(code, error, collisions, arrived)[0].failure
            seen.add(None if failure is None else failure["code"])
    assert seen == ALL_CODES | {None}


# --- real runs ------------------------------------------------------------------------------


def run(text: str, controller=None, sets=()):
    return run_scenario(parse_scenario(text, "verdict.toml", list(sets)),
                        controller=controller).summary


def test_a_controller_that_stops_within_the_tolerance_without_done_has_reached():
    s = run(AHEAD, Ahead(distance_m=0.46))
    assert_consistent(s)
    assert s["reached"] and s["passed"] and s["failure"] is None
    assert 0.02 < s["final_goal_error_m"] < 0.06  # stopped about 0.04 m short
    # at rest: still for sim.stuck_timeout_s (1 s) there, which ends the run
    assert s["events"][-1]["event"] == "at rest within the goal's tolerance"
    assert s["sim_time_s"] == pytest.approx(s["events"][-1]["t_s"], abs=0.021)
    # the time to the goal: when it came within the tolerance for good (0.4 m at 0.1 m/s)
    assert 3.8 < s["time_to_goal_s"] < 4.5 < s["sim_time_s"]


def test_a_robot_still_outside_the_tolerance_is_stuck_and_says_where():
    s = run(AHEAD, Ahead(distance_m=0.3))
    assert_consistent(s)
    assert s["failure"]["code"] == "stuck" and not s["reached"]
    assert f"{s['final_goal_error_m']:.3f} m from its goal" in s["failure"]["text"]
    assert s["final_goal_error_m"] > 0.1


def test_paper_b_near_goal_layout_with_apf_robust_is_reached():
    s = run(NEAR_GOAL)
    assert_consistent(s)
    assert s["reached"] and s["failure"] is None and s["collisions"] == 0
    # the post beside the goal holds it back to about its own stop radius (0.05 m): it gets
    # there and says so (the blended wavefront carrot brings it in; it used to stop just short,
    # at rest within the tolerance, which tests/test_summary.py's AHEAD cases still cover)
    assert 0.03 < s["final_goal_error_m"] < 0.1
    assert s["events"][-1]["event"] in ("goal reached", "at rest within the goal's tolerance")


def test_a_contact_is_a_collision_even_at_rest_within_the_tolerance():
    s = run(WALL_AT_GOAL, Ahead())
    assert_consistent(s)
    assert s["collisions"] == 1 and s["final_goal_error_m"] < 0.1
    assert s["failure"]["code"] == "collision" and not s["reached"] and not s["passed"]


def test_a_contact_is_a_collision_whatever_else_went_wrong():
    """Pushing against a wall short of the goal: stuck there, but the verdict is the contact,
    and its text keeps the rest."""
    s = run(WALL_AT_GOAL.replace("x_m = 0.53", "x_m = 0.35"), Ahead())
    assert_consistent(s)
    assert s["failure"]["code"] == "collision" and s["final_goal_error_m"] > 0.1
    assert "the run then ended as stuck: " in s["failure"]["text"]


def test_must_stop_false_ends_the_run_as_soon_as_the_goal_is_within_the_tolerance():
    """A robot that never stops: with goal.must_stop = false it has reached the goal on the
    first tick its true position is within the tolerance, and the run ends there; with the
    default it drives through and times out."""
    never_stops = run(AHEAD, Ahead(), ["goal.must_stop=false"])
    assert_consistent(never_stops)
    assert never_stops["reached"] and never_stops["failure"] is None
    assert 0.09 < never_stops["final_goal_error_m"] <= 0.1  # just inside
    assert never_stops["time_to_goal_s"] == pytest.approx(never_stops["sim_time_s"], abs=0.021)
    assert never_stops["scenario"]["goal"]["must_stop"] is False
    assert never_stops["events"][-1]["event"] == (
        "within the goal's tolerance (goal.must_stop = false)")
    drives_through = run(AHEAD, Ahead())
    assert_consistent(drives_through)
    assert drives_through["failure"]["code"] == "timeout"
    assert drives_through["sim_time_s"] == pytest.approx(8.0)
