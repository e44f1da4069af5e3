"""Section ``main_job`` (``python -m snake bench --main-job`` only): what a user waits for, the README's main job
timed whole in new processes.

* ``installed``: ``python -m snake run fig9 --backend both --out DIR --force`` in this environment (a new
  process; the JIT cache as it is, so run ``python -m snake compile --scenario fig9`` first, as the README's line
  does): the wall time, the CPU time of the run and its render processes, each video's frames (decoded and
  counted) and size, and the rate at which the videos were made (all their frames over the time from the first
  video's hand-in to the last file, as the run reports it).
* ``fresh clone`` (``--fresh-clone``): ``git clone`` of this repository's committed HEAD into a temporary folder,
  then the README's main-job line there verbatim (venv, install of the lock, compile, run): its wall time. pip's
  download cache is the machine's (say whether it was warm).

Each run is timed ``repeats`` times; the JSON (default renders/bench_main_job.json) keeps every value."""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from snake.io.cpu import children_cpu_s
from snake.tools.bench.rows import make_row, say

__all__ = ["bench_main_job", "readme_main_job_line", "MAIN_JOB_TARGETS"]

ROOT = Path(__file__).resolve().parents[3]
#: key -> (comparison, threshold): the main job once installed, and the README's line from a fresh clone
MAIN_JOB_TARGETS = {"main_job_installed_s": ("<=", 60.0), "videos_fps_in_total": (">=", 60.0),
                    "fresh_clone_main_job_s": ("<=", 180.0)}
_VIDEOS_LINE = re.compile(r"videos: (\d+) frames in ([\d.]+) s after the first was handed in \(([\d.]+) frames/s")


def readme_main_job_line(readme: Path = ROOT / "README.md") -> str:
    """The README's main-job command: the line of a ```bash block that runs ``snake run``."""
    for block in re.findall(r"```bash\n(.*?)```", readme.read_text(), flags=re.S):
        for line in block.splitlines():
            if "snake run" in line and "pip install" in line:
                return line.strip()
    raise ValueError(f"{readme}: no bash line that installs and runs `snake run`")


def _frames(path: Path) -> int:
    import imageio.v3 as iio

    return sum(1 for _ in iio.imiter(path))


def _installed_once(out: Path) -> dict:
    cmd = [sys.executable, "-m", "snake", "run", "fig9", "--backend", "both", "--out", str(out), "--force"]
    cpu0, t0 = children_cpu_s(), time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"})
    wall, cpu = time.perf_counter() - t0, children_cpu_s() - cpu0
    if done.returncode != 0:
        raise RuntimeError(f"main job failed ({done.returncode}): {done.stderr.strip().splitlines()[-1:]}")
    m = _VIDEOS_LINE.search(done.stdout)
    videos = {name: {"frames": _frames(out / f"{name}.mp4"), "bytes": (out / f"{name}.mp4").stat().st_size}
              for name in ("kinematic", "mujoco")}
    return {"wall_s": wall, "cpu_s": cpu, "videos": videos,
            "videos_fps_in_total": float(m.group(3)) if m else None,
            "videos_wall_s": float(m.group(2)) if m else None}


def _fresh_clone_once(tmp: Path) -> dict:
    clone = tmp / "clone"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
    line = readme_main_job_line(clone / "README.md")
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    t0 = time.perf_counter()
    done = subprocess.run(["bash", "-c", line], cwd=clone, capture_output=True, text=True,
                          env={**env, "MUJOCO_GL": "egl"})
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"the README's main-job line failed ({done.returncode}): "
                           f"{done.stderr.strip().splitlines()[-1:]}")
    return {"wall_s": wall, "line": line, "frames": {n: _frames(clone / "renders/fig9" / f"{n}.mp4")
                                                    for n in ("kinematic", "mujoco")}}


def bench_main_job(repeats: int = 1, *, fresh_clone: bool = False, verbose: bool = True) -> dict:
    """The main job installed ``repeats`` times (and, with fresh_clone, the README's line from a fresh clone as
    often); {"rows", "summary", "targets", "runs", "load_average"}."""
    load_start = os.getloadavg()
    runs: dict[str, list[dict]] = {"installed": [], "fresh_clone": []}
    with tempfile.TemporaryDirectory(prefix="bench-main-job-") as tmp:
        for k in range(repeats):
            say(f"main job, installed ({k + 1}/{repeats}) ...", verbose)
            runs["installed"].append(_installed_once(Path(tmp) / f"run{k}"))
            if fresh_clone:
                say(f"main job from a fresh clone ({k + 1}/{repeats}) ...", verbose)
                with tempfile.TemporaryDirectory(prefix="bench-clone-") as ctmp:
                    runs["fresh_clone"].append(_fresh_clone_once(Path(ctmp)))
    inst = runs["installed"]
    case = "python -m snake run fig9 --backend both (60 s, two 1800-frame 640x480 videos)"
    rows = [make_row("main_job", case, "wall, installed", "s", [r["wall_s"] for r in inst]),
            make_row("main_job", case, "CPU, the run and its render processes", "s", [r["cpu_s"] for r in inst])]
    if fps := [r["videos_fps_in_total"] for r in inst if r["videos_fps_in_total"] is not None]:
        rows.append(make_row("main_job", case, "videos: frames/s in total", "fps", fps))
    summary = {"main_job_installed_s": statistics.median(r["wall_s"] for r in inst),
               "video_frames": {n: inst[0]["videos"][n]["frames"] for n in ("kinematic", "mujoco")},
               "video_bytes": {n: inst[0]["videos"][n]["bytes"] for n in ("kinematic", "mujoco")}}
    if fps:
        summary["videos_fps_in_total"] = statistics.median(fps)
    if runs["fresh_clone"]:
        rows.append(make_row("main_job", "the README's main-job line in a fresh clone (venv, install, compile, run)",
                             "wall", "s", [r["wall_s"] for r in runs["fresh_clone"]]))
        summary["fresh_clone_main_job_s"] = statistics.median(r["wall_s"] for r in runs["fresh_clone"])
    targets = {}
    for key, (op, threshold) in MAIN_JOB_TARGETS.items():
        if key in summary:
            v = summary[key]
            targets[key] = {"target": f"{op} {threshold}", "value": v,
                            "met": v <= threshold if op == "<=" else v >= threshold}
    return {"rows": rows, "summary": summary, "targets": targets, "runs": runs,
            "load_average": {"start": list(load_start), "end": list(os.getloadavg())}}
