"""Jobs in spawned processes, each job's result sent back whole: how the videos of a run render at once.

:class:`WorkerPool` starts a fixed number of fresh interpreters (``spawn``: no GL, thread or lock state is
inherited) that take jobs from one queue until the pool closes, so jobs can be handed in while the parent does
other work (a run submits one video's frames while the next backend simulates) and a process's imports and
start-up are paid once, not per job. :func:`run_in_processes` is the one-batch form: one process per job.

The protocol, so that a finished job is never cut off and a failed or interrupted one leaves no partial output:

* A job that returns sends ``("ok", slot, result)`` with SIGTERM and SIGINT blocked, so a signal cannot
  interrupt the send half-way. When the pool closes after success every process gets an end-of-work item and
  the parent waits for it to exit by itself: a process is never signalled after its last result arrived.
  Only a process that has not exited ``EXIT_GRACE_S`` after that is killed.
* A job that raises an Exception sends ``("error", slot, exc)`` (a RuntimeError naming it when exc does not
  pickle); the parent raises it after stopping the other processes.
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

__all__ = ["WorkerPool", "run_in_processes", "INTERRUPTED_EXIT", "EXIT_GRACE_S"]

INTERRUPTED_EXIT = 130
"""Exit status of a job process stopped by SIGTERM or Ctrl-C (as the command line's)."""
EXIT_GRACE_S = 60.0
"""s a process may take to exit after it sent its last result (GL and encoder teardown) before it is killed."""
_POLL_S = 0.2
_SIGNALS = {signal.SIGTERM, signal.SIGINT}


class WorkerPool:
    """``workers`` spawned processes that run submitted jobs, ``target(report, *args)``, in submission order
    as processes come free; a context manager (leaving it after an exception stops every process).

    target: a module-level function (it is pickled by name); ``report(n)`` tells the parent the job has done
    n items. env: variables set in each process before its first job (e.g. a GL driver's thread count).

    >>> with WorkerPool(2) as pool:                            # doctest: +SKIP
    ...     a = pool.submit(render_chunk, (0, 150), name="chunk 0")
    ...     b = pool.submit(render_chunk, (150, 300), name="chunk 1")
    ...     results = pool.gather(on_progress=bar.update)      # [result of a, result of b]
    """

    def __init__(self, workers: int, *, env: Mapping[str, str] | None = None) -> None:
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise ValueError(f"WorkerPool: workers={workers!r}: need an integer >= 1")
        ctx = multiprocessing.get_context("spawn")
        # a Queue, not a SimpleQueue: put() hands the job to a feeder thread and returns at once, so submitting
        # never waits for a process to take a job (a SimpleQueue's put blocks once the pipe's 64 kB are full)
        self._queue = ctx.Queue()
        self._done = ctx.Array("q", workers, lock=False)  # items done by each process, over all its jobs
        self._names: list[str] = []
        self._results: dict[int, Any] = {}
        self._receivers: dict[Any, int] = {}
        self._procs = []
        self._closed = False
        try:
            for w in range(workers):
                receive, send = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_worker_main, name=f"worker {w}", daemon=True,
                                   args=(self._queue, send, self._done, w, dict(env or {})))
                proc.start()
                send.close()  # the child holds the only write end: its death reads as EOF here
                self._procs.append(proc)
                self._receivers[receive] = w
        except BaseException:
            self.close(graceful=False)
            raise

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(graceful=exc_type is None)

    @property
    def items_done(self) -> int:
        """Items reported done over every job so far (the sum of the jobs' last report(n))."""
        return int(sum(self._done[:]))

    def submit(self, target: Callable[..., Any], args: tuple = (), *, name: str | None = None) -> int:
        """Queue ``target(report, *args)``; returns the job's slot (its index in :meth:`gather`'s list)."""
        if self._closed:
            raise ValueError("WorkerPool.submit: the pool is closed")
        slot = len(self._names)
        self._names.append(name or f"job {slot}")
        self._queue.put((slot, target, tuple(args)))
        return slot

    def gather(self, on_progress: Callable[[int], None] | None = None) -> list[Any]:
        """Wait for every job submitted so far; their results in slot order. on_progress(items done over all
        jobs) about every 0.2 s. Raises the first job error as raised in its process, and RuntimeError when a
        process died without a result (the pool is then stopped by the context manager)."""
        while len(self._results) < len(self._names):
            if not self._receivers:
                raise RuntimeError("WorkerPool: every process has exited with jobs left")
            for ready in multiprocessing.connection.wait(list(self._receivers), timeout=_POLL_S):
                try:
                    kind, slot, value = ready.recv()
                except EOFError:
                    w = self._receivers.pop(ready)
                    ready.close()
                    pending = [self._names[s] for s in range(len(self._names)) if s not in self._results]
                    raise RuntimeError(f"the process worker {w} died without a result "
                                       f"(jobs not done: {', '.join(pending)})") from None
                if kind != "ok":
                    raise value
                self._results[slot] = value
            if on_progress is not None:
                on_progress(self.items_done)
        if on_progress is not None:
            on_progress(self.items_done)
        return [self._results[slot] for slot in range(len(self._names))]

    def close(self, *, graceful: bool = True) -> None:
        """End the processes: after success each gets an end-of-work item and exits by itself (killed only past
        EXIT_GRACE_S); otherwise those still running get SIGTERM first. Idempotent."""
        if self._closed:
            return
        self._closed = True
        started = [p for p in self._procs if p.pid is not None]
        if graceful:
            for _ in started:
                self._queue.put(None)
        else:
            self._queue.cancel_join_thread()  # jobs no process will take are dropped, not waited for
            for proc in started:
                if proc.is_alive():
                    proc.terminate()  # SIGTERM: its KeyboardInterrupt removes its temporary files
        for proc in started:
            proc.join(EXIT_GRACE_S)
            if proc.is_alive():
                proc.kill()
                proc.join()
        for receive in self._receivers:
            receive.close()
        self._receivers.clear()
        self._queue.close()


