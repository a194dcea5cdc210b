"""A studio run's files, written in the worker when a run is opened: :func:`write_run_files`.

The folder gets what ``apf-mj run`` leaves (``summary.json``, ``model.xml``, ``run.mcap``,
``plots.png`` and, on request, ``video.mp4``) and ``series.json``, the run's time series for
its page (:func:`apf_mj.studio.fan.run_series`). The run is the same as the fan's run of that
seed: the loop is deterministic for a fixed seed.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from apf_mj.studio.fan import fan_paths, run_series

__all__ = ["FILES_ROUTE", "SERIES_FILE", "file_url", "run_folder_name", "write_run_files"]

#: The time series of a studio run.
SERIES_FILE = "series.json"

#: The URL path under which the studio serves its output folder, and nothing else.
FILES_ROUTE = "files"


def file_url(out_dir: Path, path: Path) -> str:
    """The URL of ``path``, a file inside the session's ``out_dir``."""
    return f"/{FILES_ROUTE}/{path.relative_to(out_dir).as_posix()}"


def run_folder_name(scenario: Any) -> str:
    """The folder of a run: ``seed<seed>-<hash of the whole scenario>`` (its file's contents,
    every override and the controller included), the same for the same run only: an opened
    run is kept, and opens at once the next time, even from another session on ``--out``."""
    from apf_mj.experiments.sweep.grid import canonical
    from apf_mj.io import json_ready

    digest = hashlib.sha1(canonical(json_ready(scenario.to_dict())).encode()).hexdigest()[:12]
    return f"seed{scenario.seed}-{digest}"


def write_run_files(result: Any, folder: str, video: bool = False) -> dict[str, Any]:
    """Write the run's files into ``folder`` (in the worker), ``summary.json`` last, so that a
    folder with one holds them all; returns ``series`` (the time series), ``paths`` (as the
    fan has them) and ``files`` (the names written)."""
    from apf_mj.io import write_json_atomic, write_text_atomic
    from apf_mj.outputs.artefacts import ArtefactOptions, write_artefacts
    from apf_mj.outputs.record import record_from_run

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").unlink(missing_ok=True)  # the folder is incomplete until the end
    write_text_atomic(out / "model.xml", result.world.to_xml())
    series = run_series(result)
    write_text_atomic(out / SERIES_FILE, json.dumps(series, separators=(",", ":")))
    written = write_artefacts(out, record_from_run(result), ArtefactOptions(video=video))
    write_json_atomic(out / "summary.json", result.summary)
    files = ["summary.json", "model.xml", SERIES_FILE, *(p.name for p in written.values())]
    return {"series": series, "paths": fan_paths(result), "files": files}
