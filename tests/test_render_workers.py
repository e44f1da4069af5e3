"""snake.render.workers: jobs in spawned processes. A job that finished is never signalled (no traceback, no
lost result, even when its process is slow to exit), a failing job stops the others without a partial file,
and bad arguments are ValueErrors. Each case runs in a fresh interpreter so the job processes' stderr is seen."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from snake.render.workers import WorkerPool, run_in_processes

JOBS = textwrap.dedent(
    """
    import multiprocessing.util
    import os
    import time
    from pathlib import Path

    from snake.io.atomic import atomic_path


    def slow_exit(report, value, delay_s):
        # the result is ready at once, but the process takes delay_s to exit (as a GL or encoder teardown does)
        report(1)
        multiprocessing.util.Finalize(None, time.sleep, args=(delay_s,), exitpriority=0)
        return {"value": value, "pid": os.getpid()}


    def fails(report, delay_s):
        time.sleep(delay_s)
        raise ValueError("job failed on purpose")


    def counts(report, value, items):
        for n in range(1, items + 1):
            report(n)
        return (value, os.getpid())


    def writes_slowly(report, out):
        with atomic_path(Path(out)) as tmp:
            Path(tmp).write_bytes(b"partial")
            time.sleep(60)
    """
)


def _run(tmp_path: Path, body: str) -> subprocess.CompletedProcess:
    (tmp_path / "jobs_for_test.py").write_text(JOBS)
    script = "import sys\nsys.path.insert(0, sys.argv[1])\nimport jobs_for_test\n" + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True,
                          timeout=300, cwd=Path(__file__).resolve().parents[1])


def test_a_finished_job_is_not_signalled_while_its_process_exits(tmp_path):
    """Each result arrives long before its process exits; the parent must wait rather than SIGTERM it (the
    signal would raise KeyboardInterrupt in the exiting process and print a traceback)."""
    done = _run(tmp_path, """
        from snake.render.workers import WorkerPool, run_in_processes
        seen = []
        out = run_in_processes(jobs_for_test.slow_exit, [("a", 1.5), ("b", 1.5)], names=["a", "b"],
                               on_progress=seen.append)
        print([r["value"] for r in out], max(seen))
    """)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "KeyboardInterrupt" not in done.stderr, done.stderr
    assert done.stdout.split("\n")[0] == "['a', 'b'] 2"  # every result, in job order; all items counted


def test_a_stopped_job_exits_quietly_and_leaves_no_partial_file(tmp_path):
    """The parent stops a job mid-write (here its progress callback raises): the job's temporary file is
    removed, the final one never appears, and the stopped process prints no traceback."""
    out = tmp_path / "video.mp4"
    done = _run(tmp_path, f"""
        from pathlib import Path
        from snake.render.workers import WorkerPool, run_in_processes

        def stop_once_writing(n):
            if list(Path({str(tmp_path)!r}).glob(".video.mp4.partial-*")):
                raise RuntimeError("stop")

        try:
            run_in_processes(jobs_for_test.writes_slowly, [({str(out)!r},)], on_progress=stop_once_writing)
        except RuntimeError as exc:
            print("raised", exc)
    """)
    assert done.returncode == 0 and done.stdout.startswith("raised stop"), done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    assert not list(tmp_path.glob("*video.mp4*"))  # neither the final file nor its temporary one


def test_a_job_error_is_raised_in_the_parent(tmp_path):
    done = _run(tmp_path, """
        from snake.render.workers import WorkerPool, run_in_processes
        try:
            run_in_processes(jobs_for_test.fails, [(0.0,), (0.0,)])
        except ValueError as exc:
            print("raised", exc)
    """)
    assert done.returncode == 0 and done.stdout.startswith("raised job failed on purpose"), done.stderr


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="at least one job"):
        run_in_processes(print, [])
    with pytest.raises(ValueError, match="1 names for 2 jobs"):
        run_in_processes(print, [(), ()], names=["one"])


def test_render_processes_get_one_rasteriser_thread_when_they_fill_the_cores(monkeypatch):
    from snake.render import scenario_video

    monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    monkeypatch.setattr(scenario_video.os, "cpu_count", lambda: 2)
    assert scenario_video.worker_env(2) == {"LP_NUM_THREADS": "1"}
    monkeypatch.setattr(scenario_video.os, "cpu_count", lambda: 8)
    assert scenario_video.worker_env(2) == {}  # cores to spare: llvmpipe's own default
    monkeypatch.setattr(scenario_video.os, "cpu_count", lambda: 2)
    monkeypatch.setenv("LP_NUM_THREADS", "4")
    assert scenario_video.worker_env(2) == {}  # the user's value wins (inherited by the processes)


def test_a_pool_runs_jobs_handed_in_later_and_reuses_its_processes(tmp_path):
    """A pool of 2 processes takes 5 jobs in two batches (the second after the first was gathered): every
    result comes back in submission order, the processes are reused (2 distinct pids for 5 jobs), the items
    of all jobs are counted, and the processes exit by themselves without a traceback."""
    done = _run(tmp_path, """
        from snake.render.workers import WorkerPool
        seen = []
        with WorkerPool(2) as pool:
            for k in range(3):
                pool.submit(jobs_for_test.counts, (k, 10), name=f"job {k}")
            first = pool.gather()
            for k in range(3, 5):
                pool.submit(jobs_for_test.counts, (k, 10))
            every = pool.gather(on_progress=seen.append)
        print([v for v, _ in every], len({pid for _, pid in every}), max(seen), first == every[:3])
    """)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    assert done.stdout.split("\n")[0] == "[0, 1, 2, 3, 4] 2 50 True"


def test_a_pool_raises_a_jobs_error_and_stops(tmp_path):
    done = _run(tmp_path, """
        from snake.render.workers import WorkerPool
        try:
            with WorkerPool(2) as pool:
                pool.submit(jobs_for_test.counts, (0, 1))
                pool.submit(jobs_for_test.fails, (0.0,))
                pool.gather()
        except ValueError as exc:
            print("raised", exc)
    """)
    assert done.returncode == 0 and done.stdout.startswith("raised job failed on purpose"), done.stderr


def test_pool_arguments_are_checked():
    with pytest.raises(ValueError, match="workers=0"):
        WorkerPool(0)
    pool = WorkerPool(1)
    pool.close()
    with pytest.raises(ValueError, match="the pool is closed"):
        pool.submit(print)