def run_in_processes(
    target: Callable[..., Any],
    jobs: Sequence[tuple],
    *,
    names: Sequence[str] | None = None,
    env: Mapping[str, str] | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> list[Any]:
    """``[target(report, *args) for args in jobs]``, each call in its own spawned process, all at once
    (a :class:`WorkerPool` of len(jobs) processes). names: one label per job for errors (default "job K").
    Raises ValueError for no jobs or a names list of the wrong length, the first job error as raised in its
    process, and RuntimeError when a process died without a result."""
    if not jobs:
        raise ValueError("run_in_processes: need at least one job")
    names = [f"job {k}" for k in range(len(jobs))] if names is None else list(names)
    if len(names) != len(jobs):
        raise ValueError(f"run_in_processes: {len(names)} names for {len(jobs)} jobs")
    with WorkerPool(len(jobs), env=env) as pool:
        for name, args in zip(names, jobs, strict=True):
            pool.submit(target, args, name=name)
        return pool.gather(on_progress)


def _worker_main(queue, send, done, w: int, env: dict[str, str]) -> None:
    """The body of one pool process: run jobs from ``queue`` until its end-of-work item (None), send each
    result or the first error, exit."""
    interrupt.install_sigterm_handler()
    os.environ.update(env)
    base = 0  # items of this process's finished jobs

    def report(n: int) -> None:
        done[w] = base + n

    try:
        while (item := queue.get()) is not None:
            slot, target, args = item
            try:
                result = target(report, *args)
            except Exception as exc:
                signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
                _send_error(send, slot, exc)
                return
            signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)  # from here on the result goes out whole
            send.send(("ok", slot, result))
            base = done[w]
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)  # a signal that came meanwhile lands here
    except KeyboardInterrupt:  # SIGTERM from the parent or Ctrl-C: the temporary files are gone already
        raise SystemExit(INTERRUPTED_EXIT) from None
    send.close()


def _send_error(send, slot: int, exc: Exception) -> None:
    try:
        send.send(("error", slot, exc))
    except Exception:  # an exception that does not pickle
        send.send(("error", slot, RuntimeError(f"job {slot}: {type(exc).__name__}: {exc}")))
