"""The benchmark suite, side by side in one run: ``.venv/bin/python benchmarks/run_all.py``.

    .venv/bin/python benchmarks/run_all.py [--repeats 3] [--duration-s S] [--sweep-runs 64]
        [--workers N] [--video-size 640x360] [--video-frames 200] [--skip-sweep]
        [--skip-video] [--json FILE]

For every shipped scenario (``scenarios/paper_*.toml``): (a) raw ``mj_step`` of its compiled
world over the run's physics steps (replaying the closed loop's wheel commands, one call per
control tick), (b) the closed loop without artefacts (:func:`apf_mj.tools.loop_cost.bench_loop`,
every scenario and raw stepping measured interleaved) and the whole run with its MCAP log written;
then (c) a sweep's runs per second with 1 and with N workers (in a fresh process) and (d) video
frames per second against a bare ``mujoco.Renderer`` loop at the same size. Prints medians and
ratios; ``--json FILE`` keeps them. Timings on a shared machine are noisy: read the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from apf_mj.experiments.runner import run_scenario  # noqa: E402
from apf_mj.experiments.scenario import load_scenario  # noqa: E402
from apf_mj.io import write_json_atomic  # noqa: E402
from apf_mj.outputs.mcap_log import write_mcap  # noqa: E402
from apf_mj.outputs.record import record_from_run  # noqa: E402
from apf_mj.outputs.video import parse_video_size  # noqa: E402
from apf_mj.sim import driver as loop  # noqa: E402
from apf_mj.sim.scene import WorldCache  # noqa: E402
from apf_mj.tools.loop_cost import bench_loop  # noqa: E402


def shipped_scenarios() -> list[Path]:
    """The scenarios the suite measures: ``scenarios/paper_*.toml``."""
    return sorted((ROOT / "scenarios").glob("paper_*.toml"))


def loop_and_mcap(paths: list[Path], repeats: int, duration_s: float | None = None) -> list[dict]:
    """(a, b): :func:`apf_mj.tools.loop_cost.bench_loop`'s figures for each scenario, plus the
    whole run
    (:func:`apf_mj.experiments.runner.run_scenario`) with its MCAP log written, against the same raw
    stepping. ``duration_s`` shortens every scenario (default: their own)."""
    overrides = [f"duration_s={duration_s}"] if duration_s is not None else []
    scenarios = [load_scenario(p, overrides) for p in paths]
    figures = bench_loop(scenarios, repeats)
    cache = WorldCache()
    for s in scenarios:  # compile outside the timings, as bench_loop does
        cache.get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
    with_mcap: list[list[float]] = [[] for _ in scenarios]
    writes: list[list[float]] = [[] for _ in scenarios]
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "run.mcap"
        for _ in range(max(1, repeats)):  # interleaved: the machine's load drifts
            for k, s in enumerate(scenarios):
                start = time.perf_counter()
                result = run_scenario(s, cache)
                middle = time.perf_counter()
                write_mcap(target, record_from_run(result))
                end = time.perf_counter()
                with_mcap[k].append(end - start)
                writes[k].append(end - middle)
    for f, runs, mcap in zip(figures, with_mcap, writes, strict=True):
        med = statistics.median(runs)
        f["loop_with_mcap_wall_s_median"] = med
        f["mcap_write_s_median"] = statistics.median(mcap)
        f["loop_with_mcap_over_raw"] = med / f["raw_wall_s_median"]
        f["loop_with_mcap_real_time_factor"] = f["sim_time_s"] / med
    return figures


def print_loop_table(figures: list[dict]) -> None:
    """(a, b) as a table."""
    print(f"{'scenario':26s} {'sim s':>6s} {'raw rtf':>8s} {'loop rtf':>9s} {'+mcap rtf':>10s} "
          f"{'loop/raw':>9s} {'+mcap/raw':>10s} {'us/tick':>8s} {'mcap ms':>8s}")
    for f in figures:
        note = "" if f["failure"] is None else f"  ({f['failure']['code']})"
        print(f"{f['scenario']:26s} {f['sim_time_s']:6.1f} {f['raw_real_time_factor']:8.0f} "
              f"{f['loop_real_time_factor']:9.0f} {f['loop_with_mcap_real_time_factor']:10.0f} "
              f"{f['loop_over_raw']:9.2f} {f['loop_with_mcap_over_raw']:10.2f} "
              f"{f['overhead_us_per_tick']:8.1f} {f['mcap_write_s_median'] * 1e3:8.1f}{note}")
    print(f"{'median':26s} {'':6s} {'':8s} {'':9s} {'':10s} "
          f"{statistics.median(f['loop_over_raw'] for f in figures):9.2f} "
          f"{statistics.median(f['loop_with_mcap_over_raw'] for f in figures):10.2f}")


def video_against_bare(width: int, height: int, frames: int, repeats: int) -> dict:
    """(d): the video pipeline's frames per second against a bare renderer's, same frames."""
    import mujoco

    from apf_mj.outputs.video import FrameRenderer, render_video

    fps = 20.0
    scenario = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml",
                             [f"duration_s={frames / fps:.3f}"])
    result = run_scenario(scenario)
    record = record_from_run(result)
    model = result.world.model
    data = mujoco.MjData(model)
    qpos = result.trace.qpos
    with FrameRenderer(record, width=width, height=height, trails=False, text=False) as probe:
        rows = probe.frame_rows(fps)
        camera = probe.camera(0)
    renderer = mujoco.Renderer(model, height, width)

    def bare() -> float:
        # the same frames from the video's camera, without the pipeline (overlays, text,
        # encoding): what the rasteriser costs for this picture
        start = time.perf_counter()
        for i in rows.tolist():
            data.qpos[:] = qpos[i]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_camlight(model, data)
            renderer.update_scene(data, camera)
            renderer.render()
        return len(rows) / (time.perf_counter() - start)

    def video(tmp: Path) -> float:
        start = time.perf_counter()
        info = render_video(tmp / "v.mp4", record, width=width, height=height, fps=fps)
        return info["frames"] / (time.perf_counter() - start)

    bare_fps: list[float] = []
    video_fps: list[float] = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(max(1, repeats)):  # interleaved: the machine's load drifts
                bare_fps.append(bare())
                video_fps.append(video(Path(tmp)))
    finally:
        renderer.close()
    bare_med, video_med = statistics.median(bare_fps), statistics.median(video_fps)
    return {"width": width, "height": height, "frames": len(rows), "bare_fps": bare_med,
            "video_fps": video_med, "video_over_bare": video_med / bare_med}


def measure_sweeps(runs: int = 64, workers: int | None = None,
                   duration_s: float | None = None) -> dict:
    """(c): sweep scaling with the workers (prints it): ``runs`` whole runs of paper B env 1
    (or ``duration_s`` of each) on 1 worker and on ``workers`` (default: every CPU)."""
    import bench_sweep

    n = workers or os.cpu_count() or 1
    grid, seeds = bench_sweep.plan(runs)
    overrides = [f"duration_s={duration_s}"] if duration_s is not None else []
    full = load_scenario(bench_sweep.SCENARIO, overrides)
    warm = load_scenario(bench_sweep.SCENARIO, ["duration_s=1"])
    length = "whole runs (each ends at its goal, about 47 s simulated)" if duration_s is None \
        else f"runs of {duration_s:g} s"
    print(f"\n(c) sweep throughput: {runs} {length} of paper B env 1, local workers, one run "
          "at a time")
    bench_sweep.measure(warm, None, [0], 1, "local")  # warm-up: imports, first compilation
    # whole runs take about 0.1 s each: 64 of them by default, so that a worker's start and its
    # first, cold run weigh little
    one = bench_sweep.measure(full, grid, seeds, 1, "local")
    many = bench_sweep.measure(full, grid, seeds, n, "local")
    speedup = many["runs_per_s"] / one["runs_per_s"]
    report = {"sweep": {"one_worker": one, "n_workers": many, "n": n, "speedup": speedup,
                        "speedup_target": 0.9 * n}}
    for label, f in (("1 worker", one), (f"{n} workers", many)):
        print(f"  {label:10s} {f['runs_per_s']:7.2f} runs/s ({f['wall_s']:.2f} s, workers busy "
              f"{100 * f['worker_busy_fraction']:.0f} %, world compiled once per worker: "
              f"{'yes' if f['compiled_once_per_worker'] else 'no'})")
    print(f"  speed-up x{speedup:.2f} (target >= {0.9 * n:.1f})")
    return report


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration-s", type=float, default=None,
                        help="shorten every scenario and sweep run to this (default: their own)")
    parser.add_argument("--sweep-runs", type=int, default=64)
    parser.add_argument("--workers", type=int, default=None, help="default: every CPU")
    parser.add_argument("--video-size", default="640x360")
    parser.add_argument("--video-frames", type=int, default=200)
    parser.add_argument("--json", default=None)
    parser.add_argument("--skip-video", action="store_true")
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--sweep-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.sweep_runs < 1 or args.video_frames < 1 \
            or (args.workers is not None and args.workers < 1):
        parser.error("--repeats, --sweep-runs, --video-frames and --workers: expected >= 1")
    width, height = parse_video_size(args.video_size)
    if args.sweep_only:  # (c) alone, in the fresh process main() starts for it
        sweeps = measure_sweeps(args.sweep_runs, args.workers, args.duration_s)
        if args.json:
            write_json_atomic(args.json, sweeps)
        return
    report: dict = {"compiled": loop.COMPILED}
    print(f"(a, b) closed loop against raw mj_step, medians of {args.repeats} "
          f"repeat{'s' if args.repeats > 1 else ''}; the loop "
          f"is {'compiled' if loop.COMPILED else 'interpreted (extension not built)'}; raw is "
          "mj_step from Python (one call per tick); +mcap is the whole run with its MCAP log")
    report["scenarios"] = loop_and_mcap(shipped_scenarios(), args.repeats, args.duration_s)
    print_loop_table(report["scenarios"])
    if not args.skip_sweep:
        # in a fresh process, as `apf-mj sweep` runs: workers forked from this one, which holds
        # everything measured above, run measurably slower side by side
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "sweeps.json"
            command = [sys.executable, __file__, "--sweep-only", "--json", str(out),
                       "--sweep-runs", str(args.sweep_runs)]
            if args.workers is not None:
                command += ["--workers", str(args.workers)]
            if args.duration_s is not None:
                command += ["--duration-s", str(args.duration_s)]
            sys.stdout.flush()
            subprocess.run(command, check=True)
            report.update(json.loads(out.read_text()))
    if not args.skip_video:
        print("\n(d) video pipeline against a bare mujoco.Renderer loop")
        report["video"] = [video_against_bare(width, height, args.video_frames, args.repeats)]
        for v in report["video"]:
            print(f"{v['width']}x{v['height']}, {v['frames']} frames: bare {v['bare_fps']:.2f} "
                  f"fps, video {v['video_fps']:.2f} fps, ratio {v['video_over_bare']:.2f}")
    if args.json:
        write_json_atomic(args.json, report)


if __name__ == "__main__":
    main()
