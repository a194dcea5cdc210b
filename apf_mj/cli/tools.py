"""``apf-mj view`` (the loop live in MuJoCo's viewer, :mod:`apf_mj.tools.viewer`, or streamed to
Foxglove with ``--foxglove``, :mod:`apf_mj.tools.foxglove_live`) and ``apf-mj bench`` (the
loop's cost against raw stepping, :mod:`apf_mj.tools.loop_cost`): their parsers and commands."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence

from apf_mj.cli.options import (
    add_controller_option,
    add_strict_option,
    check_warnings,
    port_arg,
    positive_int_arg,
    seed_arg,
    warn,
    worded,
)
from apf_mj.errors import UsageError

__all__ = ["add_bench_parser", "add_view_parser", "bench_command", "cmd_bench", "cmd_view",
           "view_command"]


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= 100):
        raise argparse.ArgumentTypeError(f"expected a number in (0, 100], got {text!r}")
    return value



def add_view_parser(sub) -> None:
    """Add ``apf-mj view`` to the ``apf-mj`` sub-parsers."""
    p = sub.add_parser(
        "view",
        help="run a scenario live in the MuJoCo viewer (or stream it to Foxglove), with keys "
        "(or parameters) to tune the gains",
        description="Run a scenario's closed loop in real time in MuJoCo's viewer. Keys: "
        "Up/Down raise/lower the selected gain, Left/Right select it, Space pauses, "
        "Backspace or R restarts, T toggles the trails. With --foxglove: no window; the run "
        "is streamed to the Foxglove app (Open connection, Foxglove WebSocket) with the "
        "topics of run.mcap, and the controller's gains are parameters of its Parameters "
        "panel.",
    )
    p.add_argument("scenario", help="scenario file (TOML) or shipped name (apf-mj scenarios)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario key (dotted), repeatable")
    p.add_argument("--seed", type=seed_arg, default=None, help="noise seed (overrides the file)")
    p.add_argument("--speed", type=_speed, default=1.0,
                   help="simulated seconds per wall-clock second (default 1: real time)")
    add_controller_option(p)
    add_strict_option(p)
    live = p.add_argument_group("streaming to Foxglove")
    live.add_argument("--foxglove", action="store_true",
                      help="no window: serve the run live to the Foxglove app over WebSocket "
                      "(foxglove-sdk), restarted after each end")
    live.add_argument("--port", type=port_arg, default=8766,
                      help="with --foxglove: the port to serve on (0: any free one)")
    live.add_argument("--host", default="127.0.0.1",
                      help="with --foxglove: the address to serve on (another than 127.0.0.1 "
                      "exposes the server to the network)")
    live.add_argument("--once", action="store_true",
                      help="with --foxglove: end after one run (exit status as apf-mj run's)")


def add_bench_parser(sub) -> None:
    """Add ``apf-mj bench`` to the ``apf-mj`` sub-parsers."""
    bench = sub.add_parser("bench", help="closed loop against raw mj_step, side by side")
    bench.add_argument("--scenario", default=None,
                       help="scenario file or shipped name (default: paper_b_env4)")
    bench.add_argument("--repeats", type=positive_int_arg, default=5,
                       help="timed runs of each, interleaved (medians are reported)")
    bench.add_argument("--json", default=None, help="also write the figures to this file")
    bench.add_argument("--no-lidar", dest="lidar", action="store_false",
                       help="leave out the row with the lidar on")
    bench.add_argument("--posts", type=int, default=360,
                       help="also the same world in a forest of this many posts in all "
                       "(0: not)")
    bench.add_argument("--controller", dest="controllers", action="append", default=[],
                       metavar="NAME|MODULE:CLASS",
                       help="also bench this controller on the same world (repeatable)")


def view_command(scenario_path: str, overrides: list[str], seed: int | None = None,
                 speed: float = 1.0, controller: str | None = None,
                 warn: Callable[[str], None] = lambda line: None, strict: bool = False,
                 ignore_late_signals: bool = True, foxglove: bool = False,
                 port: int = 8766, host: str = "127.0.0.1", once: bool = False,
                 echo: Callable[[str], None] = lambda line: None) -> int:
    """``apf-mj view``: validate, check for a display, open the viewer and run until closed
    (:func:`apf_mj.tools.viewer.live_view`, whose ``ignore_late_signals`` this passes on).

    Returns 0 when the window was closed, 130 after Ctrl-C (SIGINT) or SIGTERM; either way only
    once the viewer's render thread has closed its window. With ``foxglove``: no window, the
    runs streamed on ``host``:``port`` until Ctrl-C or SIGTERM (130; the port freed), or with
    ``once`` until the end of the first run (0 passed, 1 not); where to connect to ``echo``.
    """
    from apf_mj.experiments.runner import unit_warnings
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.sim.scene import WorldCache
    from apf_mj.sim.start import check_start
    from apf_mj.tools import viewer

    sets = list(overrides)
    if seed is not None:
        sets.append(f"seed={seed}")
    scenario = load_scenario(scenario_path, sets, controller=controller)
    for note in scenario.notes:
        warn(worded(note))
    if foxglove:
        return _stream_command(scenario, speed, port, host, once, warn, strict, echo)
    problem = viewer.why_no_window()
    if problem is not None:
        raise UsageError(
            f"apf-mj view: needs a display ({problem}); use apf-mj run --video for headless runs"
        )
    world = WorldCache().get(
        scenario.robot_model,
        scenario.obstacles,
        (scenario.goal.x_m, scenario.goal.y_m),
        scenario.goal.tolerance_m,
    )
    check_start(scenario, world)
    check_warnings(unit_warnings(scenario, world.handles), strict, warn)
    try:
        outcome = viewer.live_view(scenario, world, speed,
                                   warn=lambda line: warn(f"apf-mj view: {line}"),
                                   ignore_late_signals=ignore_late_signals)
    except UsageError as err:
        raise UsageError(f"apf-mj view: {err}") from None
    return 130 if outcome == "interrupted" else 0


def _stream_command(scenario, speed: float, port: int, host: str, once: bool,
                    warn: Callable[[str], None], strict: bool,
                    echo: Callable[[str], None]) -> int:
    """``apf-mj view --foxglove``: the runs streamed to Foxglove (see :func:`view_command`)."""
    from apf_mj.experiments.runner import unit_warnings
    from apf_mj.sim.start import check_start
    from apf_mj.tools.foxglove_live import LOOPBACK_HOSTS, FoxgloveLive
    from apf_mj.tools.viewer_shutdown import StopRequest, signals_as_stop

    stop = StopRequest()
    live = FoxgloveLive(scenario, host=host, port=port, speed=speed, once=once, stop=stop)
    check_start(scenario, live.world)
    check_warnings(unit_warnings(scenario, live.world.handles), strict, warn)
    if host not in LOOPBACK_HOSTS:
        warn(f"apf-mj view: --host {host} serves the stream, and its parameters, to the "
             "network: anyone who reaches the port can change the gains")
    # until the server is stopped, SIGINT and SIGTERM only set the flag the loop checks
    with signals_as_stop(stop):
        try:
            live.start()
        except UsageError as err:
            raise UsageError(f"apf-mj view: {worded(err)}") from None
        try:
            echo(f"apf-mj view: streaming {scenario.name} on {live.url}: in Foxglove, Open "
                 f"connection > Foxglove WebSocket > {live.url}; the run starts when a client "
                 "subscribes (Ctrl-C ends)")
            outcome = live.run()
        finally:
            live.close()
    if outcome == "interrupted" or stop.requested:
        return 130
    return 0 if outcome == "passed" else 1


def cmd_view(args: argparse.Namespace) -> int:
    """``apf-mj view`` from its parsed arguments."""
    return view_command(args.scenario, args.overrides, args.seed, args.speed,
                        args.controller, warn=warn, strict=args.strict,
                        foxglove=args.foxglove, port=args.port, host=args.host,
                        once=args.once, echo=lambda line: print(line, flush=True))


def bench_command(
    scenario_path: str | None, repeats: int, json_path: str | None,
    echo: Callable[[str], None], controllers: Sequence[str] = (), lidar: bool = True,
    posts: int = 360,
) -> int:
    """``apf-mj bench``: the scenario's own controller; with ``lidar`` the same with the lidar
    on (360 beams at 5 Hz); with ``posts`` the same world in a forest of that many posts in all;
    and each of ``controllers`` (registered names or ``module:Class``) on the first world.
    Figures to ``echo`` (and JSON); exit status."""
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.io import write_json_atomic
    from apf_mj.tools.loop_cost import bench_loop, default_scenario, forest, lidar_share

    path = scenario_path or default_scenario()
    base = load_scenario(path)
    lidar_already_on = base.sensors.lidar.enabled
    scenarios, labels = [base], [base.controller.kind]
    if lidar and not lidar_already_on:
        scenarios.append(base.replace(["sensors.lidar.enabled=true"]))
        labels.append(f"{base.controller.kind}, lidar on")
    add_posts = posts > len(base.obstacles)
    if add_posts:
        scenarios.append(forest(base, posts))
        labels.append(f"{base.controller.kind}, {posts} posts")
    for c in controllers:
        scenarios.append(load_scenario(path, controller=c))
        labels.append(c)
    figures = bench_loop(scenarios, repeats, labels)
    first = figures[0]
    echo(f"{first['scenario']}: {first['sim_time_s']:.1f} s simulated, {first['physics_steps']} "
         f"steps of {first['physics_dt_s'] * 1e3:g} ms, {first['repeats']} repeats (medians), "
         f"loop {'compiled' if first['compiled'] else 'interpreted (extension not built)'}")
    echo(f"  {'controller':<40} {'raw ms':>8} {'loop ms':>8} {'loop/raw':>9} {'us/tick':>8} "
         f"{'rtf':>6}")
    for f in figures:
        note = "" if f["failure"] is None else f"  ({f['failure']['code']})"
        echo(f"  {f['label']:<40} {f['raw_wall_s_median'] * 1e3:8.1f} "
             f"{f['loop_wall_s_median'] * 1e3:8.1f} {f['loop_over_raw']:9.3f} "
             f"{f['overhead_us_per_tick']:8.1f} {f['loop_real_time_factor']:6.0f}{note}")
    extra = first["python_driver_us_per_tick"]
    if extra is not None and extra > 0:
        echo(f"  Simulation.step called from Python costs {extra:.2f} us a tick more than the "
             "compiled driver")
    elif extra is not None:
        echo("  Simulation.step called from Python: no cost over the compiled driver to "
             f"report ({extra:.2f} us a tick: timing noise; more --repeats may tell)")
    result: dict = {"rows": figures}
    by_label = {f["label"]: f for f in figures}
    if lidar:
        if lidar_already_on:
            share, why = None, "the scenario's lidar is already on (sensors.lidar.enabled), " \
                "so there is no run without it"
        else:
            share, why = lidar_share(first, by_label[labels[1]])
        result["lidar_share_of_loop"] = share
        if share is None:
            result["lidar_share_why"] = why
            echo(f"  the lidar's cost: not computed: {why}")
        else:
            on = by_label[labels[1]]
            echo(f"  the lidar costs {100 * share:.1f} % of the loop's time "
                 f"({on['ticks']} ticks, a scan every {round(0.2 / first['ctrl_dt_s'])} ticks)")
    if posts and not add_posts:
        why = f"the scenario already has {len(base.obstacles)} obstacles (--posts {posts})"
        result["posts_real_time_ratio"] = None
        result["posts_why"] = why
        echo(f"  the cost of {posts} posts: not computed: {why}")
    elif posts:
        woods = by_label[f"{base.controller.kind}, {posts} posts"]
        ratio = woods["loop_real_time_factor"] / first["loop_real_time_factor"]
        result["posts_real_time_ratio"] = ratio
        echo(f"  with {posts} posts the loop runs at {ratio:.2f} of its real-time factor with "
             f"the scenario's {len(base.obstacles)} obstacles")
    if json_path:
        write_json_atomic(json_path, result)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    """``apf-mj bench`` from its parsed arguments."""
    return bench_command(args.scenario, args.repeats, args.json, echo=print,
                         controllers=args.controllers, lidar=args.lidar, posts=args.posts)
