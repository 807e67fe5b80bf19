"""Where campaign runs execute: local worker processes or a Dask distributed cluster.

Both backends take :class:`~harness.campaign.execute.RunTask` objects, call one
top-level function on them in another process and hand back
:class:`~harness.campaign.execute.RunOutcome` objects as runs finish (``poll``), in any
order. A run that kills its worker process becomes a ``failed`` outcome naming the death,
never a lost campaign:

- local: when a worker dies, :class:`concurrent.futures.ProcessPoolExecutor` fails every
  run it held. Those runs are *suspects*: each is flown again alone in a fresh one-worker
  pool, so only the run that kills its worker again is recorded as failed.
- Dask: the scheduler retries a task whose worker died on other workers and gives up
  with ``KilledWorker`` (``distributed.scheduler.allowed-failures``, default 3).

Both hand the scheduler or the pool more runs than run at once (so no worker waits).
When the campaign stops, :meth:`Backend.stop` therefore tells the runs a worker had
started (in flight) from the runs still queued (not started): a local worker announces
each run it starts on a pipe to the campaign process; Dask asks every worker which of its
tasks are executing.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import signal
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

log = logging.getLogger(__name__)

#: Seconds to wait for a Dask scheduler before giving up.
SCHEDULER_CONNECT_TIMEOUT_S: float = 5.0
#: Runs kept queued per local worker (so workers never wait, and few runs are in flight).
QUEUED_PER_WORKER: int = 2
_PR_SET_PDEATHSIG = 1


class BackendError(RuntimeError):
    """The backend cannot be used (scheduler unreachable, dask missing): bad input."""


class Backend(Protocol):
    """What the campaign driver needs from an execution engine."""

    capacity: int

    def submit(self, task: Any) -> None: ...

    def poll(self, timeout_s: float) -> list[Any]: ...

    def in_flight(self) -> list[Any]: ...

    def stop(self) -> tuple[list[Any], list[Any]]: ...

    def close(self) -> None: ...


_WORKER_CONTEXT = contextlib.ExitStack()
#: In a local worker: the pipe on which it announces each run it starts.
_STARTED_FD: int | None = None


def _worker_init(started_fd: int) -> None:
    """Local worker set-up: the pipe that announces started runs; signals left to the
    campaign; each distinct run-loop warning logged once per worker (a campaign flies one
    scenario in many variants); die with the campaign process (Linux ``PR_SET_PDEATHSIG``)
    so a killed campaign leaves no stray workers."""
    from harness.campaign.signals import ignore_in_worker
    from harness.runner import warnings_once

    global _STARTED_FD
    _STARTED_FD = started_fd
    ignore_in_worker()
    _WORKER_CONTEXT.enter_context(warnings_once())  # for the worker's lifetime
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: workers end when their pipe closes
        pass


def _announced(fn: Callable[[Any], Any], seq: int, task: Any) -> Any:
    """In a local worker: tell the campaign process that submission ``seq`` started, then
    run it. The line is a few bytes, below ``PIPE_BUF``: one atomic write, no lock (a
    worker killed at any instant leaves the pipe usable)."""
    if _STARTED_FD is not None:
        os.write(_STARTED_FD, b"%d\n" % seq)
    return fn(task)


def _running_keys(dask_worker: Any) -> list[str]:
    """On a Dask worker (``Client.run``): the keys of the tasks occupying its threads."""
    return [str(ts.key) for ts in dask_worker.state.all_running_tasks]


class LocalBackend:
    """``jobs`` worker processes on this machine (fork start: workers inherit the imported
    harness, so they start in milliseconds).

    Parameters
    ----------
    jobs : number of worker processes (>= 1)
    fn : the top-level function run on each task (returns an outcome)
    died : ``died(task, reason)`` -> the outcome of a run that killed its worker
    """

    def __init__(self, jobs: int, fn: Callable[[Any], Any], died: Callable[[Any, str], Any]) -> None:
        if jobs < 1:
            raise BackendError(f"--jobs must be at least 1 (got {jobs})")
        self.jobs = jobs
        self.capacity = jobs * QUEUED_PER_WORKER
        self._fn, self._died = fn, died
        self._ctx = multiprocessing.get_context("fork")
        self._pool: ProcessPoolExecutor | None = None
        # every submission has a sequence number (seq); a worker announces the seq it starts
        self._seq = 0
        self._futures: dict[Future, tuple[int, Any]] = {}
        self._suspects: deque[tuple[int, Any]] = deque()
        self._iso: tuple[ProcessPoolExecutor, Future, int, Any] | None = None
        self._iso_procs: list[Any] = []
        self._pipe: tuple[int, int] | None = None  # (read, write) ends of the started-runs pipe
        self._pipe_rest = b""
        self._started: set[int] = set()

    def _new_pool(self, workers: int) -> ProcessPoolExecutor:
        # loaded once here and inherited by every forked worker (JSBSim, CasADi, the controllers)
        import controllers.guidance.l1
        import controllers.guidance.nmpc.controller  # noqa: F401
        import harness.plant.jsbsim_plant
        import harness.runner  # noqa: F401

        if self._pipe is None:
            self._pipe = os.pipe()
            os.set_blocking(self._pipe[0], False)
        return ProcessPoolExecutor(max_workers=workers, mp_context=self._ctx, initializer=_worker_init,
                                   initargs=(self._pipe[1],))

    def _read_started(self) -> None:
        """Collect the announcements of started runs waiting in the pipe (never blocks)."""
        if self._pipe is None:
            return
        while True:
            try:
                chunk = os.read(self._pipe[0], 1 << 16)
            except BlockingIOError:
                break
            if not chunk:
                break
            self._pipe_rest += chunk
        *lines, self._pipe_rest = self._pipe_rest.split(b"\n")
        self._started.update(int(line) for line in lines)

    def _done(self, seq: int) -> None:
        self._started.discard(seq)

    def submit(self, task: Any) -> None:
        if self._pool is None:
            self._pool = self._new_pool(self.jobs)
        self._seq += 1
        try:
            self._futures[self._pool.submit(_announced, self._fn, self._seq, task)] = (self._seq, task)
        except BrokenProcessPool:
            self._pool_broke()
            self._suspects.append((self._seq, task))

    def _pool_broke(self) -> None:
        """Every run the broken pool held becomes a suspect; the next submit starts a new pool."""
        for fut, entry in list(self._futures.items()):
            if fut.done() and fut.exception() is None:
                continue  # finished before the break: poll collects it
            self._suspects.append(entry)
            del self._futures[fut]
        if self._pool is not None:
            _kill(self._pool)
            self._pool = None

    def _start_isolated(self) -> None:
        if self._iso is None and self._suspects:
            seq, task = self._suspects.popleft()
            pool = self._new_pool(1)
            fut = pool.submit(_announced, self._fn, seq, task)
            self._iso_procs = list((getattr(pool, "_processes", None) or {}).values())
            self._iso = (pool, fut, seq, task)

    def _pending(self) -> list[tuple[int, Any]]:
        return list(self._futures.values()) + list(self._suspects) + ([self._iso[2:]] if self._iso else [])

    def in_flight(self) -> list[Any]:
        return [task for _, task in self._pending()]

    def poll(self, timeout_s: float) -> list[Any]:
        self._read_started()
        self._start_isolated()
        futs = list(self._futures) + ([self._iso[1]] if self._iso else [])
        if not futs:
            return []
        done, _ = wait(futs, timeout=timeout_s, return_when=FIRST_COMPLETED)
        out: list[Any] = []
        broke = False
        for fut in done:
            if self._iso is not None and fut is self._iso[1]:
                pool, _, seq, task = self._iso
                self._iso = None
                self._done(seq)
                exc = fut.exception()
                if isinstance(exc, BrokenProcessPool):
                    codes = [c for c in (_exit_code(p) for p in self._iso_procs) if c not in (None, 0)]
                    out.append(self._died(task, "worker process died while flying this run"
                                                + (f" (exit code {codes[0]})" if codes else "")))
                elif exc is not None:
                    out.append(self._died(task, f"{type(exc).__name__}: {exc}"))
                else:
                    out.append(fut.result())
                _kill(pool)
                continue
            if fut not in self._futures:
                continue
            exc = fut.exception()
            if isinstance(exc, BrokenProcessPool):
                broke = True
                continue
            seq, task = self._futures.pop(fut)
            self._done(seq)
            out.append(self._died(task, f"{type(exc).__name__}: {exc}") if exc is not None else fut.result())
        if broke:
            log.warning("a worker process died; flying the runs it may have held again, one at a time")
            self._pool_broke()
        return out

    def stop(self) -> tuple[list[Any], list[Any]]:
        """Kill the workers; return the tasks that had not finished: those a worker had
        started (in flight; a suspect counts if it started in the pool that broke) and
        those still queued (not started)."""
        pending = self._pending()
        self._futures.clear()
        self._suspects.clear()
        for pool in ([self._pool] if self._pool else []) + ([self._iso[0]] if self._iso else []):
            _kill(pool)
        self._pool, self._iso = None, None
        self._read_started()  # after the kill: no run starts any more, every announcement is in
        started = [task for seq, task in pending if seq in self._started]
        queued = [task for seq, task in pending if seq not in self._started]
        self._started.clear()
        return started, queued

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        if self._pipe is not None:
            for fd in self._pipe:
                os.close(fd)
            self._pipe, self._pipe_rest = None, b""


def _exit_code(proc: Any, timeout_s: float = 5.0) -> int | None:
    """Exit code of a dead worker process, or None if it cannot be had within ``timeout_s``.

    The pool's manager thread reaps its broken workers at the same time: when it wins the
    race, this thread's ``join`` returns before the shared process object has its exit code,
    so the code is read again until it appears."""
    deadline = time.monotonic() + timeout_s
    proc.join(timeout=timeout_s)
    while proc.exitcode is None and time.monotonic() < deadline:
        time.sleep(0.01)
    return proc.exitcode


def _kill(pool: ProcessPoolExecutor) -> None:
    """End a pool now: SIGKILL its workers (they hold no state worth keeping)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        if p.is_alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(p.pid, signal.SIGKILL)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.join(timeout=5)


