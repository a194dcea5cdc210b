"""Worlds as files: a written world round-trips through load_scenario; a folder of a user's own
scenario files is a family."""

from __future__ import annotations

import sys

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from apf_mj.experiments.scenario import ScenarioError, load_scenario, scenario_from_dict
from apf_mj.experiments.worlds import (
    FAMILIES,
    NoPathError,
    difficulty,
    folder_worlds,
    generate_world,
    write_world,
)

ROOM = """\
name = "{name}"
robot = "ddmr_xl430"
duration_s = 60.0

[goal]
x_m = 2.0
y_m = 0.0

[controller]
kind = "apf_force"
max_speed_mps = 0.05

[[obstacles]]
x_m = 1.0
y_m = {post_y}
radius_m = 0.1
"""


@pytest.mark.parametrize("family", FAMILIES)
def test_a_written_world_loads_as_its_dict(tmp_path, family):
    world = generate_world(family, 1)
    path = write_world(world, tmp_path / "out")
    assert path == tmp_path / "out" / f"{world.name}.toml"
    text = path.read_text(encoding="utf-8")
    assert text.startswith(f"# {world.name}: world 1 of the family '{family}'")
    assert f"shortest_path_m = {world.difficulty['shortest_path_m']:g}" in text
    assert tomllib.loads(text) == world.scenario
    assert load_scenario(path) == scenario_from_dict(world.scenario)
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary left


def test_a_folder_of_scenario_files_is_a_family(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "b_room.toml").write_text(ROOM.format(name="b", post_y=0.0), encoding="utf-8")
    (folder / "a_room.toml").write_text(ROOM.format(name="a", post_y=0.5), encoding="utf-8")
    (folder / "notes.txt").write_text("not a scenario", encoding="utf-8")
    worlds = folder_worlds(folder)
    assert [(w.family, w.index, w.name) for w in worlds] == [("mine", 0, "a_room"),
                                                            ("mine", 1, "b_room")]
    for w in worlds:
        assert w.robot == "ddmr_xl430"
        # the file's parameters are kept for the kind it names (a benchmark runs it with them)
        assert w.scenario["controller"] == {"kind": "apf_force", "max_speed_mps": 0.05}
        loaded = load_scenario(folder / f"{w.name}.toml")
        assert w.difficulty == difficulty(loaded)
        assert scenario_from_dict(w.scenario).obstacles == loaded.obstacles
    # the post on the line must be gone round; the one off it need not
    assert worlds[1].difficulty["path_ratio"] > worlds[0].difficulty["path_ratio"]
    # written worlds read back as a folder family too
    out = tmp_path / "generated"
    written = [write_world(generate_world("gaps", i), out) for i in range(2)]
    again = folder_worlds(out)
    assert [w.name for w in again] == [p.stem for p in written]
    assert [w.difficulty for w in again] == [generate_world("gaps", i).difficulty
                                             for i in range(2)]


def test_folder_errors_are_clear(tmp_path):
    with pytest.raises(ValueError, match="expected a folder"):
        folder_worlds(tmp_path / "missing")
    with pytest.raises(ValueError, match="no scenario files"):
        folder_worlds(tmp_path)
    blocked = tmp_path / "blocked"
    blocked.mkdir()
    walls = "".join(
        f'\n[[obstacles]]\nshape = "wall"\nx_m = {x0}\ny_m = {y0}\nx2_m = {x1}\ny2_m = {y1}\n'
        for x0, y0, x1, y1 in ((1, -5, 1, 5), (-5, -5, 5, -5), (-5, 5, 5, 5), (-5, -5, -5, 5),
                               (5, -5, 5, 5)))
    text = 'name = "shut"\nrobot = "ddmr_xl430"\nduration_s = 60.0\n[goal]\nx_m = 2.0\ny_m = 0.0\n'
    (blocked / "shut.toml").write_text(text + walls, encoding="utf-8")
    with pytest.raises(NoPathError, match="shut.toml"):
        folder_worlds(blocked)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "x.toml").write_text('name = "x"\nrobot = "nope"\n', encoding="utf-8")
    with pytest.raises(ScenarioError):
        folder_worlds(bad)


def test_a_users_head_on_walker_is_kept(tmp_path):
    """A user's world is theirs: the timing rule that refuses generated worlds whose walkers
    no start delay clears (a person walking the robot's own line) is not applied to it."""
    import shutil
    from pathlib import Path

    from apf_mj.experiments.worlds.assess import difficulty
    from apf_mj.experiments.worlds.freespace import NoPathError

    src = Path(__file__).resolve().parents[1] / "scenarios" / "failures" / "head_on_walker.toml"
    shutil.copy(src, tmp_path)
    (world,) = folder_worlds(tmp_path)
    assert world.name == "head_on_walker" and world.difficulty["shortest_path_m"] > 19.0
    with pytest.raises(NoPathError, match="start delay"):
        difficulty(load_scenario(src))


def test_a_folder_world_keeps_its_controller_parameters_without_the_map(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    base = ROOM.format(name="a", post_y=0.5)
    # no kind: the default kind's parameters, written with it; the map is the benchmark's
    (folder / "a.toml").write_text(base.replace('kind = "apf_force"\n', 'map = "known"\n'))
    # only a kind: no parameters, no table
    (folder / "b.toml").write_text(base.replace("max_speed_mps = 0.05\n", ""))
    a, b = folder_worlds(folder)
    assert a.scenario["controller"] == {"kind": "apf_force", "max_speed_mps": 0.05}
    assert "controller" not in b.scenario
