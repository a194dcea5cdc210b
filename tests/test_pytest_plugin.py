"""The pytest plugin: scenario files with [expect] become items; failures show measured values."""

from __future__ import annotations

import textwrap

SCENARIO = """
name = "{name}"
robot = "ddmr_xl430"
duration_s = {duration}
[goal]
x_m = 0.6
y_m = 0.0
[[obstacles]]
x_m = 0.3
y_m = 0.25
[expect]
reached = true
max_goal_error_m = 0.1
min_clearance_m = {clearance}
max_collisions = 0
seeds = [0, 1]
"""


def _write(pytester, name, duration=30.0, clearance=0.0):
    pytester.makefile(".toml", **{name: textwrap.dedent(SCENARIO.format(
        name=name, duration=duration, clearance=clearance))})


def test_each_seed_is_an_item_and_passing_scenarios_pass(pytester):
    _write(pytester, "good")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-v")
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(["*good.toml::seed_0 PASSED*", "*good.toml::seed_1 PASSED*"])


def test_a_failing_expectation_reports_measured_next_to_expected(pytester):
    _write(pytester, "short", duration=2.0)
    _write(pytester, "greedy", clearance=5.0)
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=4)
    result.stdout.fnmatch_lines([  # greedy.toml is collected first
        "*min clearance (m)*>= 5.0*FAILED*",
        "*reached*True*False*FAILED*",
        "*reason: timeout*",
    ])


def test_an_invalid_scenario_is_a_collection_error_with_the_message(pytester):
    pytester.makefile(".toml", bad='name = "b"\nrobot = "tank"\nduration_s = 1.0\n'
                      '[goal]\nx_m = 1.0\ny_m = 0.0\n[expect]\nreached = true\n')
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    assert result.ret != 0
    result.stdout.fnmatch_lines(["*bad.toml: robot: expected one of*"])


def test_toml_files_without_expect_are_ignored(pytester):
    pytester.makefile(".toml", pyproject='[project]\nname = "x"\n')
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes()
    assert result.ret == 5  # no tests collected


def test_summaries_are_kept_with_the_out_option(pytester):
    _write(pytester, "kept")
    out = pytester.path / "summaries"
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", f"--apf-mj-out={out}")
    result.assert_outcomes(passed=2)
    assert (out / "kept" / "seed_0" / "summary.json").is_file()


def test_a_start_overlapping_an_obstacle_is_one_line_per_item_not_a_traceback(pytester):
    text = textwrap.dedent(SCENARIO.format(name="overlap", duration=5.0, clearance=0.0))
    text = text.replace("x_m = 0.3\ny_m = 0.25", "x_m = 0.05\ny_m = 0.0")
    pytester.makefile(".toml", overlap=text)
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=2)
    out = result.stdout.lines
    assert len(out) < 60
    hits = [line for line in out if line.startswith("seed ") and "start: expected a start" in line]
    assert len(hits) == 2 and "Traceback" not in result.stdout.str()
