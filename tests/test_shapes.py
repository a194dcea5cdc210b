"""Boxes and walls: their scenario keys (each shape its own, one-line messages), their footprint,
the geoms the world builds for them, the a-priori map and the start check."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from apf_mj.control.interface import MapObstacle
from apf_mj.experiments.scenario import Obstacle, ScenarioError, parse_scenario, scenario_from_dict
from apf_mj.experiments.scenario.geometry import SHAPE_KEYS, footprint, wall_box
from apf_mj.sim.scene import OBSTACLE_BOX, OBSTACLE_CIRCLE, WorldCache, build_world, map_obstacles
from apf_mj.sim.start import check_start

BASE = """\
name = "shapes"
robot = "ddmr_xl430"
duration_s = 10.0
[goal]
x_m = 3.0
y_m = 0.0
"""

BOX = """
[[obstacles]]
shape = "box"
x_m = 1.5
y_m = 0.8
size_x_m = 0.6
size_y_m = 0.2
yaw_rad = 0.5
"""

WALL = """
[[obstacles]]
shape = "wall"
x_m = -1.0
y_m = -1.0
x2_m = 3.0
y2_m = -1.0
thickness_m = 0.2
height_m = 0.5
"""

POST = """
[[obstacles]]
x_m = 1.5
y_m = -0.5
radius_m = 0.1
"""


def _wall(x: float, y: float, x2: float, y2: float, thickness: float = 0.2) -> str:
    return (f'\n[[obstacles]]\nshape = "wall"\nx_m = {x}\ny_m = {y}\nx2_m = {x2}\ny2_m = {y2}\n'
            f"thickness_m = {thickness}\n")


def _parse(*tables: str, overrides=()):
    return parse_scenario(BASE + "".join(tables), "f.toml", overrides)


def _error(*tables: str, overrides=()) -> str:
    with pytest.raises(ScenarioError) as info:
        _parse(*tables, overrides=overrides)
    message = str(info.value)
    assert "\n" not in message
    return message


# --- keys --------------------------------------------------------------------------------------


def test_box_wall_and_circle_parse_and_round_trip_with_their_own_keys():
    s = _parse(BOX, WALL, POST)
    box, wall, post = s.obstacles
    assert (box.shape, box.size_x_m, box.size_y_m, box.yaw_rad) == ("box", 0.6, 0.2, 0.5)
    assert (wall.shape, wall.x2_m, wall.y2_m, wall.thickness_m) == ("wall", 3.0, -1.0, 0.2)
    assert post.shape == "circle" and post.size_x_m is None and post.x2_m is None
    assert not box.moving and not wall.moving
    d = s.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert [list(o) for o in d["obstacles"]] == [list(SHAPE_KEYS["box"]),
                                                 list(SHAPE_KEYS["wall"]),
                                                 [k for k in SHAPE_KEYS["circle"] if k != "path"]]
    assert d["obstacles"][0] == {"shape": "box", "x_m": 1.5, "y_m": 0.8, "size_x_m": 0.6,
                                 "size_y_m": 0.2, "yaw_rad": 0.5, "height_m": 0.3}
    assert scenario_from_dict(d) == s
    assert s.replace(["obstacles.0.yaw_rad=0.25"]).obstacles[0].yaw_rad == 0.25


def test_a_wall_is_centred_on_its_segment():
    wall = _parse(WALL).obstacles[0]
    assert wall.position_at(5.0) == (1.0, -1.0)
    fp = wall.footprint
    assert (fp.kind, fp.x_m, fp.y_m, fp.half_x_m, fp.half_y_m, fp.yaw_rad) == \
        ("box", 1.0, -1.0, 2.0, 0.1, 0.0)
    cx, cy, hx, hy, yaw = wall_box(0.0, 0.0, 1.0, 1.0, 0.1)
    assert (cx, cy, hx, hy) == pytest.approx((0.5, 0.5, math.sqrt(2) / 2, 0.05))
    assert yaw == pytest.approx(math.pi / 4)


KEYS_BOX = "shape, x_m, y_m, size_x_m, size_y_m, yaw_rad, height_m"
KEYS_WALL = "shape, x_m, y_m, x2_m, y2_m, thickness_m, height_m"


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (BOX + "radius_m = 0.3\n",
         f'f.toml: obstacles[0].radius_m: expected no radius_m for shape "box" (its keys: '
         f'{KEYS_BOX}), got 0.3'),
        (WALL + "path = [[1.0, 2.0]]\n",
         'f.toml: obstacles[0].path: expected no path for shape "wall" (boxes and walls do not '
         f'move; its keys: {KEYS_WALL}), got [[1.0, 2.0]]'),
        (WALL + "speed_mps = 1.0\n",
         'f.toml: obstacles[0].speed_mps: expected no speed_mps for shape "wall" (boxes and '
         f'walls do not move; its keys: {KEYS_WALL}), got 1.0'),
        (POST + "x2_m = 1.0\n",
         'f.toml: obstacles[0].x2_m: expected no x2_m for shape "circle" (its keys: shape, x_m, '
         'y_m, radius_m, height_m, path, speed_mps, path_mode, start_time_s), got 1.0'),
        (BOX.replace("size_y_m = 0.2\n", ""),
         'f.toml: obstacles[0].size_y_m: expected a finite number > 0 and <= 2000 (required for '
         'shape "box"), got nothing'),
        (BOX.replace("size_x_m = 0.6", "size_x_m = 0.0"),
         "f.toml: obstacles[0].size_x_m: expected a finite number > 0 and <= 2000, got 0.0"),
        (WALL.replace("thickness_m = 0.2", "thickness_m = 0"),
         "f.toml: obstacles[0].thickness_m: expected a finite number > 0 and <= 10, got 0"),
        (WALL.replace("x2_m = 3.0", "x2_m = -1.0"),
         "f.toml: obstacles[0].x2_m: expected a wall end other than its first end x_m = -1, "
         "y_m = -1 (a wall of length > 0), got x2_m = -1, y2_m = -1"),
        (WALL.replace("y2_m = -1.0\n", ""),
         'f.toml: obstacles[0].y2_m: expected a finite number >= -1000 and <= 1000 (required '
         'for shape "wall"), got nothing'),
        (BOX.replace('"box"', '"sphere"'),
         "f.toml: obstacles[0].shape: expected one of 'circle', 'box', 'wall', got 'sphere'"),
        (BOX + "size_x = 1\n",
         f"f.toml: obstacles[0].size_x: expected one of the keys {KEYS_BOX}, got unknown key "
         "'size_x' (did you mean 'size_x_m'?)"),
        (BOX.replace("x_m = 1.5\n", "", 1),
         "f.toml: obstacles[0].x_m: expected a finite number >= -1000 and <= 1000 (required), "
         "got nothing"),
    ],
    ids=["radius_on_box", "path_on_wall", "speed_on_wall", "x2_on_circle", "box_size_missing",
         "box_size_zero", "wall_thickness_zero", "wall_length_zero", "wall_end_missing",
         "unknown_shape", "unknown_key", "x_missing"],
)
def test_shape_errors_are_one_line(table, message):
    assert _error(table) == message


def test_start_goal_and_waypoints_must_lie_outside_boxes_and_walls():
    assert _error(_wall(-1.0, 0.05, 3.0, 0.05)) == (
        "f.toml: start: expected a point outside obstacles[0] (a wall from x_m = -1, y_m = 0.05 "
        "to x2_m = 3, y2_m = 0.05, 0.2 m thick), got x_m = 0, y_m = 0, 0.05 m inside it"
    )
    goal_box = BOX.replace("x_m = 1.5\ny_m = 0.8", "x_m = 3.2\ny_m = 0.0")
    assert _error(goal_box).startswith(
        "f.toml: goal: expected a point outside obstacles[0] (a box centred at x_m = 3.2, "
        "y_m = 0, 0.6 by 0.2 m, yaw_rad = 0.5), got x_m = 3, y_m = 0, "
    )
    # (1.5, 0.8) + 0.25 along the box's own x axis is inside only because the box is turned
    wx, wy = 1.5 + 0.25 * math.cos(0.5), 0.8 + 0.25 * math.sin(0.5)
    waypoint = f"[[waypoints]]\nx_m = {wx}\ny_m = {wy}\n"
    assert _error(BOX, waypoint).startswith("f.toml: waypoints[0]: expected a point outside "
                                            "obstacles[0] (a box centred")
    unturned = BOX.replace("yaw_rad = 0.5", "yaw_rad = 0.0")
    wy_out = 0.8 + 0.25 * math.sin(0.5)  # above the unturned box (half height 0.1)
    assert _parse(unturned, f"[[waypoints]]\nx_m = {wx}\ny_m = {wy_out}\n").waypoints


def test_a_shape_override_on_a_file_names_the_override():
    message = _error(POST, overrides=["obstacles.0.shape=box"])
    assert message.startswith('f.toml (overrides: obstacles.0.shape=box): obstacles[0].radius_m: '
                              'expected no radius_m for shape "box"')


def test_replace_to_another_shape_drops_the_old_shapes_keys():
    s = _parse(POST)
    box = s.replace(["obstacles.0.shape=box", "obstacles.0.size_x_m=0.4",
                     "obstacles.0.size_y_m=0.2"]).obstacles[0]
    assert (box.shape, box.x_m, box.y_m, box.size_x_m, box.radius_m) == ("box", 1.5, -0.5, 0.4, 0)
    wall = s.replace(["obstacles.0.shape=wall", "obstacles.0.x2_m=2.5",
                      "obstacles.0.y2_m=-0.5"]).obstacles[0]
    assert wall.footprint.x_m == pytest.approx(2.0)
    with pytest.raises(ScenarioError, match=r"obstacles\[0\]\.size_x_m: .*required for shape"):
        s.replace(["obstacles.0.shape=box"])
    again = box_scenario = s.replace(["obstacles.0.shape=box", "obstacles.0.size_x_m=0.4",
                                      "obstacles.0.size_y_m=0.2"])
    assert again.replace(["obstacles.0.shape=circle"]).obstacles[0] == Obstacle(1.5, -0.5)
    assert box_scenario.replace(["obstacles.0.shape=box"]) == box_scenario


# --- footprint and world ----------------------------------------------------------------------


def test_footprint_outline_and_distance():
    fp = footprint(SimpleNamespace(shape="box", x_m=1.0, y_m=2.0, size_x_m=2.0, size_y_m=1.0,
                                   yaw_rad=math.pi / 2))
    assert fp.radius_m == pytest.approx(math.hypot(1.0, 0.5))
    corners = np.array(fp.corners())
    assert corners[:, 0].min() == pytest.approx(0.5) and corners[:, 1].max() == pytest.approx(3)
    grown = np.array(fp.outline(0.2, 6))
    assert np.allclose(grown[0], grown[-1])
    box = fp.map_obstacle()
    assert [box.distance_m(*p) for p in grown] == pytest.approx([0.2] * len(grown))
    assert box.distance_m(1.0, 2.0) == pytest.approx(-0.5)
    circle = footprint(SimpleNamespace(x_m=0.0, y_m=0.0, radius_m=0.0))  # no shape: a circle
    assert circle.kind == "circle" and circle.radius_m == pytest.approx(0.01)


def _geom_pose(world, index):
    data = mujoco.MjData(world.model)
    mujoco.mj_forward(world.model, data)
    g = world.obstacle_geoms[index]
    xmat = data.geom_xmat[g].reshape(3, 3)
    return data.geom_xpos[g].copy(), math.atan2(xmat[1, 0], xmat[0, 0]), xmat


def test_a_turned_box_compiles_to_a_box_geom_of_its_half_sizes_and_yaw():
    s = _parse(BOX, WALL, POST)
    world = build_world(s.robot, s.obstacles)
    m = world.model
    g = world.obstacle_geoms[0]
    assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    assert m.geom_size[g] == pytest.approx([0.3, 0.1, 0.15])
    assert m.geom_contype[g] and m.geom_conaffinity[g]
    post = world.obstacle_geoms[2]
    assert m.geom_rgba[g] == pytest.approx(m.geom_rgba[post])
    assert m.geom_friction[g] == pytest.approx(m.geom_friction[post])
    pos, yaw, xmat = _geom_pose(world, 0)
    assert pos == pytest.approx([1.5, 0.8, 0.15])
    assert yaw == pytest.approx(0.5)
    assert xmat[2] == pytest.approx([0.0, 0.0, 1.0])  # turned about z only
    # the wall: a box along its segment, centred at the midpoint
    w = world.obstacle_geoms[1]
    assert m.geom_type[w] == mujoco.mjtGeom.mjGEOM_BOX
    assert m.geom_size[w] == pytest.approx([2.0, 0.1, 0.25])
    pos, yaw, _ = _geom_pose(world, 1)
    assert pos == pytest.approx([1.0, -1.0, 0.25]) and yaw == pytest.approx(0.0)
    assert world.obstacle_kind.dtype == np.int32
    assert world.obstacle_kind.tolist() == [OBSTACLE_BOX, OBSTACLE_BOX, OBSTACLE_CIRCLE]
    assert world.obstacle_xy == pytest.approx(np.array([[1.5, 0.8], [1.0, -1.0], [1.5, -0.5]]))
    assert world.obstacle_half_m == pytest.approx(np.array([[0.3, 0.1], [2.0, 0.1],
                                                            [0.1, 0.1]]))
    assert world.obstacle_yaw_rad == pytest.approx([0.5, 0.0, 0.0])
    assert world.obstacle_radius_m == pytest.approx([math.hypot(0.3, 0.1), math.hypot(2, 0.1),
                                                     0.1])
    assert mujoco.MjModel.from_xml_string(world.to_xml()).ngeom == m.ngeom


def test_a_diagonal_wall_is_turned_by_its_segments_angle():
    wall = SimpleNamespace(shape="wall", x_m=0.0, y_m=0.0, x2_m=-1.0, y2_m=1.0, thickness_m=0.1,
                           radius_m=0.0, height_m=0.3)
    world = build_world("ddmr_xl430", [wall])
    pos, yaw, _ = _geom_pose(world, 0)
    assert pos[:2] == pytest.approx([-0.5, 0.5])
    assert yaw == pytest.approx(3 * math.pi / 4)
    assert world.model.geom_size[world.obstacle_geoms[0]][:2] == pytest.approx(
        [math.sqrt(2) / 2, 0.05])


def test_the_world_cache_keys_on_box_geometry():
    cache = WorldCache()
    base = dict(shape="box", x_m=1.0, y_m=0.0, size_x_m=0.4, size_y_m=0.2, yaw_rad=0.0,
                radius_m=0.0, height_m=0.3)
    a = cache.get("ddmr_xl430", [SimpleNamespace(**base)], (2.0, 0.0), 0.1)
    assert cache.get("ddmr_xl430", [SimpleNamespace(**base)], (2.0, 0.0), 0.1) is a
    for change in ({"yaw_rad": 0.1}, {"size_x_m": 0.5}, {"size_y_m": 0.3}, {"height_m": 0.4}):
        other = cache.get("ddmr_xl430", [SimpleNamespace(**{**base, **change})], (2.0, 0.0), 0.1)
        assert other is not a, change


# --- the a-priori map and the start ----------------------------------------------------------


def test_map_obstacles_gives_circles_their_scenario_radii_and_boxes_their_shape():
    s = _parse(BOX, WALL, POST, "[[obstacles]]\nx_m = 2.0\ny_m = 0.5\n"
               "path = [[2.0, 1.0]]\nspeed_mps = 0.1\n")
    world = build_world(s.robot, s.obstacles)
    radii = [o.radius_m for o in s.obstacles]
    box, wall, post, walker = map_obstacles(world, radii)
    assert box == MapObstacle(1.5, 0.8, 0.0, index=0, shape="box", half_x_m=0.3, half_y_m=0.1,
                              yaw_rad=0.5)
    assert (wall.shape, wall.x_m, wall.half_x_m, wall.half_y_m, wall.index) == \
        ("box", 1.0, 2.0, 0.1, 1)
    assert post == MapObstacle(1.5, -0.5, 0.1, index=2)
    assert walker.moving and walker.radius_m == 0.0 and (walker.x_m, walker.y_m) == (2.0, 0.5)
    assert map_obstacles(world)[3].radius_m == pytest.approx(0.01)  # None: as built
    assert box.distance_m(1.5, 0.8 + 0.1 / math.cos(0.5) + 0.2) > 0


def _start_world(s):
    return build_world(s.robot, s.obstacles)


def test_check_start_measures_the_footprint_against_a_box():
    far = _parse(BOX.replace("x_m = 1.5\ny_m = 0.8", "x_m = 0.0\ny_m = 0.3"))
    world = _start_world(far)
    r = world.handles.footprint_radius_m
    # the box's lower face is 0.3 - 0.1 = 0.2 m from the start when unturned
    clear = far.replace(["obstacles.0.yaw_rad=0"])
    check_start(clear, _start_world(clear))
    touching = far.replace(["obstacles.0.yaw_rad=0", f"obstacles.0.y_m={0.1 + r - 0.02}"])
    with pytest.raises(ScenarioError, match=r"start: expected a start whose robot footprint "
                                            r"\(radius 0\.103 m\) clears obstacles\[0\], got an "
                                            r"overlap of 0\.020 m"):
        check_start(touching, _start_world(touching))
    # its bounding circle (radius 0.32) would overlap; the box itself does not
    assert 0.2 - r > 0 and 0.3 - world.obstacle_radius_m[0] - r < 0
    check_start(clear, _start_world(clear))


def test_check_start_reads_the_scenarios_shapes_from_a_stand_in_world():
    wall = _parse(_wall(-1.0, -0.15, 3.0, -0.15))
    world = _start_world(wall)
    stand_in = SimpleNamespace(handles=world.handles,
                               obstacle_xy=np.array([[o.x_m, o.y_m] for o in wall.obstacles]),
                               obstacle_radius_m=np.array([0.01]))
    with pytest.raises(ScenarioError, match="clears obstacles"):
        check_start(wall, world)
    with pytest.raises(ScenarioError, match="clears obstacles"):
        check_start(wall, stand_in)
