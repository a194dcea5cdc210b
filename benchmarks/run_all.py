"""The benchmark suite, side by side in one run: ``.venv/bin/python benchmarks/run_all.py``.

(a) raw ``mj_step`` of each scenario's compiled world over the run's physics steps (replaying the
closed loop's wheel commands: one call per control tick from Python, and all of them from C),
(b) the closed loop without artefacts and with the MCAP log written (compiled where it can be,
and the interpreted loop for comparison), (c) a sweep's runs per second with 1 and with N
workers (in a fresh process), (d) video frames per second
against a bare ``mujoco.Renderer`` loop at the same size. Prints medians and ratios;
``--json FILE`` keeps them. Timings on a shared machine are noisy: read the ratios.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from apf_mj.bench import bench_loop  # noqa: E402
from apf_mj.io import json_ready  # noqa: E402
from apf_mj.outputs.mcap_log import write_mcap  # noqa: E402
from apf_mj.outputs.record import record_from_run  # noqa: E402
from apf_mj.runner import run_scenario  # noqa: E402
from apf_mj.scenario import load_scenario  # noqa: E402
from apf_mj.scene import WorldCache  # noqa: E402


def loop_and_mcap(path: Path, repeats: int) -> dict:
    scenario = load_scenario(path)
    figures = bench_loop(scenario, repeats)
    cache = WorldCache()
    with_mcap: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            start = time.perf_counter()
            result = run_scenario(scenario, cache)
            write_mcap(Path(tmp) / "run.mcap", record_from_run(result))
            with_mcap.append(time.perf_counter() - start)
    figures["loop_with_mcap_wall_s_median"] = statistics.median(with_mcap)
    figures["loop_with_mcap_over_raw"] = (
        figures["loop_with_mcap_wall_s_median"] / figures["raw_wall_s_median"]
    )
    if figures["compiled"]:
        figures["loop_with_mcap_over_raw_c"] = (
            figures["loop_with_mcap_wall_s_median"] / figures["raw_c_wall_s_median"]
        )
    return figures


def video_against_bare(width: int, height: int, frames: int, repeats: int) -> dict:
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
        # encoding): what the software rasteriser costs for this picture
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
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(max(1, repeats)):  # interleaved: the machine's load drifts
            bare_fps.append(bare())
            video_fps.append(video(Path(tmp)))
    renderer.close()
    bare_med, video_med = statistics.median(bare_fps), statistics.median(video_fps)
    return {"width": width, "height": height, "frames": len(rows), "bare_fps": bare_med,
            "video_fps": video_med, "video_over_bare": video_med / bare_med}


def measure_sweeps() -> dict:
    """(c): sweep scaling with the workers (prints it)."""
    import os

    import bench_sweep

    report: dict = {}
    print("\n(c) sweep throughput: 64 whole runs of paper B env 1 (each ends at its goal, "
          "about 47 s simulated), local workers, one run at a time")
    full = load_scenario(ROOT / "scenarios" / "paper_b_env1.toml")
    base = load_scenario(ROOT / "scenarios" / "paper_b_env1.toml", ["duration_s=20"])
    grid = {"controller.k_att": [0.5, 1.0, 1.5, 2.0]}
    n = os.cpu_count() or 1
    bench_sweep.measure(base, None, [0], 1, "local")  # warm-up: imports, first compilation
    # runs take about 0.13 s each: 64 of them, so that a worker's start and its first, cold
    # run weigh little
    one = bench_sweep.measure(full, grid, range(16), 1, "local")
    many = bench_sweep.measure(full, grid, range(16), n, "local")
    report["sweep"] = {"one_worker": one, "n_workers": many, "n": n,
                       "speedup": many["runs_per_s"] / one["runs_per_s"]}
    print(f"1 worker {one['runs_per_s']:.2f} runs/s, {n} workers {many['runs_per_s']:.2f} "
          f"runs/s: x{report['sweep']['speedup']:.2f} (target >= {0.9 * n:.1f}); world "
          f"compiled once per worker: {many['compiled_once_per_worker']}")
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", default=None)
    parser.add_argument("--skip-video", action="store_true")
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--sweep-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.sweep_only:  # (c) alone, in the fresh process main() starts for it
        sweeps = measure_sweeps()
        if args.json:
            Path(args.json).write_text(json.dumps(json_ready(sweeps), indent=2) + "\n")
        return
    report: dict = {"scenarios": []}
    from apf_mj import compiled

    print("(a, b) closed loop against raw mj_step, medians of", args.repeats, "repeats")
    print(f"  the loop is {'compiled' if compiled.available() else 'interpreted'}"
          f"{'' if compiled.available() else ': ' + str(compiled.status())}; raw is mj_step "
          "from Python (one call per tick) and, where compiled, from C; 'interp.' is the "
          "interpreted loop")
    print(f"{'scenario':26s} {'sim s':>6s} {'raw rtf':>8s} {'loop rtf':>9s} {'loop/raw':>9s} "
          f"{'+mcap/raw':>10s} {'loop/rawC':>10s} {'+mcap/rawC':>11s} {'interp. rtf':>12s}")
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        f = loop_and_mcap(path, args.repeats)
        report["scenarios"].append(f)
        in_c = f["compiled"]
        print(f"{f['scenario']:26s} {f['sim_time_s']:6.1f} {f['raw_real_time_factor']:8.0f} "
              f"{f['loop_real_time_factor']:9.0f} {f['loop_over_raw']:9.2f} "
              f"{f['loop_with_mcap_over_raw']:10.2f} "
              + (f"{f['loop_over_raw_c']:10.2f} {f['loop_with_mcap_over_raw_c']:11.2f} "
                 f"{f['interpreted_real_time_factor']:12.0f}" if in_c else ""))
    if not args.skip_sweep and (ROOT / "benchmarks" / "bench_sweep.py").is_file():
        # in a fresh process, as `apf-mj sweep` runs: workers forked from this one, which holds
        # everything measured above, run measurably slower side by side
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "sweeps.json"
            subprocess.run([sys.executable, __file__, "--sweep-only", "--json", str(out)],
                           check=True)
            report.update(json.loads(out.read_text()))
    if not args.skip_video:
        print("\n(d) video pipeline against a bare mujoco.Renderer loop")
        report["video"] = [video_against_bare(640, 360, 200, args.repeats)]
        for v in report["video"]:
            print(f"{v['width']}x{v['height']}: bare {v['bare_fps']:.2f} fps, video "
                  f"{v['video_fps']:.2f} fps, ratio {v['video_over_bare']:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(json_ready(report), indent=2) + "\n")


if __name__ == "__main__":
    main()