class DaskBackend:
    """Runs on a running Dask distributed scheduler (``tcp://host:8786``).

    Raises
    ------
    BackendError
        dask distributed is not installed, or the scheduler does not answer within
        ``timeout_s`` seconds
    """

    def __init__(self, address: str, fn: Callable[[Any], Any], died: Callable[[Any, str], Any],
                 interrupted: Callable[[Any, str], Any], *, timeout_s: float = SCHEDULER_CONNECT_TIMEOUT_S) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise BackendError("--scheduler needs dask distributed, which is not installed: "
                               "pip install -e \".[cluster]\"") from None
        self._fn, self._died, self._interrupted = fn, died, interrupted
        try:
            self.client = Client(address, timeout=timeout_s)  # default client: distributed.wait uses it
        except (OSError, TimeoutError, ValueError) as e:
            raise BackendError(f"cannot reach the Dask scheduler at {address} within {timeout_s:g} s: {e}") from None
        self.capacity = 1 << 30  # the scheduler queues and balances; hand it everything
        self._futures: dict[Any, Any] = {}

    def submit(self, task: Any) -> None:
        fut = self.client.submit(self._fn, task, pure=False, key=f"harness-run-{task.run_id}-{os.urandom(4).hex()}")
        self._futures[fut] = task

    def in_flight(self) -> list[Any]:
        return list(self._futures.values())

    def poll(self, timeout_s: float) -> list[Any]:
        from distributed import wait as dask_wait

        if not self._futures:
            return []
        try:
            done, _ = dask_wait(list(self._futures), timeout=timeout_s, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return []
        out = []
        for fut in done:
            task = self._futures.pop(fut)
            if fut.status == "finished":
                out.append(fut.result())
            elif fut.status == "cancelled":
                out.append(self._interrupted(task, "cancelled by the Dask scheduler"))
            else:
                exc = fut.exception()
                out.append(self._died(task, f"{type(exc).__name__}: {exc}"))
        return out

    def stop(self) -> tuple[list[Any], list[Any]]:
        """Cancel every unfinished task; return those a worker was executing, or had
        finished uncollected (in flight), and those still queued (not started)."""
        futures = dict(self._futures)
        self._futures.clear()
        if not futures:
            return [], []
        try:  # what is running now (a worker that does not answer: its runs count as started)
            answers = self.client.run(_running_keys, on_error="return")
        except (OSError, TimeoutError) as e:
            log.warning("could not ask the Dask workers which runs they were flying: %s", e)
            answers = {}
        running = {k for keys in answers.values() if isinstance(keys, list) for k in keys}
        unsure = not answers or any(not isinstance(keys, list) for keys in answers.values())
        began = {f: unsure or f.key in running or f.status != "pending" for f in futures}  # before the cancel
        self.client.cancel(list(futures))
        return [t for f, t in futures.items() if began[f]], [t for f, t in futures.items() if not began[f]]

    def close(self) -> None:
        self.client.close()
