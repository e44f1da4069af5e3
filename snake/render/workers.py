"""One job per spawned process, each job's result sent back whole: how the videos of a run render at once.

:func:`run_in_processes` starts one fresh interpreter per job (``spawn``: no GL, thread or lock state is
inherited), lets each report how many items (frames) it has done, and returns every job's result in job order.

The protocol, so that a finished job is never cut off and a failed or interrupted one leaves no partial output:

* A job that returns sends ``("ok", result)`` with SIGTERM and SIGINT blocked, so a signal cannot interrupt the
  send half-way; the parent then waits for the process to exit by itself (it is never signalled after its
  result arrived). Only a process that has not exited ``EXIT_GRACE_S`` after its result came is killed.
* A job that raises an Exception sends ``("error", exc)`` (a RuntimeError naming it when exc does not pickle);
  the parent raises it after stopping the other jobs.
* A job stopped by SIGTERM or Ctrl-C (KeyboardInterrupt, so its atomic writers remove their temporary files)
  exits with status ``INTERRUPTED_EXIT`` and no traceback.
* On an error or an interrupt in the parent, every process still running gets SIGTERM and is waited for.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import signal
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from snake.io import interrupt

__all__ = ["run_in_processes", "INTERRUPTED_EXIT", "EXIT_GRACE_S"]

INTERRUPTED_EXIT = 130
"""Exit status of a job process stopped by SIGTERM or Ctrl-C (as the command line's)."""
EXIT_GRACE_S = 60.0
"""s a process may take to exit after it sent its result (GL and encoder teardown) before it is killed."""
_POLL_S = 0.2
_SIGNALS = {signal.SIGTERM, signal.SIGINT}


def run_in_processes(
    target: Callable[..., Any],
    jobs: Sequence[tuple],
    *,
    names: Sequence[str] | None = None,
    env: Mapping[str, str] | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> list[Any]:
    """``[target(report, *args) for args in jobs]``, each call in its own spawned process, all at once.

    target: a module-level function (it is pickled by name); ``report(n)`` tells the parent the job has done
    n items. names: one label per job for errors and process names (default "job K"). env: variables set in
    each process before target runs (e.g. a GL driver's thread count). on_progress(total items done over all
    jobs), called in the parent about every 0.2 s. Raises ValueError for no jobs or a names list of the
    wrong length, the first job error as raised in its process, and RuntimeError when a process died
    without a result.
    """
    if not jobs:
        raise ValueError("run_in_processes: need at least one job")
    names = [f"job {k}" for k in range(len(jobs))] if names is None else list(names)
    if len(names) != len(jobs):
        raise ValueError(f"run_in_processes: {len(names)} names for {len(jobs)} jobs")
    ctx = multiprocessing.get_context("spawn")
    done = ctx.Array("q", len(jobs), lock=False)
    procs, receivers = [], []
    for slot, (name, args) in enumerate(zip(names, jobs, strict=True)):
        receive, send = ctx.Pipe(duplex=False)
        procs.append(ctx.Process(target=_job_main, name=name, daemon=True,
                                 args=(send, done, slot, dict(env or {}), target, tuple(args))))
        receivers.append((receive, send))
    results: dict[int, Any] = {}
    ok = False
    try:
        for proc, (_, send) in zip(procs, receivers, strict=True):
            proc.start()
            send.close()  # the child holds the only write end: its death reads as EOF here
        waiting = {receive: slot for slot, (receive, _) in enumerate(receivers)}
        while waiting:
            for ready in multiprocessing.connection.wait(list(waiting), timeout=_POLL_S):
                slot = waiting.pop(ready)
                try:
                    kind, value = ready.recv()
                except EOFError:
                    kind, value = "error", RuntimeError(f"the process of {names[slot]} died without a result")
                if kind != "ok":
                    raise value
                results[slot] = value
            if on_progress is not None:
                on_progress(sum(done[:]))
        ok = True
    finally:
        _stop(procs, graceful=ok)
        for receive, _ in receivers:
            receive.close()
    return [results[slot] for slot in range(len(jobs))]


def _stop(procs: list, *, graceful: bool) -> None:
    """Wait for every started process: after success let each exit by itself (killed only past EXIT_GRACE_S),
    otherwise SIGTERM those still running first."""
    started = [p for p in procs if p.pid is not None]
    if not graceful:
        for proc in started:
            if proc.is_alive():
                proc.terminate()  # SIGTERM: its KeyboardInterrupt removes its temporary files
    for proc in started:
        proc.join(EXIT_GRACE_S)
        if proc.is_alive():
            proc.kill()
            proc.join()


def _job_main(send, done, slot: int, env: dict[str, str], target: Callable[..., Any], args: tuple) -> None:
    """The body of one job process (run_in_processes): run target, send its result or error, exit."""
    interrupt.install_sigterm_handler()
    os.environ.update(env)

    def report(n: int) -> None:
        done[slot] = n

    try:
        try:
            result = target(report, *args)
        except Exception as exc:
            signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
            _send_error(send, slot, exc)
            return
        signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)  # from here on the result goes out whole
    except KeyboardInterrupt:  # SIGTERM from the parent or Ctrl-C: the temporary files are gone already
        raise SystemExit(INTERRUPTED_EXIT) from None
    send.send(("ok", result))
    send.close()


def _send_error(send, slot: int, exc: Exception) -> None:
    try:
        send.send(("error", exc))
    except Exception:  # an exception that does not pickle
        send.send(("error", RuntimeError(f"job {slot}: {type(exc).__name__}: {exc}")))
